"""The cable length, measured online from mocap (the configured length is a tape-measure figure).

Every mocap frame that shows the payload gives the distance from the suspension point to the payload
(``ConfigurationMeasurement.cable_length_m``, the marker offset taken off). While the payload hangs, that
distance is the cable's length plus marker noise; while it rests on the floor, or the cable is slack, it
is shorter. A ±5 % error on a 0.77 m cable moves the model's payload by up to 4 cm at a 45 deg swing and
detunes its swing period by 2.5 %, so the estimate is given to the UKF's model and to the planner.

A sample counts only while the payload is off the floor (``min_payload_height_m``) and within
``max_relative_error`` of the configured length (a slack cable, a swapped or ghost marker otherwise). The
estimate is an exponentially weighted mean of those samples with time constant ``time_constant_s``
(mocap time); until ``min_samples`` have been taken, the configured length stands.
"""

from __future__ import annotations

import math

from pydantic import Field, PositiveFloat

from mavp.schema import StrictModel


class CableEstimateConfig(StrictModel):
    """Online estimation of the cable length l from the measured suspension-to-payload distance."""

    enabled: bool = Field(default=False, description="estimate l online (off: the configured l, the thesis)")
    time_constant_s: PositiveFloat = Field(default=2.0, description="averaging time constant, s (mocap time)")
    min_samples: int = Field(default=60, ge=1, description="samples before the estimate replaces the configured l")
    max_relative_error: float = Field(default=0.15, gt=0, lt=1,
                                      description="samples further than this fraction from the configured l "
                                                  "are ignored (slack cable, marker swap), so the "
                                                  "estimate stays in that band")
    min_payload_height_m: float = Field(default=0.10, ge=0,
                                        description="samples with the payload marker lower (on the floor, the "
                                                    "cable slack) are ignored, m")


class CableLengthEstimator:
    """Running estimate of the cable length [m]; ``value_m`` is the configured length until it has data."""

    def __init__(self, config: CableEstimateConfig, configured_m: float) -> None:
        if not (math.isfinite(configured_m) and configured_m > 0):
            raise ValueError(f"configured cable length must be finite and > 0, got {configured_m}")
        self.config = config
        self.configured_m = float(configured_m)
        self._mean = float(configured_m)
        self._t: float | None = None
        self.samples = 0
        self.ignored = 0

    @property
    def ready(self) -> bool:
        return self.config.enabled and self.samples >= self.config.min_samples

    @property
    def value_m(self) -> float:
        return self._mean if self.ready else self.configured_m

    def update(self, t_s: float, measured_m: float | None, payload_height_m: float) -> bool:
        """Take one frame's measured length (None: payload not seen); True if the sample counted."""
        c = self.config
        if not c.enabled or measured_m is None:
            return False
        if not (math.isfinite(measured_m) and math.isfinite(payload_height_m) and math.isfinite(t_s)) \
                or payload_height_m < c.min_payload_height_m \
                or abs(measured_m - self.configured_m) > c.max_relative_error * self.configured_m:
            self.ignored += 1
            return False
        if self.samples == 0:
            self._mean = float(measured_m)
        else:
            dt = max(0.0, t_s - self._t) if self._t is not None else 0.0
            # the first samples weigh like a plain mean (1/n), later ones by the time constant
            a = max(1.0 - math.exp(-dt / c.time_constant_s), 1.0 / (self.samples + 1))
            self._mean += a * (float(measured_m) - self._mean)
        self._t = float(t_s)
        self.samples += 1
        return True
