"""Goal programs of the ground station: a point, a waypoint list, a moving goal on an ellipse.

A program is pure (no I/O, time passed in) so it can be tested without a vehicle. Each call of
:meth:`GoalProgram.step` returns a :class:`GoalIntent` (what to send now) or None; ``leg`` numbers the
distinct goals: a new leg gets a new ``goal_id``, the same leg re-sends with the same id (a moving goal).
:class:`GoalRunner` runs one on its own thread (queries block, the mocap loop must not) and reports
each send and reply to ``on_sent``.

Ellipse (thesis VI-B.2: centre (0, 0), semi-axes (1.6, 0.4) m, height 1.4 m, period 8 s)::

    phi(t) = phase + s 2 pi t / T,   s = +1 anticlockwise seen from above (+z up, ENU), -1 clockwise
    p(t)   = (c_x + a cos phi, c_y + b sin phi, h)

is sent once as a :class:`mavp.wire.GoalOrbit` (re-sent at ``rate_hz`` with the same id, a keep-alive);
the onboard process moves the goal on its own clock from its first cycle flying to it. (Sampled here and
streamed, the goal moved on the ground station's wall clock: in a lock-step simulation, which runs faster
or slower than real time with the machine's load, at another speed than the scenario's and never twice
the same.)

Waypoints (``onboard: true``, the default): sent once as a :class:`mavp.wire.GoalRoute`, which the onboard
process flies itself, switching legs on its own clock (:class:`RouteProgram`). With ``onboard: false``
(:class:`WaypointProgram`): leg i targets ``waypoints[i mod n]``; once its goal was accepted and a
:class:`VehicleState` puts the vehicle within ``tolerance_m`` (Euclidean) of it, leg i + 1 starts (without
``loop`` the program is done after the last one). A goal not yet accepted is re-sent every ``resend_s``.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

from groundstation.client import GroundClient, NoAnswerError
from groundstation.config import (
    EllipseGoalProgram,
    GoalProgramConfig,
    NoGoalProgram,
    PointGoalProgram,
    WaypointGoalProgram,
)
from mavp.wire import GoalOrbit, GoalRoute, Reply, VehicleState

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class GoalIntent:
    leg: int
    pos_enu_m: Vec3
    orbit: GoalOrbit | None = None   # a moving goal: pos_enu_m is its start
    route: GoalRoute | None = None   # waypoints flown onboard: pos_enu_m is the first


class GoalProgram(Protocol):
    period_s: float   # how often ``step`` wants to be called
    done: bool

    def step(self, t_s: float, state: VehicleState | None) -> GoalIntent | None: ...
    def on_reply(self, intent: GoalIntent, reply: Reply | None) -> None: ...   # None: nobody answered
    def describe(self) -> str: ...


class PointProgram:
    def __init__(self, point_m: Vec3, resend_s: float = 1.0) -> None:
        self.point_m = point_m
        self.resend_s = resend_s
        self.period_s = 0.1
        self.done = False
        self._last_sent: float | None = None

    def step(self, t_s: float, state: VehicleState | None) -> GoalIntent | None:
        if self.done or (self._last_sent is not None and t_s - self._last_sent < self.resend_s):
            return None
        self._last_sent = t_s
        return GoalIntent(0, self.point_m)

    def on_reply(self, intent: GoalIntent, reply: Reply | None) -> None:
        if reply is not None:
            self.done = True   # accepted, or rejected with a reason: either way the operator decides

    def describe(self) -> str:
        return f"point {_fmt(self.point_m)}" + (" (sent)" if self.done else "")


class WaypointProgram:
    def __init__(self, waypoints_m: tuple[Vec3, ...], tolerance_m: float = 0.2, loop: bool = False,
                 resend_s: float = 1.0) -> None:
        if not waypoints_m:
            raise ValueError("a waypoint program needs at least one waypoint")
        self.waypoints_m = waypoints_m
        self.tolerance_m = tolerance_m
        self.loop = loop
        self.resend_s = resend_s
        self.period_s = 0.05
        self.done = False
        self.leg = 0
        self.accepted = False
        self.last_reason = ""
        self._last_sent: float | None = None

    @property
    def current_m(self) -> Vec3:
        return self.waypoints_m[self.leg % len(self.waypoints_m)]

    def reached(self, state: VehicleState | None) -> bool:
        return state is not None and math.dist(state.pos_enu_m, self.current_m) <= self.tolerance_m

    def step(self, t_s: float, state: VehicleState | None) -> GoalIntent | None:
        if self.done:
            return None
        if self.accepted and self.reached(state):
            if not self.loop and self.leg + 1 >= len(self.waypoints_m):
                self.done = True
                return None
            self.leg += 1
            self.accepted = False
            self._last_sent = None
        if self.accepted or (self._last_sent is not None and t_s - self._last_sent < self.resend_s):
            return None
        self._last_sent = t_s
        return GoalIntent(self.leg, self.current_m)

    def on_reply(self, intent: GoalIntent, reply: Reply | None) -> None:
        if intent.leg == self.leg and reply is not None:
            self.accepted = reply.accepted
            self.last_reason = reply.reason

    def describe(self) -> str:
        n = len(self.waypoints_m)
        if self.done:
            return f"waypoints: all {n} reached"
        return f"waypoint {self.leg % n + 1}/{n} {_fmt(self.current_m)}" + ("" if self.accepted else " (pending)")


class RouteProgram(PointProgram):
    """The waypoints as one :class:`GoalRoute` the onboard process flies itself; sent like a point goal (its
    first waypoint, re-sent every ``resend_s`` until answered). Which leg it is on comes back in its state
    (``goal_enu_m``)."""

    def __init__(self, waypoints_m: tuple[Vec3, ...], tolerance_m: float = 0.2, loop: bool = False,
                 resend_s: float = 1.0) -> None:
        points = tuple((float(w[0]), float(w[1]), float(w[2])) for w in waypoints_m)
        self.route = GoalRoute(waypoints_m=points, tolerance_m=tolerance_m, loop=loop)
        if (why := self.route.problem()) is not None:
            raise ValueError(why)
        super().__init__(points[0], resend_s)
        self.last: Vec3 | None = None     # the onboard process's current waypoint, from its state

    def step(self, t_s: float, state: VehicleState | None) -> GoalIntent | None:
        if state is not None and state.goal_enu_m is not None:
            self.last = state.goal_enu_m
        intent = super().step(t_s, state)
        return None if intent is None else GoalIntent(intent.leg, intent.pos_enu_m, route=self.route)

    def describe(self) -> str:
        n = len(self.route.waypoints_m)
        where = f", now {_fmt(self.last)}" if self.last is not None else ""
        return f"route of {n} waypoints (onboard){where}" + ("" if self.done else " (pending)")


class EllipseProgram:
    def __init__(self, center_m: tuple[float, float] = (0.0, 0.0), semi_axes_m: tuple[float, float] = (1.6, 0.4),
                 height_m: float = 1.4, period_s: float = 8.0, anticlockwise: bool = True, phase_rad: float = 0.0,
                 rate_hz: float = 10.0) -> None:
        self.period_s = 1.0 / rate_hz   # the orbit's re-send period (a keep-alive), not the orbit's
        self.done = False
        self.orbit = GoalOrbit(center_m=center_m, semi_axes_m=semi_axes_m, height_m=height_m,
                               period_s=period_s, anticlockwise=anticlockwise, phase_rad=phase_rad)
        self.last: Vec3 | None = None   # the onboard process's goal, from its state

    def position(self, t_s: float) -> Vec3:
        """The goal ``t_s`` after it started moving."""
        return self.orbit.position(t_s)

    def step(self, t_s: float, state: VehicleState | None) -> GoalIntent | None:
        if state is not None and state.goal_enu_m is not None:
            self.last = state.goal_enu_m
        return GoalIntent(0, self.orbit.position(0.0), self.orbit)

    def on_reply(self, intent: GoalIntent, reply: Reply | None) -> None:
        return

    def describe(self) -> str:
        where = f" at {_fmt(self.last)}" if self.last is not None else ""
        o = self.orbit
        return f"ellipse {o.semi_axes_m[0]:g}x{o.semi_axes_m[1]:g} m, T {o.period_s:g} s{where}"


def _fmt(p: Vec3 | None) -> str:
    return "-" if p is None else "(" + ", ".join(f"{v:.2f}" for v in p) + ")"


def make_program(config: GoalProgramConfig) -> GoalProgram | None:
    if isinstance(config, NoGoalProgram):
        return None
    if isinstance(config, PointGoalProgram):
        return PointProgram(config.point_m, config.resend_s)
    if isinstance(config, WaypointGoalProgram):
        if config.onboard:
            return RouteProgram(config.waypoints_m, config.tolerance_m, config.loop, config.resend_s)
        return WaypointProgram(config.waypoints_m, config.tolerance_m, config.loop, config.resend_s)
    if isinstance(config, EllipseGoalProgram):
        return EllipseProgram(config.center_m, config.semi_axes_m, config.height_m, config.period_s,
                              config.direction == "anticlockwise", config.phase_rad, config.rate_hz)
    raise TypeError(f"unknown goal program {config!r}")


SentCallback = Callable[[int, GoalIntent, "Reply | None", str], None]   # goal_id, intent, reply, error


class GoalRunner:
    """Runs a program on a thread: ``step`` every ``period_s``, each intent sent with the client."""

    def __init__(self, program: GoalProgram, client: GroundClient, on_sent: SentCallback | None = None,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.program = program
        self.client = client
        self.on_sent = on_sent
        self._clock = clock
        self._ids: dict[int, int] = {}
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.sent = 0
        self.last_reply: Reply | None = None

    def start(self) -> None:
        self._thread = threading.Thread(target=self._run, name="goal-program", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        t0 = self._clock()
        next_t = t0
        while not self._stop.is_set() and not self.program.done:
            intent = self.program.step(self._clock() - t0, self.client.state)
            if intent is not None:
                self.send(intent)
            next_t += self.program.period_s
            self._stop.wait(max(0.0, next_t - self._clock()))

    def send(self, intent: GoalIntent) -> Reply | None:
        gid = self._ids.get(intent.leg)
        if gid is None:
            gid = self._ids[intent.leg] = self.client.new_goal_id()
        reply: Reply | None = None
        error = ""
        try:
            reply = self.client.send_goal(intent.pos_enu_m, goal_id=gid,
                                          timeout_s=min(self.client.timeout_s, max(self.program.period_s, 0.5)),
                                          wait_for_route=False, orbit=intent.orbit, route=intent.route)
        except NoAnswerError as exc:
            error = str(exc)
        self.sent += 1
        self.last_reply = reply
        self.program.on_reply(intent, reply)
        if self.on_sent is not None:
            self.on_sent(gid, intent, reply, error)
        return reply

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
            self._thread = None
