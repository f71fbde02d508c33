"""The 3D scene of a flight for Foxglove: the vehicle, its payload and plan, the people and their shells.

One builder serves the onboard log (:func:`log_scene`, :class:`SceneLogger`, written next to the JSON
records at ~10 Hz) and the ground station's live stream (:mod:`groundstation.live`), so a recorded and a
live flight look the same. Topics (fixed; ``configs/foxglove/mavp-layout.json`` uses them)::

    /scene         foxglove.SceneUpdate     every entity below, in frame "world" (ENU, metres)
    /tf            foxglove.FrameTransform  world -> vehicle (quadrotor position and attitude)
    /scene/status  JSON (mavp.scene.status) t_s, goal_distance_m, clearance_m {quad, payload}, nearest
    /log           foxglove.Log             the events, for Foxglove's Log panel (:func:`log_event`)

Entities (ids): ``quadrotor`` (a cube of side 2 r_q, oriented by the mocap attitude when known),
``payload`` (a sphere of radius r_l), ``cable`` (a line p_q -> p_l), ``plan/quadrotor`` and
``plan/payload`` (line strips of the predicted positions p_q,k and p_l,k, k = 0..N), ``goal``
(a sphere and its label), ``workspace`` (the box's 12 edges, when given) and per person ``<name>``
(its cuboid), ``<name>/S_o`` and ``<name>/S_e`` (its ellipsoids).

The ellipsoids are the planner's (article II-C, eq 16; :func:`onboard.model.geometry.ellipsoid_axes_from_cuboid`):
the ellipsoid through the corners of a person's cuboid of extent (u, v, w), grown by a buffer,

    (a, b, c) = sqrt(3)/2 (u, v, w) + beta,   beta_o = 0.2 m for S_o (collision), beta_e = 1.0 m for S_e
    (potential field),

drawn as Foxglove spheres whose ``size`` is the diameter along each axis, (2a, 2b, 2c). Each update starts
with a delete-all, so a person who left the detection range leaves the picture.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from onboard.model.geometry import ellipsoid_axes_from_cuboid

SCENE_TOPIC = "/scene"
TF_TOPIC = "/tf"
STATUS_TOPIC = "/scene/status"
LOG_TOPIC = "/log"
WORLD_FRAME = "world"
VEHICLE_FRAME = "vehicle"
DEFAULT_PERSON_SIZE_M = (0.5, 0.5, 1.8)   # SEED-NOTES: the thesis gives no size
BETA_O_M = 0.2                            # configs/planner/default.yaml obstacles.buffer_m
BETA_E_M = 1.0                            # configs/planner/default.yaml obstacles.expanded_buffer_m

RGBA = tuple[float, float, float, float]
QUAD_RGBA: RGBA = (0.15, 0.35, 0.9, 1.0)
PAYLOAD_RGBA: RGBA = (0.95, 0.55, 0.1, 1.0)
CABLE_RGBA: RGBA = (0.2, 0.2, 0.2, 1.0)
PLAN_QUAD_RGBA: RGBA = (0.15, 0.35, 0.9, 0.6)
PLAN_PAYLOAD_RGBA: RGBA = (0.95, 0.55, 0.1, 0.6)
PERSON_RGBA: RGBA = (0.45, 0.45, 0.45, 0.9)
S_O_RGBA: RGBA = (0.9, 0.1, 0.1, 0.25)
S_E_RGBA: RGBA = (0.95, 0.8, 0.1, 0.08)
GOAL_RGBA: RGBA = (0.1, 0.75, 0.2, 0.9)
WORKSPACE_RGBA: RGBA = (0.5, 0.5, 0.5, 0.6)


@dataclass(frozen=True)
class Shape:
    """One primitive. ``size_m`` is the full extent (a sphere's diameters); lines use ``points_enu_m``."""

    kind: str                                         # "sphere" | "cube" | "line_strip" | "line_list" | "text"
    center_enu_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    size_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    q_wxyz: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    points_enu_m: tuple[tuple[float, float, float], ...] = ()
    rgba: RGBA = (1.0, 1.0, 1.0, 1.0)
    thickness_m: float = 0.02
    text: str = ""


@dataclass(frozen=True)
class Entity:
    id: str
    shapes: tuple[Shape, ...]
    frame_id: str = WORLD_FRAME
    metadata: dict[str, str] = field(default_factory=dict)


@dataclass(frozen=True)
class Person:
    """A tracked person (or obstacle): centre of its cuboid and the cuboid's extent, ENU [m]."""

    name: str
    center_enu_m: tuple[float, float, float]
    size_m: tuple[float, float, float] = DEFAULT_PERSON_SIZE_M
    kind: str = "person"   # ObstacleEstimate.kind: "static" structure may have its own buffers


@dataclass(frozen=True)
class SceneState:
    """Everything the scene shows, as plain ENU arrays (from the onboard estimate or the wire messages)."""

    quad_enu_m: tuple[float, float, float] | None = None
    payload_enu_m: tuple[float, float, float] | None = None
    q_wxyz_body_to_enu: tuple[float, float, float, float] | None = None
    people: tuple[Person, ...] = ()
    plan_quad_enu_m: tuple[tuple[float, float, float], ...] = ()
    plan_payload_enu_m: tuple[tuple[float, float, float], ...] = ()
    goal_enu_m: tuple[float, float, float] | None = None


def _v3(a: Any) -> tuple[float, float, float]:
    return (float(a[0]), float(a[1]), float(a[2]))


def _points(a: Any) -> tuple[tuple[float, float, float], ...]:
    if a is None:
        return ()
    return tuple(_v3(r) for r in np.asarray(a, float).reshape(-1, 3))


def shell_diameters_m(size_m: Sequence[float], beta_m: float) -> tuple[float, float, float]:
    """Foxglove sphere ``size`` of a person's shell: twice the semi-axes sqrt(3)/2 (u, v, w) + beta."""
    return _v3(2.0 * ellipsoid_axes_from_cuboid(size_m, beta_m))


def _box_edges(lo: Sequence[float], hi: Sequence[float]) -> tuple[tuple[float, float, float], ...]:
    """The 12 edges of an axis-aligned box as 24 points (a LINE_LIST)."""
    corners = [(x, y, z) for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
    pts: list[tuple[float, float, float]] = []
    for i, a in enumerate(corners):
        for b in corners[i + 1:]:
            if sum(1 for k in range(3) if a[k] != b[k]) == 1:
                pts += [_v3(a), _v3(b)]
    return tuple(pts)


def scene_entities(s: SceneState, beta_o_m: float = BETA_O_M, beta_e_m: float = BETA_E_M,
                   quad_radius_m: float = 0.15, payload_radius_m: float = 0.09,
                   workspace_enu_m: tuple[Sequence[float], Sequence[float]] | None = None,
                   static_betas_m: tuple[float, float] | None = None) -> list[Entity]:
    """The scene's entities (see the module docstring for ids and geometry). ``static_betas_m``: (beta_o,
    beta_e) of obstacles of kind "static" (the planner's ``Obstacles.buffer_for/expanded_for``); None: as
    everyone's."""
    out: list[Entity] = []
    if s.quad_enu_m is not None:
        d = 2.0 * quad_radius_m
        q = s.q_wxyz_body_to_enu or (1.0, 0.0, 0.0, 0.0)
        out.append(Entity("quadrotor", (Shape("cube", s.quad_enu_m, (d, d, 0.3 * d), q, rgba=QUAD_RGBA),)))
    if s.payload_enu_m is not None:
        d = 2.0 * payload_radius_m
        out.append(Entity("payload", (Shape("sphere", s.payload_enu_m, (d, d, d), rgba=PAYLOAD_RGBA),)))
        if s.quad_enu_m is not None:
            out.append(Entity("cable", (Shape("line_strip", points_enu_m=(s.quad_enu_m, s.payload_enu_m),
                                              rgba=CABLE_RGBA, thickness_m=0.01),)))
    if s.plan_quad_enu_m:
        out.append(Entity("plan/quadrotor", (Shape("line_strip", points_enu_m=s.plan_quad_enu_m,
                                                   rgba=PLAN_QUAD_RGBA, thickness_m=0.02),)))
    if s.plan_payload_enu_m:
        out.append(Entity("plan/payload", (Shape("line_strip", points_enu_m=s.plan_payload_enu_m,
                                                 rgba=PLAN_PAYLOAD_RGBA, thickness_m=0.02),)))
    for p in s.people:
        out.append(Entity(p.name, (Shape("cube", p.center_enu_m, _v3(p.size_m), rgba=PERSON_RGBA),
                                   Shape("text", (p.center_enu_m[0], p.center_enu_m[1],
                                                  p.center_enu_m[2] + p.size_m[2] / 2 + 0.15),
                                         rgba=(0.0, 0.0, 0.0, 1.0), text=p.name)),
                          metadata={"size_m": ",".join(f"{v:g}" for v in p.size_m)}))
        b_o, b_e = static_betas_m if static_betas_m is not None and p.kind == "static" else (beta_o_m, beta_e_m)
        for shell, beta, rgba in (("S_o", b_o, S_O_RGBA), ("S_e", b_e, S_E_RGBA)):
            out.append(Entity(f"{p.name}/{shell}", (Shape("sphere", p.center_enu_m, shell_diameters_m(p.size_m, beta),
                                                          rgba=rgba),),
                              metadata={"beta_m": f"{beta:g}"}))
    if s.goal_enu_m is not None:
        g = s.goal_enu_m
        out.append(Entity("goal", (Shape("sphere", g, (0.1, 0.1, 0.1), rgba=GOAL_RGBA),
                                   Shape("text", (g[0], g[1], g[2] + 0.15), rgba=GOAL_RGBA, text="goal"))))
    if workspace_enu_m is not None:
        out.append(Entity("workspace", (Shape("line_list", points_enu_m=_box_edges(*workspace_enu_m),
                                              rgba=WORKSPACE_RGBA, thickness_m=0.01),)))
    return out


# --- Foxglove messages -------------------------------------------------------------------------------
def foxglove_timestamp(stamp_ns: int) -> Any:
    from foxglove.messages import Timestamp

    return Timestamp(stamp_ns // 1_000_000_000, stamp_ns % 1_000_000_000)


def _pose(center: Sequence[float], q: Sequence[float]) -> Any:
    from foxglove.messages import Pose, Quaternion, Vector3

    return Pose(position=Vector3(x=center[0], y=center[1], z=center[2]),
                orientation=Quaternion(w=q[0], x=q[1], y=q[2], z=q[3]))


def _primitive(sh: Shape) -> tuple[str, Any]:
    from foxglove import messages as fm

    color = fm.Color(r=sh.rgba[0], g=sh.rgba[1], b=sh.rgba[2], a=sh.rgba[3])
    pose = _pose(sh.center_enu_m, sh.q_wxyz)
    size = fm.Vector3(x=sh.size_m[0], y=sh.size_m[1], z=sh.size_m[2])
    if sh.kind == "sphere":
        return "spheres", fm.SpherePrimitive(pose=pose, size=size, color=color)
    if sh.kind == "cube":
        return "cubes", fm.CubePrimitive(pose=pose, size=size, color=color)
    if sh.kind == "text":
        return "texts", fm.TextPrimitive(pose=pose, billboard=True, font_size=14.0, scale_invariant=True,
                                         color=color, text=sh.text)
    if sh.kind in ("line_strip", "line_list"):
        kind = fm.LinePrimitiveLineType.LineStrip if sh.kind == "line_strip" else fm.LinePrimitiveLineType.LineList
        pts = [fm.Point3(x=p[0], y=p[1], z=p[2]) for p in sh.points_enu_m]
        return "lines", fm.LinePrimitive(type=kind, pose=_pose((0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0)),
                                         thickness=sh.thickness_m, points=pts, color=color)
    raise ValueError(f"unknown shape kind {sh.kind!r}")


def scene_update(entities: Sequence[Entity], stamp_ns: int) -> Any:
    """A ``foxglove.messages.SceneUpdate``: delete everything, then these entities (lifetime: forever)."""
    from foxglove import messages as fm

    ts = foxglove_timestamp(stamp_ns)
    ents = []
    for e in entities:
        prims: dict[str, list[Any]] = {}
        for sh in e.shapes:
            kind, prim = _primitive(sh)
            prims.setdefault(kind, []).append(prim)
        meta = [fm.KeyValuePair(key=k, value=v) for k, v in e.metadata.items()]
        ents.append(fm.SceneEntity(timestamp=ts, frame_id=e.frame_id, id=e.id, metadata=meta,
                                   cubes=prims.get("cubes"), spheres=prims.get("spheres"), lines=prims.get("lines"),
                                   texts=prims.get("texts")))
    return fm.SceneUpdate(deletions=[fm.SceneEntityDeletion(timestamp=ts, type=fm.SceneEntityDeletionType.All)],
                          entities=ents)


def frame_transform(s: SceneState, stamp_ns: int) -> Any | None:
    """world -> vehicle: the quadrotor's position and (mocap) attitude, identity rotation when unknown."""
    from foxglove import messages as fm

    if s.quad_enu_m is None:
        return None
    p, q = s.quad_enu_m, s.q_wxyz_body_to_enu or (1.0, 0.0, 0.0, 0.0)
    return fm.FrameTransform(timestamp=foxglove_timestamp(stamp_ns), parent_frame_id=WORLD_FRAME,
                             child_frame_id=VEHICLE_FRAME, translation=fm.Vector3(x=p[0], y=p[1], z=p[2]),
                             rotation=fm.Quaternion(w=q[0], x=q[1], y=q[2], z=q[3]))


def _box_distance(p: Sequence[float], center: Sequence[float], size: Sequence[float]) -> float:
    """Signed distance from p to an axis-aligned box (> 0 outside), as sim_bridge.clearance measures it."""
    q = np.abs(np.asarray(p, float) - np.asarray(center, float)) - np.asarray(size, float) / 2
    outside = float(np.linalg.norm(np.maximum(q, 0.0)))
    return outside if outside > 0.0 else float(np.max(q))


def scene_status(s: SceneState, t_s: float | None, quad_radius_m: float = 0.15,
                 payload_radius_m: float = 0.09) -> dict[str, Any]:
    """Plot-friendly numbers: distance to goal, metric clearance of quadrotor/payload to the nearest person
    (distance to the person's cuboid minus the body's radius; <= 0 is contact)."""
    goal_d = None
    if s.quad_enu_m is not None and s.goal_enu_m is not None:
        goal_d = float(np.linalg.norm(np.subtract(s.quad_enu_m, s.goal_enu_m)))
    clear: dict[str, float | None] = {"quad": None, "payload": None}
    nearest = None
    best = math.inf
    for body, p, r in (("quad", s.quad_enu_m, quad_radius_m), ("payload", s.payload_enu_m, payload_radius_m)):
        if p is None:
            continue
        for person in s.people:
            c = _box_distance(p, person.center_enu_m, person.size_m) - r
            if clear[body] is None or c < clear[body]:  # type: ignore[operator]
                clear[body] = c
            if c < best:
                best, nearest = c, person.name
    return {"t_s": t_s, "goal_distance_m": goal_d, "clearance_m": clear, "nearest_person": nearest}


# --- the onboard log ---------------------------------------------------------------------------------
def scene_state_from_onboard(est_x: Any, plan: Any, obstacles: Sequence[Any], goal: Any,
                             q_wxyz_body_to_enu: Sequence[float] | None = None, vehicle: Any = None) -> SceneState:
    """From the onboard loop's objects: the estimate's state x (16), a ``PlanResult`` (or None), the
    ``ObstacleEstimate`` list the planner saw, the goal (3) or None."""
    from onboard.model import payload_position

    quad = payload = None
    if est_x is not None:
        x = np.asarray(est_x, float)
        quad, payload = _v3(x[6:9]), _v3(payload_position(x, vehicle))
    plan_q: tuple[tuple[float, float, float], ...] = ()
    plan_l: tuple[tuple[float, float, float], ...] = ()
    if plan is not None:
        plan_q = _points(np.asarray(plan.x_traj)[:, 6:9])
        plan_l = _points(plan.payload_traj)
    people = tuple(Person(o.name, _v3(o.center_enu_m), _v3(o.size_m), getattr(o, "kind", "person"))
                   for o in obstacles)
    q = tuple(float(c) for c in q_wxyz_body_to_enu) if q_wxyz_body_to_enu is not None else None
    return SceneState(quad, payload, q, people, plan_q, plan_l,  # type: ignore[arg-type]
                      _v3(goal) if goal is not None else None)


def log_scene(log: Any, t_s: float | None, est_x: Any, plan: Any, obstacles: Sequence[Any], goal: Any,
              q_wxyz_body_to_enu: Sequence[float] | None = None, vehicle: Any = None,
              beta_o_m: float = BETA_O_M, beta_e_m: float = BETA_E_M,
              workspace_enu_m: tuple[Sequence[float], Sequence[float]] | None = None,
              stamp_ns: int | None = None, static_betas_m: tuple[float, float] | None = None) -> SceneState:
    """Write one scene on ``/scene``, ``/tf`` and ``/scene/status`` of a :class:`mavp.flightlog.FlightLog`.

    Message stamps and log times are the same wall-clock nanoseconds (``stamp_ns``, default now), so
    Foxglove's transform lookups agree with playback; the mocap-clock ``t_s`` is in ``/scene/status``.
    """
    from foxglove.channels import FrameTransformChannel, SceneUpdateChannel

    s = scene_state_from_onboard(est_x, plan, obstacles, goal, q_wxyz_body_to_enu, vehicle)
    ns = time.time_ns() if stamp_ns is None else int(stamp_ns)
    rq = getattr(vehicle, "quad_radius_m", 0.15)
    rl = getattr(vehicle, "payload_radius_m", 0.09)
    ents = scene_entities(s, beta_o_m, beta_e_m, rq, rl, workspace_enu_m, static_betas_m)
    log.typed_channel(SCENE_TOPIC, SceneUpdateChannel).log(scene_update(ents, ns), log_time=ns)
    tf = frame_transform(s, ns)
    if tf is not None:
        log.typed_channel(TF_TOPIC, FrameTransformChannel).log(tf, log_time=ns)
    log.record(STATUS_TOPIC, scene_status(s, t_s, rq, rl), log_time_ns=ns)
    return s


def log_event(log: Any, t_s: float | None, source: str, text: str, stamp_ns: int | None = None) -> None:
    """An event as a ``foxglove.Log`` on ``/log`` (Foxglove's Log panel); the JSON ``/events`` stays."""
    from foxglove.channels import LogChannel
    from foxglove.messages import Log, LogLevel

    ns = time.time_ns() if stamp_ns is None else int(stamp_ns)
    words = ("stale", "failed", "failing", "lost", "geofence", "battery", "timed out", "breach", "rejected")
    level = LogLevel.Warning if any(w in text for w in words) else LogLevel.Info
    msg = f"[t={t_s:.2f} s] {text}" if t_s is not None else text
    log.typed_channel(LOG_TOPIC, LogChannel).log(Log(timestamp=foxglove_timestamp(ns), level=level, message=msg,
                                                     name=source), log_time=ns)


class SceneLogger:
    """:func:`log_scene` at most every 1/``rate_hz`` seconds of ``t_s`` (the loop runs at 20 Hz).

    ``planner_config`` (a PlannerConfig, optional) supplies beta_o, beta_e (people's, and static
    structure's) and the workspace box.
    """

    def __init__(self, log: Any, planner_config: Any = None, vehicle: Any = None, rate_hz: float = 10.0) -> None:
        self.log = log
        self.vehicle = vehicle
        self.period_s = 1.0 / rate_hz
        self.beta_o_m, self.beta_e_m = BETA_O_M, BETA_E_M
        self.static_betas_m: tuple[float, float] | None = None
        self.workspace: tuple[Sequence[float], Sequence[float]] | None = None
        if planner_config is not None:
            oc = planner_config.obstacles
            self.beta_o_m, self.beta_e_m = float(oc.buffer_for("person")), float(oc.expanded_for("person"))
            self.static_betas_m = (float(oc.buffer_for("static")), float(oc.expanded_for("static")))
            ws = planner_config.workspace
            self.workspace = (tuple(ws.min_enu_m), tuple(ws.max_enu_m))
        self._last_t = -math.inf
        self.written = 0

    def __call__(self, t_s: float | None, est: Any, plan: Any, obstacles: Sequence[Any], goal: Any,
                 vehicle_pose: Any = None) -> bool:
        """``est`` an ``Estimate`` (or None), ``vehicle_pose`` the last ``MocapPose`` of the vehicle."""
        if self.log is None or getattr(self.log, "closed", False):
            return False
        t = t_s if t_s is not None else time.monotonic()
        if t - self._last_t < self.period_s - 1e-9:
            return False
        self._last_t = t
        q = getattr(vehicle_pose, "q_wxyz_body_to_enu", None)
        log_scene(self.log, t_s, None if est is None else est.x, plan, obstacles, goal, q, self.vehicle,
                  self.beta_o_m, self.beta_e_m, self.workspace, static_betas_m=self.static_betas_m)
        self.written += 1
        return True
