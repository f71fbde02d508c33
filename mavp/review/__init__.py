"""Flight review (``mavp review``): a report from an onboard log, simulated or real.

    from mavp.review import load_flight, write_review
    write_review(load_flight("runs/sim1"), "runs/sim1/review")
"""

from mavp.review.load import FlightData, ReviewInputError, load_flight
from mavp.review.report import write_review

__all__ = ["FlightData", "ReviewInputError", "load_flight", "write_review"]
