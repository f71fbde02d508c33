"""How late mocap poses reach the control loop, on the companion's own clock (the mocap-age failsafe's input).

The time since the last pose arrived says nothing about a pose that arrives on time but *late*: an intake
that has fallen behind hands the loop a steady stream of fresh arrivals that are each a second old
(session 27: 1-11 s behind in real time on a loaded 2-core machine). The mocap clock and the companion's
monotonic clock are not synchronised, so the lag is measured against the best arrival seen::

    offset  = t_arrival (monotonic, s) - t_stamp (mocap clock, s)    # transport + any backlog + clock offset
    base    = min(offset over the run), allowed to rise by ``drift_ppm`` of elapsed time (clock drift)
    lag     = offset - base                                          # >= 0

A constant transport delay and a constant clock offset drop out; clocks drifting apart by less than
``drift_ppm`` never show as lag; a backlog shows as its size. What it cannot see is a lag present from
the first pose on (the baseline is then late too): the loop's age starts at the first fresh pose.
"""

from __future__ import annotations

import math

__all__ = ["ArrivalLag"]


class ArrivalLag:
    """``update(stamp_s, arrival_s)`` for each pose, in arrival order; ``lag_s`` is the last one's lag [s]."""

    def __init__(self, drift_ppm: float = 200.0) -> None:
        if not (math.isfinite(drift_ppm) and drift_ppm >= 0):
            raise ValueError(f"drift_ppm must be >= 0, got {drift_ppm}")
        self.drift = drift_ppm * 1e-6
        self.base = math.inf
        self.lag_s = 0.0
        self._last_arrival = math.nan

    def update(self, stamp_s: float, arrival_s: float) -> float:
        if not (math.isfinite(stamp_s) and math.isfinite(arrival_s)):
            return self.lag_s  # the estimator refuses such a pose; it says nothing about the intake
        offset = arrival_s - stamp_s
        if math.isfinite(self.base):
            self.base += self.drift * max(0.0, arrival_s - self._last_arrival)
        self.base = min(self.base, offset)
        self._last_arrival = arrival_s
        self.lag_s = offset - self.base
        return self.lag_s
