"""Identifying your own vehicle's input models (report Section 6-4-1, 7-1; issue 7 part 4).

The thesis' input model (article eq 1-3) is specific to the Parrot Bebop 2. Another vehicle gets its own
from an excitation flight, by the thesis' method:

1. ``mavp excite --out flight.mcap`` (:mod:`onboard.identify.excite`) flies the inputs of Section 7-1
   (:mod:`onboard.identify.signals`): 5 deg, 0.5 Hz square waves in pitch and in roll for 15 s, and 1 m/s
   climb-rate pulses of 1 s, two runs each (estimation and validation), holding position on the other
   channels, aborting with LAND outside a safety box.
2. ``mavp identify flight.mcap --out configs/vehicles/NAME.yaml --base bebop2``
   (:mod:`onboard.identify.data` reads commands and mocap responses, :mod:`onboard.identify.fit` fits each
   channel's (b1 s + b0)/(s^2 + a1 s + a0) by simulation error, :mod:`onboard.identify.pipeline` prints the
   fits beside Table 7-2 and writes the vehicle file).

The package itself imports nothing, so that loading ``mavp identify``'s command does not load the fit's SciPy
modules (``scipy.signal``, ``scipy.optimize``).
"""
