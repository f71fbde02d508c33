"""Helpers of the ground-station tests: waiting for a condition, a stand-in onboard process."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import zenoh

from groundstation.ground import GroundStation
from mavp.wire import (
    CommandRequest,
    GoalRequest,
    Reply,
    VehicleState,
    WireError,
    alive_key,
    decode,
    encode,
    key,
)

VEHICLE = "testv"


def wait_for(cond: Callable[[], Any], timeout_s: float = 10.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if cond():
            return True
        time.sleep(0.01)
    return bool(cond())


class StandInOnboard:
    """Goal and cmd queryables with a decision rule, an ``onboard`` liveliness token, a state publisher."""

    def __init__(self, session: zenoh.Session, vehicle: str = VEHICLE,
                 decide: Callable[[Any], tuple[bool, str]] | None = None, token: bool = True) -> None:
        self.session = session
        self.vehicle = vehicle
        self.decide = decide or (lambda req: (True, ""))
        self.goals: list[GoalRequest] = []
        self.commands: list[CommandRequest] = []
        self.malformed = 0
        self._q = [session.declare_queryable(key(vehicle, "goal"), self._on_query),
                   session.declare_queryable(key(vehicle, "cmd"), self._on_query)]
        self._token = session.liveliness().declare_token(alive_key(vehicle, "onboard")) if token else None
        self._state_pub = session.declare_publisher(key(vehicle, "state"))

    def _on_query(self, query: Any) -> None:
        try:
            req = decode(bytes(query.payload.to_bytes()), (GoalRequest, CommandRequest))
        except (WireError, AttributeError) as exc:
            self.malformed += 1
            query.reply_err(f"malformed request: {exc}".encode())
            return
        if isinstance(req, GoalRequest):
            self.goals.append(req)
        elif isinstance(req, CommandRequest):
            self.commands.append(req)
        ok, reason = self.decide(req)
        query.reply(query.key_expr, encode(Reply(stamp_s=req.stamp_s, accepted=ok, reason=reason)))

    def publish_state(self, pos: tuple[float, float, float], goal_id: int = -1) -> None:
        self._state_pub.put(encode(VehicleState(
            stamp_s=time.time(), flight_state="flying", autopilot_mode="GUIDED", armed=True, pos_enu_m=pos,
            vel_enu_m_s=(0.0, 0.0, 0.0), payload_pos_enu_m=(pos[0], pos[1], pos[2] - 1.0), swing_rad=(0.0, 0.0),
            estimator_healthy=True, goal_id=goal_id)))

    def vanish(self) -> None:
        if self._token is not None:
            self._token.undeclare()
            self._token = None

    def close(self) -> None:
        for q in self._q:
            q.undeclare()
        self._q.clear()
        self._state_pub.undeclare()
        self.vanish()


@contextmanager
def running(station: GroundStation) -> Iterator[GroundStation]:
    """The station running in a thread for the with-block; stopped and joined after it."""
    stop = threading.Event()
    with station:
        th = threading.Thread(target=station.run, kwargs={"stop": stop}, daemon=True)
        th.start()
        try:
            yield station
        finally:
            stop.set()
            th.join(timeout=5)
