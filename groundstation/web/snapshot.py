"""What the operator's page shows, as one JSON-ready dict (:meth:`LiveData.snapshot`), ~10 times a second.

Inputs, all as the ground process receives them (no ground truth):

- the :class:`groundstation.client.GroundClient`'s latest :class:`mavp.wire.VehicleState` (vehicle, payload,
  cable, the onboard's goal, flight state) and :class:`mavp.wire.StatusMsg` (autopilot link, solve time,
  planner, clearance), with their receipt times (a stale state is shown as stale), the liveliness peers and
  the recent events;
- :class:`mavp.wire.PlanMsg` on ``mavp/<v>/plan`` (the predicted quadrotor and payload trajectories; dropped
  when older than ``plan_timeout_s``);
- people: their mocap poses as republished by this ground process (``mavp/<v>/mocap/<body>``, Zenoh's local
  delivery), with sizes from its :class:`mavp.wire.ObstacleList` (default 0.5 x 0.5 x 1.8 m). Each person is
  sent as its cuboid (centre, full size u, v, w) and its bounding ellipsoid S_o, semi-axes
  ``sqrt(3)/2 (u, v, w) + beta_o`` (thesis eq 16-17, :func:`onboard.model.geometry.ellipsoid_axes_from_cuboid`);
- the ground station's own health (:class:`groundstation.view.GroundHealth`: mocap healthy, rate, age).
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from typing import Any

from groundstation.client import GroundClient
from groundstation.config import PERSON_SIZE_M, WebConfig
from groundstation.view import GroundHealth
from mavp.wire import (
    MocapPose,
    MocapSubscriber,
    ObstacleList,
    PlanMsg,
    StatusMsg,
    VehicleState,
    WireError,
    key,
    sample_handler,
)
from onboard.model.geometry import ellipsoid_axes_from_cuboid

OWN_BODIES = ("vehicle", "payload")


def _num(v: float | None) -> float | None:
    """JSON has no NaN/inf: a non-finite number goes out as null."""
    return None if v is None or not math.isfinite(v) else float(v)


def _vec(v: Any) -> list[float] | None:
    return None if v is None else [float(c) for c in v]


class LiveData:
    """Latest telemetry for the page; inputs arrive on Zenoh threads, :meth:`snapshot` runs on the server's."""

    def __init__(self, client: GroundClient, config: WebConfig, health: Callable[[], GroundHealth] | None = None,
                 plan_timeout_s: float = 0.5, person_timeout_s: float = 1.0) -> None:
        self.client = client
        self.config = config
        self.health = health
        self.plan_timeout_s = plan_timeout_s
        self.person_timeout_s = person_timeout_s
        self._lock = threading.Lock()
        self._plan: tuple[float, PlanMsg] | None = None
        self._people: dict[str, tuple[float, tuple[float, float, float]]] = {}  # name -> (rx monotonic, centre)
        self._sizes: dict[str, tuple[float, float, float]] = {}
        self._kinds: dict[str, str] = {}
        self._state_rx = -math.inf
        self._status_rx = -math.inf
        self._subs: list[Any] = []
        self._mocap: MocapSubscriber | None = None
        self.last_reply: dict[str, Any] | None = None
        self.malformed = 0

    # --- inputs ---------------------------------------------------------------------------------
    def attach(self) -> None:
        """Subscribe on the client's session: plan, people sizes, mocap poses; state/status receipt times."""
        session, vehicle = self.client.session, self.client.vehicle
        self.client.on_state(self.on_state)
        self.client.on_status(self.on_status)
        for topic, cls, fn in (("plan", PlanMsg, self.on_plan), ("people", ObstacleList, self.on_people)):
            self._subs.append(session.declare_subscriber(key(vehicle, topic), self._decoder(cls, fn)))
        self._mocap = MocapSubscriber(session, vehicle, callback=self.on_pose)

    def close(self) -> None:
        for sub in self._subs:
            sub.undeclare()
        self._subs.clear()
        if self._mocap is not None:
            self._mocap.close()
            self._mocap = None

    def _decoder(self, cls: type, fn: Any) -> Any:
        return sample_handler(cls, fn, self._count_malformed)

    def _count_malformed(self, _exc: WireError) -> None:
        self.malformed += 1

    def on_state(self, msg: VehicleState) -> None:
        self._state_rx = time.monotonic()

    def on_status(self, msg: StatusMsg) -> None:
        self._status_rx = time.monotonic()

    def on_plan(self, msg: PlanMsg) -> None:
        with self._lock:
            self._plan = (time.monotonic(), msg)

    def on_pose(self, pose: MocapPose) -> None:
        if pose.body in OWN_BODIES:
            return
        with self._lock:
            self._people[pose.body] = (time.monotonic(), pose.pos_enu_m)

    def on_people(self, msg: ObstacleList) -> None:
        with self._lock:
            for o in msg.obstacles:
                self._sizes[o.name] = (float(o.size_m[0]), float(o.size_m[1]), float(o.size_m[2]))
                self._kinds[o.name] = o.kind

    def note_reply(self, what: str, accepted: bool, reason: str, answered: bool = True) -> dict[str, Any]:
        """Remember the last goal/command verdict (every page shows it) and return it as JSON."""
        reply = {"what": what, "accepted": accepted, "reason": reason, "answered": answered,
                 "wall_s": time.time()}
        self.last_reply = reply
        return reply

    # --- output ---------------------------------------------------------------------------------
    def view(self) -> dict[str, Any]:
        c = self.config
        ws = None if c.workspace_min_m is None else {"min_m": _vec(c.workspace_min_m), "max_m": _vec(c.workspace_max_m)}
        return {"min_m": _vec(c.view_min_m), "max_m": _vec(c.view_max_m), "workspace": ws,
                "goal_height_m": c.goal_height_m, "obstacle_buffer_m": c.obstacle_buffer_m}

    def people(self, now: float) -> list[dict[str, Any]]:
        with self._lock:
            seen = sorted((n, c) for n, (t, c) in self._people.items() if now - t <= self.person_timeout_s)
            sizes, kinds = dict(self._sizes), dict(self._kinds)
        out = []
        for name, centre in seen:
            size = sizes.get(name, PERSON_SIZE_M)
            axes = ellipsoid_axes_from_cuboid(size, self.config.obstacle_buffer_m)
            out.append({"name": name, "kind": kinds.get(name, "person"), "center_m": _vec(centre),
                        "size_m": _vec(size), "axes_m": [float(a) for a in axes]})
        return out

    def snapshot(self) -> dict[str, Any]:
        """Everything the page draws and prints, JSON-ready (non-finite numbers as null)."""
        now = time.monotonic()
        st, ss = self.client.state, self.client.status
        with self._lock:
            plan = self._plan
        fresh = plan is not None and now - plan[0] <= self.plan_timeout_s
        h = self.health() if self.health is not None else None
        peers = sorted(self.client.peers)
        state = None if st is None else {
            "stamp_s": st.stamp_s, "flight_state": st.flight_state, "autopilot_mode": st.autopilot_mode,
            "armed": st.armed, "pos_enu_m": _vec(st.pos_enu_m), "vel_enu_m_s": _vec(st.vel_enu_m_s),
            "payload_pos_enu_m": _vec(st.payload_pos_enu_m), "swing_rad": _vec(st.swing_rad),
            "estimator_healthy": st.estimator_healthy, "goal_enu_m": _vec(st.goal_enu_m), "goal_id": st.goal_id,
            "age_s": _num(now - self._state_rx)}
        status = None if ss is None else {
            "flight_state": ss.flight_state, "link_ok": ss.link_ok, "mocap_age_s": _num(ss.mocap_age_s),
            "solve_ms": _num(ss.solve_ms), "planner_status": ss.planner_status,
            "planner_failures": ss.planner_failures, "loop_ms": _num(ss.loop_ms),
            "deadline_misses": ss.deadline_misses, "latency_ms": _num(ss.latency_ms),
            "nearest_clearance_m": _num(ss.nearest_clearance_m), "wire_malformed": ss.wire_malformed,
            "age_s": _num(now - self._status_rx)}
        plan_json = None if not fresh or plan is None else {
            "dt_s": plan[1].dt_s, "status": plan[1].status, "quad_enu_m": [_vec(p) for p in plan[1].quad_enu_m],
            "payload_enu_m": [_vec(p) for p in plan[1].payload_enu_m]}
        ground = None if h is None else {
            "source": h.source_kind, "source_status": h.source_status, "mocap_healthy": h.mocap_healthy,
            "mocap_age_s": _num(h.mocap_age_s), "mocap_rate_hz": _num(h.mocap_rate_hz), "bodies": list(h.bodies),
            "goal_program": h.goal, "last_reply": h.last_reply}
        events = [{"stamp_s": e.stamp_s, "source": e.source, "text": e.text} for e in list(self.client.events)[-8:]]
        return {"vehicle": self.client.vehicle, "wall_s": time.time(), "state": state, "status": status,
                "plan": plan_json, "people": self.people(now), "ground": ground, "peers": peers,
                "onboard_alive": "onboard" in peers, "events": events, "last_reply": self.last_reply,
                "view": self.view()}
