"""Ground truth for evaluation: metric clearances, collisions and workspace breaches.

The planner keeps people outside ellipsoids whose quadric d_o (eq 16) is not a distance (SEED-NOTES
erratum 8); here clearance is measured in metres against each obstacle's *true* axis-aligned cuboid:

* quadrotor: a sphere of radius ``vehicle.quad_radius_m`` at p_q: clearance = sd(p_q, box) - r_q
* payload: a sphere of radius ``vehicle.payload_radius_m`` at p_l: clearance = sd(p_l, box) - r_l
* cable: the segment [p_q, p_l], radius 0: clearance = min over s in [0, 1] of sd(p_q + s (p_l - p_q), box)
  (a straight cable also when the slack-cable plant lets it sag: an approximation then)

sd is the exact signed distance to the box B = {c - h <= p <= c + h}: outside, the Euclidean distance
|p - clip(p, c - h, c + h)|; inside, minus the depth to the nearest face, max_i(|p_i - c_i| - h_i) <= 0.
So a clearance <= 0 is contact or penetration: a **collision**.

Segment to box, exactly: outside, d^2(s) = sum_i max(0, lo_i - p_i(s), p_i(s) - hi_i)^2 is piecewise
quadratic in s with breakpoints where p_i(s) crosses lo_i or hi_i; each piece is minimised in closed form.
If that distance is 0 the segment enters the box, and its deepest point minimises the convex
piecewise-linear max over six linear functions +-(p_i(s) - c_i) - h_i, whose minimum lies at s = 0, 1 or
where two of them cross.

Workspace breach: the body's *centre* (p_q or p_l) outside the workspace box, boundary included as inside
(a payload lying on the floor at z = 0 is no breach). Centres, not spheres, because the thesis' workspace
constraints bound positions. Each breach and collision *episode* (from onset to the sample where it ends)
counts once; the samples in violation are counted too.

    GroundTruthRecorder(vehicle, workspace).record(t_s, plant, world) -> GroundTruthSample
    recorder.summary() -> dict (see :meth:`GroundTruthRecorder.summary`)
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from onboard.model import VehicleParams
from sim_bridge.world import ObstacleTruth, Workspace

BODIES = ("quad", "payload", "cable")


# --- exact geometry -----------------------------------------------------------------------------
def point_box_signed_distance(p: np.ndarray, center: np.ndarray, half_size: np.ndarray) -> float:
    """Signed distance [m] from p to the box |x - c| <= h: > 0 outside, <= 0 on or inside."""
    q = np.abs(np.asarray(p, float) - center) - half_size
    outside = float(np.linalg.norm(np.maximum(q, 0.0)))
    return outside if outside > 0.0 else float(np.max(q))


def segment_box_signed_distance(a: np.ndarray, b: np.ndarray, center: np.ndarray,
                                half_size: np.ndarray) -> tuple[float, float]:
    """Minimum signed distance [m] over the segment [a, b] to a box, and the parameter s where it is."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    d = b - a
    lo, hi = center - half_size, center + half_size
    # --- outside part: piecewise quadratic d^2(s)
    brk = [0.0, 1.0]
    for i in range(3):
        if d[i] != 0.0:
            for bound in (lo[i], hi[i]):
                s = (bound - a[i]) / d[i]
                if 0.0 < s < 1.0:
                    brk.append(float(s))
    brk.sort()
    best_s, best_d2 = 0.0, np.inf

    def dist2(s: float) -> float:
        p = a + s * d
        e = np.maximum(np.maximum(lo - p, p - hi), 0.0)
        return float(e @ e)

    for s0, s1 in itertools.pairwise(brk):
        mid = a + 0.5 * (s0 + s1) * d
        A = B = 0.0  # d^2 = A s^2 + B s + C on this piece
        for i in range(3):
            if mid[i] < lo[i]:
                bound = lo[i]
            elif mid[i] > hi[i]:
                bound = hi[i]
            else:
                continue
            A += d[i] * d[i]
            B += 2.0 * d[i] * (a[i] - bound)
        cands = [s0, s1]
        if A > 0.0:
            cands.append(min(max(-B / (2.0 * A), s0), s1))
        for s in cands:
            v = dist2(s)
            if v < best_d2:
                best_s, best_d2 = s, v
    if best_d2 > 0.0:
        return float(np.sqrt(best_d2)), best_s
    # --- inside: min over s of max_k g_k(s), g = +-(p_i(s) - c_i) - h_i, linear in s
    slopes = np.concatenate([d, -d])
    offsets = np.concatenate([a - center - half_size, center - a - half_size])
    cands = [0.0, 1.0]
    for j, k in itertools.combinations(range(6), 2):
        ds = slopes[j] - slopes[k]
        if ds != 0.0:
            s = (offsets[k] - offsets[j]) / ds
            if 0.0 < s < 1.0:
                cands.append(float(s))
    vals = [float(np.max(offsets + slopes * s)) for s in cands]
    i_best = int(np.argmin(vals))
    return min(vals[i_best], 0.0), cands[i_best]


# --- recorder -----------------------------------------------------------------------------------
class _PlantLike(Protocol):
    @property
    def pos_enu_m(self) -> np.ndarray: ...
    @property
    def payload_pos_enu_m(self) -> np.ndarray: ...


class _WorldLike(Protocol):
    @property
    def obstacles(self) -> list[ObstacleTruth]: ...


@dataclass(frozen=True)
class CollisionEvent:
    """Onset of contact of one body with one obstacle; ``end_s`` is None while it lasts."""

    t_s: float
    body: str
    obstacle: str
    obstacle_kind: str
    min_clearance_m: float
    end_s: float | None = None


@dataclass(frozen=True)
class GroundTruthSample:
    """Clearances at one instant: ``clearance_m[body][obstacle]`` [m], body in quad/payload/cable."""

    t_s: float
    clearance_m: dict[str, dict[str, float]]
    collisions: tuple[tuple[str, str], ...]        # (body, obstacle) in contact now
    quad_outside_workspace: bool
    payload_outside_workspace: bool

    def min_clearance_m(self, body: str) -> float:
        vals = self.clearance_m[body].values()
        return min(vals) if vals else float("inf")


@dataclass
class _Episode:
    start_s: float
    worst_m: float


@dataclass
class GroundTruthRecorder:
    """Records clearances every physics step and summarises them."""

    vehicle: VehicleParams
    workspace: Workspace = field(default_factory=Workspace)
    n_samples: int = 0
    events: list[CollisionEvent] = field(default_factory=list)
    _open: dict[tuple[str, str], tuple[int, _Episode]] = field(default_factory=dict)
    _min: dict[tuple[str, str], float] = field(default_factory=dict)   # (body, static|dynamic)
    _min_by_obstacle: dict[tuple[str, str], float] = field(default_factory=dict)
    collision_samples: int = 0
    breach_samples: dict[str, int] = field(default_factory=lambda: {"quad": 0, "payload": 0})
    breach_episodes: dict[str, int] = field(default_factory=lambda: {"quad": 0, "payload": 0})
    first_breach_s: float | None = None
    _was_out: dict[str, bool] = field(default_factory=lambda: {"quad": False, "payload": False})
    t_first_s: float | None = None
    t_last_s: float | None = None

    def clearances(self, p_q: np.ndarray, p_l: np.ndarray,
                   obstacles: list[ObstacleTruth]) -> dict[str, dict[str, float]]:
        out: dict[str, dict[str, float]] = {b: {} for b in BODIES}
        r_q, r_l = self.vehicle.quad_radius_m, self.vehicle.payload_radius_m
        for o in obstacles:
            c, h = np.asarray(o.center_enu_m, float), 0.5 * np.asarray(o.size_m, float)
            out["quad"][o.name] = point_box_signed_distance(p_q, c, h) - r_q
            out["payload"][o.name] = point_box_signed_distance(p_l, c, h) - r_l
            out["cable"][o.name] = segment_box_signed_distance(p_q, p_l, c, h)[0]
        return out

    def record(self, t_s: float, plant: _PlantLike, world: _WorldLike) -> GroundTruthSample:
        p_q, p_l = plant.pos_enu_m, plant.payload_pos_enu_m
        obstacles = world.obstacles
        kinds = {o.name: o.kind for o in obstacles}
        cl = self.clearances(p_q, p_l, obstacles)
        self.n_samples += 1
        self.t_first_s = t_s if self.t_first_s is None else self.t_first_s
        self.t_last_s = t_s
        now: list[tuple[str, str]] = []
        for body, per in cl.items():
            for name, c in per.items():
                group = "static" if kinds[name] == "static" else "dynamic"
                self._min[(body, group)] = min(self._min.get((body, group), np.inf), c)
                self._min_by_obstacle[(body, name)] = min(self._min_by_obstacle.get((body, name), np.inf), c)
                key = (body, name)
                if c <= 0.0:
                    now.append(key)
                    if key in self._open:
                        _, ep = self._open[key]
                        ep.worst_m = min(ep.worst_m, c)
                    else:
                        self.events.append(CollisionEvent(t_s, body, name, kinds[name], c))
                        self._open[key] = (len(self.events) - 1, _Episode(t_s, c))
                elif key in self._open:
                    self._close(key, t_s)
        if now:
            self.collision_samples += 1
        out = {"quad": not self.workspace.contains(p_q), "payload": not self.workspace.contains(p_l)}
        for body, is_out in out.items():
            if is_out:
                self.breach_samples[body] += 1
                if not self._was_out[body]:
                    self.breach_episodes[body] += 1
                if self.first_breach_s is None:
                    self.first_breach_s = t_s
            self._was_out[body] = is_out
        return GroundTruthSample(t_s, cl, tuple(now), out["quad"], out["payload"])

    def _close(self, key: tuple[str, str], t_s: float | None) -> None:
        idx, ep = self._open.pop(key)
        e = self.events[idx]
        self.events[idx] = CollisionEvent(e.t_s, e.body, e.obstacle, e.obstacle_kind, ep.worst_m, t_s)

    def summary(self) -> dict[str, Any]:
        """What a run did, as plain data (JSON-ready):

        * ``min_clearance_m``: {body: {"dynamic": m, "static": m}} (people and movers vs static; inf if none)
        * ``min_clearance_by_obstacle_m``: {body: {obstacle: m}}
        * ``collision_count`` (episodes), ``collision_samples``, ``collisions``: list of
          {t_s, end_s, body, obstacle, kind, min_clearance_m} (end_s None if still in contact)
        * ``workspace_breach_count`` (episodes, quad + payload), ``workspace_breaches``: per body,
          ``workspace_breach_samples``, ``first_breach_s`` (None if none)
        * ``samples``, ``t_first_s``, ``t_last_s``
        """
        events = [self._event_dict(i, e) for i, e in enumerate(self.events)]
        by_obs: dict[str, dict[str, float]] = {b: {} for b in BODIES}
        for (body, name), v in self._min_by_obstacle.items():
            by_obs[body][name] = float(v)
        return {
            "samples": self.n_samples, "t_first_s": self.t_first_s, "t_last_s": self.t_last_s,
            "min_clearance_m": {b: {g: float(self._min.get((b, g), np.inf)) for g in ("dynamic", "static")}
                                for b in BODIES},
            "min_clearance_by_obstacle_m": by_obs,
            "collision_count": len(self.events),
            "collision_samples": self.collision_samples,
            "collisions": events,
            "workspace_breach_count": sum(self.breach_episodes.values()),
            "workspace_breaches": dict(self.breach_episodes),
            "workspace_breach_samples": dict(self.breach_samples),
            "first_breach_s": self.first_breach_s,
        }

    def _event_dict(self, i: int, e: CollisionEvent) -> dict[str, Any]:
        worst = e.min_clearance_m
        for idx, ep in self._open.values():
            if idx == i:
                worst = ep.worst_m
        return {"t_s": e.t_s, "end_s": e.end_s, "body": e.body, "obstacle": e.obstacle,
                "kind": e.obstacle_kind, "min_clearance_m": float(worst)}
