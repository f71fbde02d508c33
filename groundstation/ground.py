"""The ground process (``mavp ground``): mocap in, the vehicle's mocap stream out, people, goals, log.

Each loop turn (:meth:`GroundStation.step`) polls the mocap source, maps the bodies
(:class:`groundstation.frames.BodyMapper`), puts each pose on ``mocap_key(v, body)`` (congestion control
BLOCK, express) and logs it (``/mocap/<body>``, :mod:`mavp.mocaplog`). At ``people_rate_hz``
(1 Hz) it publishes :class:`mavp.wire.ObstacleList` on ``key(v, "people")``: the configured obstacles, and
(with ``bodies.forward_unlisted``) every other body seen, listed as a person of the default size (an
unknown tracked thing is kept clear of like a person). A liveliness token ``alive_key(v, "ground")`` says
the ground station is up. A goal program, if configured, runs on its own thread (:mod:`groundstation.goals`).

Events (published on ``key(v, "events")``, shown, logged): mocap healthy/unhealthy transitions, onboard
process appearing/vanishing (liveliness), goal replies (a moving goal only when accepted/rejected
changes), start and stop.

With ``web.enabled`` the operator's browser page (:mod:`groundstation.web`) runs on a thread of this process;
its goals and commands go through :meth:`GroundStation.send_goal` / :meth:`GroundStation.send_command`.

Log topics (MCAP, :class:`mavp.flightlog.FlightLog`, process "ground"): ``/mocap/<body>`` (as published),
``/ground/goal`` (goal_id, pos_enu_m, accepted, reason, error), ``/ground/cmd``, ``/events`` (every
EventMsg received, ours included), ``/ground/people`` (each ObstacleList), ``/ground/health`` (1 Hz).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

from groundstation.client import GroundClient, NoAnswerError, check_goal
from groundstation.config import PERSON_SIZE_M, GroundConfig
from groundstation.frames import BodyMapper, FrameTransform
from groundstation.goals import GoalIntent, GoalRunner, make_program
from groundstation.sources import MocapSource, make_source
from groundstation.view import StatusView
from mavp.flightlog import FlightLog
from mavp.mocaplog import log_mocap
from mavp.wire import (
    EventMsg,
    MocapPose,
    ObstacleInfo,
    ObstacleList,
    Reply,
    alive_key,
    check_name,
    encode,
    key,
    mocap_key,
)


class PosePublisher:
    """One declared publisher per body on ``mocap_key(vehicle, body)``; BLOCK, express (as the simulator's)."""

    def __init__(self, session: Any, vehicle: str) -> None:
        import zenoh

        self.session = session
        self.vehicle = check_name(vehicle, "vehicle")
        self._zenoh = zenoh
        self._pubs: dict[str, Any] = {}
        self.published = 0

    def publish(self, pose: MocapPose) -> None:
        pub = self._pubs.get(pose.body)
        if pub is None:
            pub = self._pubs[pose.body] = self.session.declare_publisher(
                mocap_key(self.vehicle, pose.body), congestion_control=self._zenoh.CongestionControl.BLOCK,
                express=True)
        pub.put(encode(pose))
        self.published += 1

    def close(self) -> None:
        for pub in self._pubs.values():
            pub.undeclare()
        self._pubs.clear()


class GroundStation:
    """Owns the source, the publishers, the client and the goal runner; :meth:`run` drives them."""

    def __init__(self, config: GroundConfig, session: Any, source: MocapSource | None = None,
                 log: FlightLog | None = None, view: StatusView | None = None,
                 echo: Callable[[str], None] | None = None) -> None:
        self.config = config
        self.session = session
        self.vehicle = config.vehicle
        self.source = source if source is not None else make_source(config, session)
        self.mapper = BodyMapper(config.bodies, FrameTransform(config.frame))
        self.publisher = PosePublisher(session, self.vehicle)
        self.client = GroundClient(session, self.vehicle, config.query_timeout_s, clock=self.mocap_clock)
        self.log = log
        self.view = view if view is not None else StatusView(self.vehicle)
        self.echo = echo
        self.obstacle_names = {o.name for o in config.obstacles}
        self.seen_bodies: dict[str, float] = {}      # wire name -> monotonic time last seen
        self.dropped_unlisted = 0
        program = make_program(config.goal)
        self.runner = GoalRunner(program, self.client, self._on_goal_sent) if program is not None else None
        self._log_lock = threading.Lock()
        self._token: Any = None
        self._people_pub: Any = None
        self._last_stamp: float | None = None
        self._last_rx_mono = 0.0
        self._next_people = 0.0
        self._next_health = 0.0
        self._frames_window: list[int] = []
        self._rate_t0 = time.monotonic()
        self._last_seq: int | None = None
        self._mocap_was_healthy: bool | None = None
        self._last_goal_verdict: tuple[int, bool | None] | None = None
        self.web: Any = None   # groundstation.web.GroundWeb when config.web.enabled
        self.started = False

    # --- clocks and logging ---------------------------------------------------------------------
    def mocap_clock(self) -> float:
        """The mocap clock now: the last pose stamp plus the time since it was received (else wall clock)."""
        if self._last_stamp is None:
            return time.time()
        return self._last_stamp + (time.monotonic() - self._last_rx_mono)

    def _record(self, topic: str, data: dict[str, Any]) -> None:
        if self.log is not None:
            with self._log_lock:
                self.log.record(topic, data)

    def event(self, text: str) -> None:
        """Publish an event (it comes back through our own subscription, which shows and logs it)."""
        try:
            self.client.publish_event(text)
        except Exception as exc:  # a closing session must not take the loop down
            self.view.note(f"{text} (not published: {exc})")

    def _on_event(self, msg: EventMsg) -> None:
        self.view.on_event(msg)
        self._record("/events", {"stamp_s": msg.stamp_s, "source": msg.source, "text": msg.text})
        if self.echo is not None:
            self.echo(f"[{msg.source}] {msg.text}")

    def _on_peer(self, change: tuple[str, bool]) -> None:
        role, alive = change
        if role == "ground":
            return
        self.event(f"{role} process {'appeared' if alive else 'vanished'}")

    # --- lifecycle ------------------------------------------------------------------------------
    def start(self) -> None:
        import zenoh

        self._token = self.session.liveliness().declare_token(alive_key(self.vehicle, "ground"))
        self._people_pub = self.session.declare_publisher(key(self.vehicle, "people"),
                                                          congestion_control=zenoh.CongestionControl.BLOCK)
        self.client.on_event(self._on_event)
        self.client.on_state(self.view.on_state)
        self.client.on_status(self.view.on_status)
        self.client.on_peer(self._on_peer)
        self.source.start()
        self.started = True
        self.event(f"ground station up: mocap {self.source.kind}, goal program {self.config.goal.kind}")
        if self.config.web.enabled:
            from groundstation.web import GroundWeb

            self.web = GroundWeb(self, self.config.web, health=self.view.health)
            self.web.start()
            self.event(f"web page at {self.web.url}")
        if self.runner is not None:
            self.runner.start()

    def close(self) -> None:
        if self.web is not None:
            self.web.stop()
            self.web = None
        if self.runner is not None:
            self.runner.stop()
        self.source.stop()
        if self.started:
            self.event("ground station stopping")
            time.sleep(0.05)   # let our own last event come back into the log
        self.client.close()
        self.publisher.close()
        if self._people_pub is not None:
            self._people_pub.undeclare()
            self._people_pub = None
        if self._token is not None:
            self._token.undeclare()
            self._token = None
        self.started = False

    def __enter__(self) -> GroundStation:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --- the loop -------------------------------------------------------------------------------
    def step(self, timeout_s: float = 0.02) -> list[MocapPose]:
        """Poll, map, publish and log the mocap; then the periodic tasks that are due."""
        raws = self.source.poll(timeout_s)
        out: list[MocapPose] = []
        now = time.monotonic()
        for pose in self.mapper.map_all(raws):
            if pose.body not in ("vehicle", "payload") and pose.body not in self.obstacle_names \
                    and not self.config.bodies.forward_unlisted:
                self.dropped_unlisted += 1
                continue
            self.publisher.publish(pose)
            if self.log is not None:
                with self._log_lock:
                    log_mocap(self.log, pose, time.time_ns())
            self.seen_bodies[pose.body] = now
            if pose.frame_seq != self._last_seq:
                self._last_seq = pose.frame_seq
                self._frames_window.append(1)
            self._last_stamp, self._last_rx_mono = pose.stamp_s, now
            out.append(pose)
        self._periodic(now)
        return out

    def run(self, duration_s: float | None = None, stop: threading.Event | None = None,
            on_tick: Callable[[], None] | None = None, tick_s: float = 0.25) -> None:
        """Loop until ``stop`` is set or ``duration_s`` has passed; ``on_tick`` every ``tick_s`` (the view)."""
        t_end = None if duration_s is None else time.monotonic() + duration_s
        next_tick = time.monotonic()
        while not (stop is not None and stop.is_set()):
            now = time.monotonic()
            if t_end is not None and now >= t_end:
                break
            self.step(timeout_s=0.02)
            if on_tick is not None and now >= next_tick:
                next_tick = now + tick_s
                on_tick()

    def obstacle_list(self) -> ObstacleList:
        infos = [ObstacleInfo(o.name, o.size_m, o.kind) for o in self.config.obstacles]
        if self.config.bodies.forward_unlisted:
            infos += [ObstacleInfo(name, PERSON_SIZE_M, "person") for name in sorted(self.seen_bodies)
                      if name not in ("vehicle", "payload") and name not in self.obstacle_names]
        return ObstacleList(stamp_s=self.mocap_clock(), obstacles=infos)

    def malformed(self) -> int:
        return self.source.malformed + self.client.malformed + self.mapper.dropped_invalid

    def _periodic(self, now: float) -> None:
        healthy = self.source.healthy
        if healthy != self._mocap_was_healthy:
            if self._mocap_was_healthy is not None or not healthy:
                self.event(f"mocap {'healthy' if healthy else 'unhealthy'}: {self.source.status}")
            self._mocap_was_healthy = healthy
        if now >= self._next_people and self._people_pub is not None:
            self._next_people = now + 1.0 / self.config.people_rate_hz
            msg = self.obstacle_list()
            self._people_pub.put(encode(msg))
            self._record("/ground/people", {"stamp_s": msg.stamp_s, "obstacles": [
                {"name": o.name, "size_m": list(o.size_m), "kind": o.kind} for o in msg.obstacles]})
        if now >= self._next_health:
            dt = max(now - self._rate_t0, 1e-3) if self._next_health else 1.0
            rate = len(self._frames_window) / dt
            self._frames_window.clear()
            self._rate_t0 = now
            self._next_health = now + 1.0
            h = self.view.health
            h.source_kind, h.mocap_rate_hz = self.source.kind, rate
            self._record("/ground/health", {"mocap_healthy": healthy, "status": self.source.status,
                                            "mocap_rate_hz": rate, "republished": self.publisher.published,
                                            "malformed": self.malformed(), "peers": sorted(self.client.peers)})
        h = self.view.health
        h.source_status, h.mocap_healthy = self.source.status, healthy
        h.mocap_age_s = self.source.last_frame_age_s
        h.bodies = tuple(sorted(self.seen_bodies))
        h.republished = self.publisher.published
        h.malformed = self.malformed()
        h.peers = tuple(sorted(self.client.peers))
        if self.runner is not None:
            h.goal = self.runner.program.describe()

    # --- goals ----------------------------------------------------------------------------------
    def _on_goal_sent(self, goal_id: int, intent: GoalIntent, reply: Reply | None, error: str) -> None:
        self._record("/ground/goal", {"goal_id": goal_id, "leg": intent.leg, "pos_enu_m": list(intent.pos_enu_m),
                                      "accepted": None if reply is None else reply.accepted,
                                      "reason": "" if reply is None else reply.reason, "error": error})
        verdict = (goal_id, None if reply is None else reply.accepted)
        if reply is None:
            self.view.health.last_reply = "no answer"
        else:
            self.view.health.last_reply = "accepted" if reply.accepted else f"rejected: {reply.reason}"
        if verdict != self._last_goal_verdict:
            self._last_goal_verdict = verdict
            p = ", ".join(f"{v:.2f}" for v in intent.pos_enu_m)
            self.event(f"goal {goal_id} ({p}): {self.view.health.last_reply}" + (f" ({error})" if error else ""))

    def send_goal(self, pos_enu_m: tuple[float, float, float], source: str = "web") -> Reply:
        """An operator's one-off goal (the web page), logged and reported like the goal program's (leg -1)."""
        gid = self.client.new_goal_id()
        intent = GoalIntent(leg=-1, pos_enu_m=check_goal(pos_enu_m))
        try:
            reply = self.client.send_goal(intent.pos_enu_m, goal_id=gid)
        except NoAnswerError as exc:
            self._on_goal_sent(gid, intent, None, f"{source}: {exc}")
            raise
        self._on_goal_sent(gid, intent, reply, "")
        return reply

    def send_command(self, command: str) -> Reply:
        """An operator command through this station (logged on ``/ground/cmd``)."""
        reply = self.client.send_command(command)
        self._record("/ground/cmd", {"command": command, "accepted": reply.accepted, "reason": reply.reason})
        return reply
