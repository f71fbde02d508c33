"""The ground side of the wire, as a small Python API (used by ``mavp ground``, ``mavp goal``, ``mavp sim``
and tests, in-process)::

    client = GroundClient(session, "mavp1")
    reply = client.send_goal((1.0, 0.0, 1.2))        # Reply(accepted, reason) from the onboard queryable
    reply = client.send_command("takeoff")
    client.on_state(callback); client.state           # latest VehicleState (also status, events)
    client.close()

Queries go to ``key(v, "goal")`` / ``key(v, "cmd")``. Routes take a moment to form after a session opens:
a query that reaches no queryable at all comes back at once with no reply, so :meth:`GroundClient.query`
re-sends until the first reply or the timeout (the onboard process never saw the earlier copies, so the
repetition is harmless); no reply by the timeout raises :class:`NoAnswerError`. A reply that is a Zenoh
error (``query.reply_err``) becomes a rejected :class:`Reply` carrying its text; an undecodable reply is
counted in ``malformed`` and also returned as rejected.

Goal ids: ``goal_id`` increases per new goal (wire contract) also across separate ``mavp goal`` runs,
because a new id is ``max(last + 1, wall-clock milliseconds)``.
"""

from __future__ import annotations

import math
import threading
import time
from collections import deque
from collections.abc import Callable, Sequence
from typing import Any

from mavp.wire import (
    COMMANDS,
    CommandRequest,
    EventMsg,
    GoalOrbit,
    GoalRequest,
    GoalRoute,
    Reply,
    StatusMsg,
    VehicleState,
    WireError,
    alive_key,
    decode,
    encode,
    key,
)

Clock = Callable[[], float]


class NoAnswerError(TimeoutError):
    """No onboard process answered a goal or command query within the timeout."""


class InvalidGoalError(ValueError):
    """A goal that is refused before it is sent (not three finite numbers)."""


class GroundClient:
    """Goals, commands and the onboard's telemetry for one vehicle over an open ``zenoh.Session``.

    ``clock`` gives ``stamp_s`` of requests (the mocap clock when known: the ground process passes the
    latest mocap stamp extrapolated; default wall clock). Callbacks run on Zenoh's threads: keep them short.
    """

    def __init__(self, session: Any, vehicle: str, timeout_s: float = 2.0, clock: Clock = time.time,
                 source: str = "ground") -> None:
        self.session = session
        self.vehicle = vehicle
        self.timeout_s = timeout_s
        self.clock = clock
        self.source = source
        self.state: VehicleState | None = None
        self.status: StatusMsg | None = None
        self.events: deque[EventMsg] = deque(maxlen=50)
        self.peers: set[str] = set()
        self.malformed = 0
        self.last_error: str | None = None
        self.received = {"state": 0, "status": 0, "events": 0}
        self._last_goal_id = 0
        self._lock = threading.Lock()
        self._callbacks: dict[str, list[Callable[[Any], None]]] = {"state": [], "status": [], "events": [],
                                                                   "peer": []}
        self._subs: list[Any] = []
        self._event_pub: Any = None
        self._subscribed = False

    # --- requests ------------------------------------------------------------------------------
    def new_goal_id(self) -> int:
        with self._lock:
            self._last_goal_id = max(self._last_goal_id + 1, int(time.time() * 1000))
            return self._last_goal_id

    def send_goal(self, pos_enu_m: Sequence[float], goal_id: int | None = None, timeout_s: float | None = None,
                  wait_for_route: bool = True, orbit: GoalOrbit | None = None,
                  route: GoalRoute | None = None) -> Reply:
        """Ask the onboard process to fly to ``pos_enu_m`` (with ``orbit``: a goal moving on that ellipse,
        ``pos_enu_m`` its start; with ``route``: waypoints it flies in turn, ``pos_enu_m`` the first); a
        NaN/inf or wrong length is refused here. (``wait_for_route`` is Zenoh's: wait for a queryable.)"""
        pos = check_goal(pos_enu_m)
        for shape in (orbit, route):
            if shape is not None and (why := shape.problem()) is not None:
                raise InvalidGoalError(why)
        gid = self.new_goal_id() if goal_id is None else int(goal_id)
        req = GoalRequest(stamp_s=float(self.clock()), goal_id=gid, pos_enu_m=pos, source=self.source,
                          orbit=orbit, route=route)
        return self.query(key(self.vehicle, "goal"), encode(req), timeout_s, wait_for_route)

    def send_command(self, command: str, timeout_s: float | None = None, wait_for_route: bool = True) -> Reply:
        if command not in COMMANDS:
            raise ValueError(f"unknown command {command!r}; commands: {', '.join(COMMANDS)}")
        req = CommandRequest(stamp_s=float(self.clock()), command=command, source=self.source)
        return self.query(key(self.vehicle, "cmd"), encode(req), timeout_s, wait_for_route)

    def query(self, key_expr: str, payload: bytes, timeout_s: float | None = None,
              wait_for_route: bool = True) -> Reply:
        timeout = self.timeout_s if timeout_s is None else float(timeout_s)
        deadline = time.monotonic() + timeout
        while True:
            remaining = max(deadline - time.monotonic(), 1e-3)
            for reply in self.session.get(key_expr, payload=payload, timeout=remaining):
                if reply.ok is not None:
                    try:
                        msg = decode(bytes(reply.ok.payload.to_bytes()), Reply)
                    except WireError as exc:
                        self._count_malformed(str(exc))
                        return Reply(stamp_s=float(self.clock()), accepted=False, reason=f"malformed reply: {exc}")
                    if isinstance(msg, Reply):
                        return msg
                err = reply.err
                text = bytes(err.payload.to_bytes()).decode("utf-8", "replace") if err is not None else "?"
                if text == "Timeout":
                    raise NoAnswerError(f"no onboard process answered {key_expr} within {timeout:g} s "
                                        "(it was reached but did not reply)")
                return Reply(stamp_s=float(self.clock()), accepted=False, reason=f"error reply: {text}")
            if not wait_for_route or time.monotonic() >= deadline:
                raise NoAnswerError(f"no onboard process answered {key_expr} within {timeout:g} s "
                                    "(is `mavp onboard` running and connected?)")
            time.sleep(min(0.05, max(deadline - time.monotonic(), 0.0)))

    # --- telemetry -----------------------------------------------------------------------------
    def subscribe(self) -> None:
        """Declare the state/status/events subscribers and the liveliness watch (idempotent)."""
        if self._subscribed:
            return
        self._subscribed = True
        for topic, cls in (("state", VehicleState), ("status", StatusMsg), ("events", EventMsg)):
            self._subs.append(self.session.declare_subscriber(key(self.vehicle, topic), self._handler(topic, cls)))
        self._subs.append(self.session.liveliness().declare_subscriber(alive_key(self.vehicle), self._on_alive,
                                                                       history=True))

    def on_state(self, callback: Callable[[VehicleState], None]) -> None:
        self._callbacks["state"].append(callback)
        self.subscribe()

    def on_status(self, callback: Callable[[StatusMsg], None]) -> None:
        self._callbacks["status"].append(callback)
        self.subscribe()

    def on_event(self, callback: Callable[[EventMsg], None]) -> None:
        self._callbacks["events"].append(callback)
        self.subscribe()

    def on_peer(self, callback: Callable[[tuple[str, bool]], None]) -> None:
        """``callback((role, alive))`` when a liveliness token of this vehicle appears or vanishes."""
        self._callbacks["peer"].append(callback)
        self.subscribe()

    def _count_malformed(self, text: str) -> None:
        with self._lock:
            self.malformed += 1
            self.last_error = text

    def _handler(self, topic: str, cls: type) -> Callable[[Any], None]:
        def on_sample(sample: Any) -> None:
            try:
                msg = decode(bytes(sample.payload.to_bytes()), cls)
            except WireError as exc:
                self._count_malformed(f"{topic}: {exc}")
                return
            with self._lock:
                self.received[topic] += 1
            if topic == "state" and isinstance(msg, VehicleState):
                self.state = msg
            elif topic == "status" and isinstance(msg, StatusMsg):
                self.status = msg
            elif topic == "events" and isinstance(msg, EventMsg):
                self.events.append(msg)
            for cb in list(self._callbacks[topic]):
                cb(msg)
        return on_sample

    def _on_alive(self, sample: Any) -> None:
        import zenoh

        role = str(sample.key_expr).rsplit("/", 1)[-1]
        alive = sample.kind == zenoh.SampleKind.PUT
        with self._lock:
            if alive:
                self.peers.add(role)
            else:
                self.peers.discard(role)
        for cb in list(self._callbacks["peer"]):
            cb((role, alive))

    def publish_event(self, text: str) -> None:
        if self._event_pub is None:
            import zenoh

            self._event_pub = self.session.declare_publisher(
                key(self.vehicle, "events"), congestion_control=zenoh.CongestionControl.BLOCK)
        self._event_pub.put(encode(EventMsg(stamp_s=float(self.clock()), source=self.source, text=text)))

    def close(self) -> None:
        for sub in self._subs:
            sub.undeclare()
        self._subs.clear()
        if self._event_pub is not None:
            self._event_pub.undeclare()
            self._event_pub = None
        self._subscribed = False

    def __enter__(self) -> GroundClient:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def check_goal(pos_enu_m: Sequence[float]) -> tuple[float, float, float]:
    """Three finite floats, or :class:`InvalidGoalError` naming what is wrong."""
    try:
        vals = [float(v) for v in pos_enu_m]
    except (TypeError, ValueError):
        raise InvalidGoalError(f"goal {pos_enu_m!r} is not three numbers") from None
    if len(vals) != 3:
        raise InvalidGoalError(f"goal needs 3 coordinates (x, y, z ENU, m), got {len(vals)}")
    if not all(math.isfinite(v) for v in vals):
        raise InvalidGoalError(f"goal {tuple(vals)} has a non-finite coordinate (NaN or inf): not sent")
    return (vals[0], vals[1], vals[2])
