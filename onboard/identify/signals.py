"""The excitation inputs of the thesis' identification flights (report Section 7-1) and the flight plan.

* **Pitch, roll** (Section 7-1-2): a square wave of amplitude 5 deg at 0.5 Hz for 15 s, inside the
  attitude loop's bandwidth (1.1 Hz, eq 7-1). With linear drag (v' = a - (k/m) v) the position is
  x = (integral of a - v) / (k/m). A plain square wave starting at +A has an integral of a swinging
  between 0 and g tan(A) P/2, so the vehicle settles g tan(A) P/4 / (k/m) away from its start (0.8 m for
  the Bebop, k/m = 0.55/s); with ``centred`` the first half period is halved (a quarter period), the
  integral swings about zero and the vehicle about its start point (+/-0.1 m, plus the attitude lag's
  small transient). Same frequencies, same levels.
* **Climb rate** (Section 7-1-3): a pulse of 1 m/s for 1 s. Here each run is an up pulse, a rest, a down
  pulse and a rest (the rests show the response settle), so a run returns to its height.
"""

from __future__ import annotations

import math

from pydantic import Field, field_validator, model_validator

from mavp.schema import StrictModel

Vec3 = tuple[float, float, float]
CHANNEL_NAMES = ("pitch", "roll", "climb")


def square_wave(t_rel_s: float, amplitude: float, frequency_hz: float, centred: bool = True) -> float:
    """+A first, switching every half period; ``centred``: the first +A lasts a quarter period."""
    half = 0.5 / frequency_hz
    shift = 0.5 * half if centred else 0.0
    return amplitude if math.floor((t_rel_s + shift) / half) % 2 == 0 else -amplitude


def climb_pulses(t_rel_s: float, amplitude: float, width_s: float, rest_s: float) -> float:
    """+A for ``width_s``, 0 for ``rest_s``, -A for ``width_s``, 0 for ``rest_s``."""
    if t_rel_s < width_s:
        return amplitude
    if t_rel_s < width_s + rest_s:
        return 0.0
    if t_rel_s < 2.0 * width_s + rest_s:
        return -amplitude
    return 0.0


class SafetyBox(StrictModel):
    """Abort (LAND) when the vehicle leaves this box, ENU [m] (default: the thesis workspace, inset)."""

    min_m: Vec3 = (-2.6, -1.2, 0.3)
    max_m: Vec3 = (2.6, 1.2, 2.4)

    @model_validator(mode="after")
    def _ordered(self) -> SafetyBox:
        if not all(a < b for a, b in zip(self.min_m, self.max_m, strict=True)):
            raise ValueError(f"safety box min {self.min_m} must be below max {self.max_m} on every axis")
        return self

    def contains(self, p: tuple[float, float, float] | list[float]) -> bool:
        return all(lo <= v <= hi for lo, v, hi in zip(self.min_m, p, self.max_m, strict=True))


class HoldGains(StrictModel):
    """The position-hold outer loop on the channels not being excited.

    a = kp (p_ref - p) - kd v (horizontal), pitch = atan(a_x / g), roll = -atan(a_y / g) (inverse of
    article eq 3 at hover thrust), |tilt| <= max_tilt_deg; climb = sat(kp_z (z_ref - z), max_climb_m_s).
    """

    kp_xy: float = Field(default=1.2, gt=0, description="[1/s^2]")
    kd_xy: float = Field(default=1.6, ge=0, description="[1/s]")
    kp_z: float = Field(default=1.5, gt=0, description="[1/s]")
    max_tilt_deg: float = Field(default=8.0, gt=0, le=20)
    max_climb_m_s: float = Field(default=0.8, gt=0, le=2)


class ExcitationConfig(StrictModel):
    """The excitation flight (``mavp excite --config FILE``); defaults are the thesis' (Section 7-1)."""

    channels: tuple[str, ...] = CHANNEL_NAMES
    runs: int = Field(default=2, ge=1, le=10, description="runs per channel: first half estimates, rest validates")
    tilt_amplitude_deg: float = Field(default=5.0, gt=0, le=15)
    square_frequency_hz: float = Field(default=0.5, gt=0, le=5)
    square_duration_s: float = Field(default=15.0, gt=0, le=120)
    centred_square: bool = True
    climb_amplitude_m_s: float = Field(default=1.0, gt=0, le=2)
    pulse_width_s: float = Field(default=1.0, gt=0, le=5)
    pulse_rest_s: float = Field(default=3.0, ge=0, le=20)
    settle_s: float = Field(default=3.0, ge=0.5, le=30, description="hold before every run [s]")
    recover_tolerance_m: float = Field(default=0.15, gt=0)
    recover_timeout_s: float = Field(default=15.0, gt=0)
    takeoff_alt_m: float = Field(default=1.2, gt=0.2, le=2.5)
    hold_point_enu_m: Vec3 | None = Field(default=None, description="None: above the take-off point")
    safety_box: SafetyBox = Field(default_factory=SafetyBox)
    hold: HoldGains = Field(default_factory=HoldGains)
    rate_hz: float = Field(default=20.0, ge=5, le=100, description="real-time setpoint rate")
    mocap_timeout_s: float = Field(default=0.5, gt=0, description="abort when mocap is older")
    max_tilt_abort_deg: float = Field(default=20.0, gt=0, le=45)
    land_at_end: bool = True

    @field_validator("channels")
    @classmethod
    def _channels(cls, v: tuple[str, ...]) -> tuple[str, ...]:
        bad = [c for c in v if c not in CHANNEL_NAMES]
        if bad or not v:
            raise ValueError(f"channels {list(v)}: each must be one of {', '.join(CHANNEL_NAMES)}")
        return v

    def excitation_duration_s(self, channel: str) -> float:
        if channel == "climb":
            return 2.0 * (self.pulse_width_s + self.pulse_rest_s)
        return self.square_duration_s

    def excitation(self, channel: str, t_rel_s: float) -> float:
        """The excited channel's command at ``t_rel_s`` into the run (rad, or m/s for climb)."""
        if channel == "climb":
            return climb_pulses(t_rel_s, self.climb_amplitude_m_s, self.pulse_width_s, self.pulse_rest_s)
        return square_wave(t_rel_s, math.radians(self.tilt_amplitude_deg), self.square_frequency_hz,
                           self.centred_square)
