"""Hypothesis strategies for hostile MAVLink input: valid-CRC frames of any message with any field values.

Fields are drawn by their wire type: floats include NaN, +-inf, -0 and the float32 extremes; integers span
their whole range; target ids are mostly this vehicle (1) or broadcast (0) so the handlers are reached,
sometimes anything. Frames are packed by pymavlink itself, so CRC and length are right and only the
contents are hostile.
"""

from __future__ import annotations

import os
from typing import Any

from hypothesis import strategies as st

os.environ.setdefault("MAVLINK20", "1")
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

mav: Any = mavlink2

INT_RANGES = {
    "int8_t": (-(2**7), 2**7 - 1), "uint8_t": (0, 2**8 - 1),
    "int16_t": (-(2**15), 2**15 - 1), "uint16_t": (0, 2**16 - 1),
    "int32_t": (-(2**31), 2**31 - 1), "uint32_t": (0, 2**32 - 1),
    "int64_t": (-(2**63), 2**63 - 1), "uint64_t": (0, 2**64 - 1),
    "uint8_t_mavlink_version": (0, 2**8 - 1),
}
F32_MAX = 3.4028234663852886e38
SPECIAL_FLOATS = [0.0, -0.0, 1.0, -1.0, float("nan"), float("inf"), float("-inf"), F32_MAX, -F32_MAX,
                  1e-45, 2989.0, 21196.0, 4.0, 20.0, 1e9]
HANDLED = ["COMMAND_LONG", "COMMAND_INT", "SET_ATTITUDE_TARGET", "SET_POSITION_TARGET_LOCAL_NED", "PARAM_SET",
           "PARAM_REQUEST_READ", "PARAM_REQUEST_LIST", "SET_MODE", "REQUEST_DATA_STREAM", "HEARTBEAT"]
COMMANDS = [mav.MAV_CMD_COMPONENT_ARM_DISARM, mav.MAV_CMD_DO_SET_MODE, mav.MAV_CMD_NAV_TAKEOFF,
            mav.MAV_CMD_NAV_LAND, mav.MAV_CMD_REQUEST_MESSAGE, mav.MAV_CMD_SET_MESSAGE_INTERVAL,
            mav.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES, mav.MAV_CMD_GET_HOME_POSITION, mav.MAV_CMD_USER_1]
PARAM_NAMES = [b"GUID_TIMEOUT", b"GUID_OPTIONS", b"ANGLE_MAX", b"WPNAV_SPEED_UP", b"WPNAV_SPEED_DN",
               b"SYSID_THISMAV", b"NOPE", b""]
# SETUP_SIGNING changes who may talk at all; it has its own test
EXCLUDED = {"SETUP_SIGNING"}
ALL_MESSAGES = sorted(c.msgname for c in mavlink2.mavlink_map.values() if c.msgname not in EXCLUDED)
BY_NAME = {c.msgname: c for c in mavlink2.mavlink_map.values()}


def floats(width: int = 32) -> st.SearchStrategy[float]:
    return st.one_of(st.sampled_from(SPECIAL_FLOATS),
                     st.floats(allow_nan=True, allow_infinity=True, width=width))  # type: ignore[arg-type]


def scalar(ftype: str, name: str) -> st.SearchStrategy[Any]:
    if ftype == "float":
        return floats(32)
    if ftype == "double":
        return floats(64)
    lo, hi = INT_RANGES[ftype]
    # favoured values by field name, kept inside the field's own wire range (HIGH_LATENCY2's custom_mode is a
    # uint16, not COMMAND_LONG's uint32: an out-of-range draw made pymavlink's pack raise mid-generation)
    favoured = {"target_system": [0, 1, 1, 1], "target_component": [0, 1, 1, 1], "command": COMMANDS,
                "custom_mode": [0, 2, 4, 5, 9, 20]}.get(name, [lo, hi, 0, 1])
    favoured = [v for v in favoured if lo <= v <= hi] or [lo, hi]
    return st.one_of(st.sampled_from(favoured), st.integers(lo, hi))


def field_values(cls: Any) -> st.SearchStrategy[list[Any]]:
    parts: list[st.SearchStrategy[Any]] = []
    lengths = dict(zip(cls.ordered_fieldnames, cls.array_lengths, strict=True))  # array_lengths: wire order
    for name, ftype in zip(cls.fieldnames, cls.fieldtypes, strict=True):
        n = lengths[name]
        if ftype == "char":
            if name == "param_id":
                parts.append(st.one_of(st.sampled_from(PARAM_NAMES), st.binary(max_size=n)))
            else:
                parts.append(st.binary(max_size=max(n, 1)))
        elif n:
            parts.append(st.lists(scalar(ftype, name), min_size=n, max_size=n))
        else:
            parts.append(scalar(ftype, name))
    return st.tuples(*parts).map(list)


@st.composite
def messages(draw: st.DrawFn, names: list[str] | None = None) -> Any:
    """A pymavlink message object of one of ``names`` (default: mostly handled ones, sometimes any)."""
    if names is None:
        name = draw(st.one_of(st.sampled_from(HANDLED), st.sampled_from(ALL_MESSAGES)))
    else:
        name = draw(st.sampled_from(names))
    cls = BY_NAME[name]
    return cls(*draw(field_values(cls)))


def pack(msg: Any, src_system: int = 255, src_component: int = 190, mav_obj: Any = None) -> bytes:
    """The frame as ``mav_obj`` (default: an unsigned MAVLink 2 encoder) puts it on the wire."""
    m = mav_obj if mav_obj is not None else mavlink2.MAVLink(None, srcSystem=src_system, srcComponent=src_component)
    return bytes(msg.pack(m))


def frames(names: list[str] | None = None) -> st.SearchStrategy[bytes]:
    return messages(names).map(pack)
