"""The simulated autopilot's parameter server (MAVLink parameter protocol, ArduCopter names and units).

Only parameters that change the simulator's behaviour exist. Units are ArduCopter's (cm/s, cdeg), so a
client written for ArduCopter sets the same numbers here. Each parameter has a legal range; a PARAM_SET
outside it is clamped to the range and the outcome says so (the MAVLink layer adds a STATUSTEXT);
a NaN/inf value or an unknown name is refused and the value is left unchanged. (Real ArduPilot stores
out-of-range values silently; clamping is this simulator's safer choice.)

Integer parameters are sent ArduPilot style: ``param_value`` carries the number itself (not its bytes),
``param_type`` names the integer type.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum, IntEnum


class ParamType(IntEnum):
    """MAV_PARAM_TYPE values used here."""

    INT8 = 2
    INT16 = 4
    INT32 = 6
    REAL32 = 9


class SetResult(Enum):
    OK = "ok"
    CLAMPED = "clamped"
    UNKNOWN = "unknown"
    NOT_FINITE = "not finite"


@dataclass(frozen=True)
class ParamSpec:
    name: str
    default: float
    minimum: float
    maximum: float
    ptype: ParamType = ParamType.REAL32
    doc: str = ""


STREAM_RATE_LINKS = 4   # SR0_EXTRA1 .. SR3_EXTRA1, as ArduCopter's SRn_ per MAVLink serial port

# GUID_OPTIONS bit 3: SET_ATTITUDE_TARGET's thrust field is thrust, not a climb rate (ArduCopter).
GUID_OPTIONS_SET_ATTITUDE_TARGET_THRUST = 8

SPECS: tuple[ParamSpec, ...] = (
    ParamSpec("SYSID_THISMAV", 1, 1, 255, ParamType.INT16, "MAVLink system id of this vehicle"),
    ParamSpec("GUID_TIMEOUT", 3.0, 0.1, 5.0, ParamType.REAL32,
              "s without a new attitude setpoint in GUIDED before the vehicle levels and holds altitude"),
    ParamSpec("GUID_OPTIONS", 0, 0, 65535, ParamType.INT32,
              "bitmask; bit 3 (8): SET_ATTITUDE_TARGET thrust is raw thrust, not climb rate"),
    ParamSpec("WPNAV_SPEED", 500, 10, 2000, ParamType.REAL32, "cm/s, horizontal speed limit of GUIDED"),
    ParamSpec("WPNAV_SPEED_UP", 250, 10, 1000, ParamType.REAL32,
              "cm/s, climb rate at thrust 1.0 (and the take-off climb rate)"),
    ParamSpec("WPNAV_SPEED_DN", 150, 10, 500, ParamType.REAL32, "cm/s, descent rate at thrust 0.0"),
    ParamSpec("PILOT_TKOFF_ALT", 100, 0, 1000, ParamType.REAL32,
              "cm, take-off altitude used when NAV_TAKEOFF gives none (ArduCopter's default is 0)"),
    ParamSpec("ANGLE_MAX", 3000, 1000, 8000, ParamType.INT16, "cdeg, tilt limit"),
    ParamSpec("LAND_SPEED", 50, 30, 200, ParamType.INT16, "cm/s, final descent rate of LAND"),
    ParamSpec("DISARM_DELAY", 10, 0, 127, ParamType.INT8,
              "s on the ground armed and idle before auto-disarm (0: never)"),
    ParamSpec("PSC_POSXY_P", 1.0, 0.0, 5.0, ParamType.REAL32, "1/s, horizontal position gain"),
    ParamSpec("PSC_VELXY_P", 2.0, 0.0, 10.0, ParamType.REAL32, "1/s, horizontal velocity gain"),
    ParamSpec("PSC_VELXY_I", 0.5, 0.0, 10.0, ParamType.REAL32, "1/s^2, horizontal velocity integral gain"),
    ParamSpec("PSC_POSZ_P", 1.5, 0.0, 5.0, ParamType.REAL32, "1/s, vertical position gain"),
    ParamSpec("MOT_THST_HOVER", 0.35, 0.125, 0.6875, ParamType.REAL32,
              "hover thrust (0..1), used when GUID_OPTIONS makes thrust raw"),
    ParamSpec("ARMING_CHECK", 1, 0, 1, ParamType.INT32, "1: refuse arming in non-armable modes"),
    ParamSpec("FRAME_CLASS", 1, 1, 1, ParamType.INT8, "1: quad (read only in effect)"),
    *(ParamSpec(f"SR{i}_EXTRA1", 20, 0, 50, ParamType.INT16,
                f"Hz, ATTITUDE on MAVLink link {i} (the bridge's --mavlink order; ATTITUDE_QUATERNION at half the "
                "rate); 0: neither until a client asks (SET_MESSAGE_INTERVAL, REQUEST_DATA_STREAM), and no "
                "ATTITUDE in lock-step's end-of-period markers either")
      for i in range(STREAM_RATE_LINKS)),
)


class ParamServer:
    """Named float values with ranges, in a fixed order (the PARAM_VALUE index)."""

    def __init__(self, overrides: dict[str, float] | None = None) -> None:
        self._specs = {s.name: s for s in SPECS}
        self._order = [s.name for s in SPECS]
        self._values = {s.name: float(s.default) for s in SPECS}
        for name, value in (overrides or {}).items():
            result, _ = self.set(name, value)
            if result in (SetResult.UNKNOWN, SetResult.NOT_FINITE):
                raise KeyError(f"parameter override {name}={value!r}: {result.value}; "
                               f"known: {', '.join(self._order)}")

    def __len__(self) -> int:
        return len(self._order)

    def __contains__(self, name: object) -> bool:
        return name in self._values

    def names(self) -> list[str]:
        return list(self._order)

    def spec(self, name: str) -> ParamSpec:
        return self._specs[name]

    def get(self, name: str) -> float:
        return self._values[name]

    def __getitem__(self, name: str) -> float:
        return self._values[name]

    def index(self, name: str) -> int:
        return self._order.index(name)

    def by_index(self, i: int) -> str | None:
        return self._order[i] if 0 <= i < len(self._order) else None

    def set(self, name: str, value: float) -> tuple[SetResult, float | None]:
        """Set a value; return the outcome and the value now stored (None if unknown)."""
        spec = self._specs.get(name)
        if spec is None:
            return SetResult.UNKNOWN, None
        try:
            v = float(value)
        except (TypeError, ValueError):
            return SetResult.NOT_FINITE, self._values[name]
        if not math.isfinite(v):
            return SetResult.NOT_FINITE, self._values[name]
        if spec.ptype != ParamType.REAL32:
            v = float(round(v))
        clamped = min(max(v, spec.minimum), spec.maximum)
        self._values[name] = clamped
        return (SetResult.CLAMPED if clamped != v else SetResult.OK), clamped
