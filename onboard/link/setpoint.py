"""From the planner's input u (model convention) to ArduCopter's SET_ATTITUDE_TARGET fields.

The model's input is u = [pitch_cmd_rad, roll_cmd_rad, climb_rate_cmd_m_s] about a body whose x axis is
ENU east (article II-B.1). On the wire (ArduCopter GUIDED / GUIDED_NOGPS, type_mask 7):

* ``q`` rotates NED into body FRD, [w, x, y, z], unit; yaw absolute (we hold the vehicle's heading);
* ``thrust`` is a climb-rate command by default: 0.5 holds altitude, 0.5 -> 1 maps to 0 -> WPNAV_SPEED_UP,
  0.5 -> 0 maps to 0 -> -WPNAV_SPEED_DN (cm/s parameters read from the autopilot).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from mavp.frames import q_body_to_ned_from_model_tilt
from onboard.planner.types import Setpoint

TYPE_MASK_IGNORE_BODY_RATES = 7


class SetpointError(ValueError):
    """A setpoint holds NaN/inf or cannot be mapped."""


@dataclass(frozen=True)
class ClimbRateMapping:
    """ArduCopter's climb-rate reading of the thrust field (WPNAV_SPEED_UP/DN in cm/s)."""

    speed_up_m_s: float = 2.5
    speed_dn_m_s: float = 1.5

    @staticmethod
    def from_params(wpnav_speed_up_cm_s: float, wpnav_speed_dn_cm_s: float) -> ClimbRateMapping:
        return ClimbRateMapping(abs(wpnav_speed_up_cm_s) / 100.0, abs(wpnav_speed_dn_cm_s) / 100.0)

    def thrust_from_climb_rate(self, climb_m_s: float) -> float:
        if not math.isfinite(climb_m_s):
            raise SetpointError(f"climb rate {climb_m_s} is not finite")
        if climb_m_s >= 0:
            return min(1.0, 0.5 + 0.5 * climb_m_s / self.speed_up_m_s)
        return max(0.0, 0.5 + 0.5 * climb_m_s / self.speed_dn_m_s)

    def climb_rate_from_thrust(self, thrust: float) -> float:
        t = min(1.0, max(0.0, thrust))
        return (t - 0.5) * 2.0 * (self.speed_up_m_s if t >= 0.5 else self.speed_dn_m_s)


def attitude_target_fields(sp: Setpoint, yaw_ned_rad: float,
                           mapping: ClimbRateMapping) -> tuple[list[float], float]:
    """(q_wxyz NED->FRD body attitude, thrust) for SET_ATTITUDE_TARGET."""
    vals = (sp.pitch_cmd_rad, sp.roll_cmd_rad, sp.climb_rate_cmd_m_s, yaw_ned_rad)
    if not all(math.isfinite(v) for v in vals):
        raise SetpointError(f"setpoint holds NaN/inf: {sp}, yaw {yaw_ned_rad}")
    q = q_body_to_ned_from_model_tilt(sp.pitch_cmd_rad, sp.roll_cmd_rad, yaw_ned_rad)
    return [float(c) for c in q], mapping.thrust_from_climb_rate(sp.climb_rate_cmd_m_s)
