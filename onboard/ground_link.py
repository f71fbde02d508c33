"""The onboard process's Zenoh side: mocap in, goals and commands served, state/plan/status/events out.

Zenoh calls back on its own threads; everything that reaches the control loop goes through locks or
queues here, and the loop drains them once per cycle. Malformed messages are counted and dropped.
"""

from __future__ import annotations

import math
import queue
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import zenoh

from mavp import wire
from mavp.zenoh_config import peer_config

GoalValidator = Callable[[wire.GoalRequest], str | None]   # None: accept; else the reason to reject
CommandHandler = Callable[[wire.CommandRequest], str | None]


@dataclass
class LinkCounters:
    mocap_received: int = 0
    mocap_malformed: int = 0
    mocap_overflowed: int = 0
    goals_accepted: int = 0
    goals_rejected: int = 0
    commands_accepted: int = 0
    commands_rejected: int = 0
    queries_malformed: int = 0
    people_malformed: int = 0


@dataclass
class GroundLink:
    namespace: str
    listen: tuple[str, ...] = ()
    connect: tuple[str, ...] = ()
    counters: LinkCounters = field(default_factory=LinkCounters)
    mocap: queue.Queue[wire.MocapPose] = field(default_factory=lambda: queue.Queue(20000))
    goals: queue.Queue[wire.GoalRequest] = field(default_factory=queue.Queue)
    commands: queue.Queue[wire.CommandRequest] = field(default_factory=queue.Queue)
    obstacles: dict[str, wire.ObstacleInfo] = field(default_factory=dict)
    ground_alive: bool = False
    max_frame_seq: int = -1               # newest frame number of a vehicle pose received (lock-step handshake)
    ground_lost_at: float = -math.inf     # monotonic time the ground token vanished
    ground_seen_at: float = -math.inf     # monotonic time of the last sign of life
    on_mocap: Callable[[wire.MocapPose], None] | None = None
    validate_goal: GoalValidator | None = None
    validate_command: CommandHandler | None = None
    mocap_keep_latest: int | None = None  # a ring of the newest poses, drained by our thread (MocapSubscriber)
    _lock: threading.Lock = field(default_factory=threading.Lock)
    _session: Any = None
    _decls: list[Any] = field(default_factory=list)
    _pubs: dict[str, Any] = field(default_factory=dict)

    def open(self) -> None:
        ns = self.namespace
        self._session = zenoh.open(peer_config(listen=self.listen, connect=self.connect))
        s = self._session
        self._mocap_sub = wire.MocapSubscriber(s, ns, callback=self._mocap_cb, keep_latest=self.mocap_keep_latest)
        self._decls.append(s.declare_queryable(wire.key(ns, "goal"), self._goal_query))
        self._decls.append(s.declare_queryable(wire.key(ns, "cmd"), self._cmd_query))
        self._decls.append(s.declare_subscriber(wire.key(ns, "people"), self._people_cb))
        self._decls.append(s.liveliness().declare_subscriber(wire.alive_key(ns, "ground"), self._alive_cb,
                                                             history=True))
        self._token = s.liveliness().declare_token(wire.alive_key(ns, "onboard"))
        for topic in ("state", "plan", "status", "events"):
            self._pubs[topic] = s.declare_publisher(wire.key(ns, topic),
                                                    congestion_control=zenoh.CongestionControl.DROP)

    def close(self) -> None:
        if self._session is None:
            return
        self._mocap_sub.close()
        for d in self._decls:
            d.undeclare()
        for p in self._pubs.values():
            p.undeclare()
        self._token.undeclare()
        self._session.close()
        self._session = None

    # --- inbound -----------------------------------------------------------------------------------
    def _mocap_cb(self, pose: wire.MocapPose) -> None:
        self.counters.mocap_received += 1
        # the handshake counts the vehicle's poses: the simulator sends the vehicle last in its frame, so
        # with it the frame's payload and people are in too (counting any body let a lock-step cycle start
        # before the payload of its newest frame had arrived, and the same seed flew differently)
        count = pose.body == "vehicle" and pose.frame_seq > self.max_frame_seq
        if self.on_mocap is not None:
            self.on_mocap(pose)
            if count:  # only now: a lock-step loop waiting on it then finds the pose already used
                self.max_frame_seq = pose.frame_seq
            return
        if count:
            self.max_frame_seq = pose.frame_seq
        try:
            self.mocap.put_nowait(pose)
        except queue.Full:
            self.counters.mocap_overflowed += 1

    def mocap_malformed(self) -> int:
        """Malformed mocap messages counted (and dropped) by the subscriber."""
        return int(self._mocap_sub.malformed) if self._session is not None else self.counters.mocap_malformed

    def _alive_cb(self, sample: Any) -> None:
        now = time.monotonic()
        with self._lock:
            if sample.kind == zenoh.SampleKind.PUT:
                self.ground_alive = True
                self.ground_seen_at = now
            else:
                self.ground_alive = False
                self.ground_lost_at = now

    def ground_link_age_s(self) -> float:
        """0 while the ground's liveliness token is present; else the seconds since it vanished."""
        with self._lock:
            if self.ground_alive:
                return 0.0
            return time.monotonic() - self.ground_lost_at if self.ground_lost_at > -math.inf else math.inf

    def _people_cb(self, sample: Any) -> None:
        try:
            msg = wire.decode(bytes(sample.payload.to_bytes()), expect=wire.ObstacleList)
        except wire.WireError:
            self.counters.people_malformed += 1
            return
        assert isinstance(msg, wire.ObstacleList)
        with self._lock:
            self.obstacles = {o.name: o for o in msg.obstacles}

    def obstacle_info(self) -> dict[str, wire.ObstacleInfo]:
        with self._lock:
            return dict(self.obstacles)

    def _reply(self, query: Any, accepted: bool, reason: str) -> None:
        query.reply(query.key_expr, wire.encode(wire.Reply(stamp_s=time.time(), accepted=accepted,
                                                           reason=reason)))

    def _decode_query(self, query: Any, kind: type) -> Any:
        payload = query.payload
        if payload is None:
            raise wire.WireError("query carries no payload")
        return wire.decode(bytes(payload.to_bytes()), expect=kind)

    def _goal_query(self, query: Any) -> None:
        try:
            goal = self._decode_query(query, wire.GoalRequest)
        except wire.WireError as exc:
            self.counters.queries_malformed += 1
            self._reply(query, False, f"malformed goal: {exc}")
            return
        reason = self.validate_goal(goal) if self.validate_goal is not None else None
        if reason is None:
            self.counters.goals_accepted += 1
            self.goals.put(goal)
            self._reply(query, True, "")
        else:
            self.counters.goals_rejected += 1
            self._reply(query, False, reason)

    def _cmd_query(self, query: Any) -> None:
        try:
            cmd = self._decode_query(query, wire.CommandRequest)
        except wire.WireError as exc:
            self.counters.queries_malformed += 1
            self._reply(query, False, f"malformed command: {exc}")
            return
        reason = None
        if cmd.command not in wire.COMMANDS:
            reason = f"unknown command {cmd.command!r}; commands: {', '.join(wire.COMMANDS)}"
        elif self.validate_command is not None:
            reason = self.validate_command(cmd)
        if reason is None:
            self.counters.commands_accepted += 1
            self.commands.put(cmd)
            self._reply(query, True, "")
        else:
            self.counters.commands_rejected += 1
            self._reply(query, False, reason)

    # --- outbound ----------------------------------------------------------------------------------
    def publish(self, topic: str, msg: wire.Message) -> None:
        pub = self._pubs.get(topic)
        if pub is not None:
            pub.put(wire.encode(msg))

    def event(self, stamp_s: float, text: str) -> None:
        self.publish("events", wire.EventMsg(stamp_s=stamp_s, source="onboard", text=text))
