"""The lock-step bridge's own MAVLink commands, for the bridge and its clients (no pymavlink needed to import).

``MAV_CMD_STEP`` (MAV_CMD_USER_1): advance ``param1`` periods. ``MAV_CMD_HOLD`` (MAV_CMD_USER_2): no period
may end after ``param1`` [s of simulated time]; ``param1 < 0`` releases it. Their semantics:
:mod:`sim_bridge.bridge`, "Clocks".
"""

from __future__ import annotations

__all__ = ["MAV_CMD_HOLD", "MAV_CMD_STEP", "hold_ms"]

MAV_CMD_STEP = 31010  # MAV_CMD_USER_1
MAV_CMD_HOLD = 31011  # MAV_CMD_USER_2


def hold_ms(at_s: float) -> int:
    """A hold's time as its acknowledgement carries it (COMMAND_ACK ``result_param2``, int32 ms), so that a
    client can tell which hold was reached."""
    return round(min(at_s, 2e6) * 1000.0)
