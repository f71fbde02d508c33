"""People and obstacles of the simulated world: true axis-aligned cuboids that move.

Every obstacle is an axis-aligned cuboid of full dimensions ``size_m`` = (u, v, w) [m] along ENU x, y, z,
placed by its **centre** (``position_m``, ENU [m]). People default to 0.5 x 0.5 x 1.8 m (the thesis gives
no size, SEED-NOTES), so a person standing on the floor has its centre at z = 0.9 m. Kinds:

* ``static``: stays at ``position_m``.
* ``constant_velocity``: ``position_m + velocity_m_s * (t - start_s)`` from ``start_s`` on; with
  ``bounce`` it reflects elastically off the workspace walls (its footprint stays inside).
* ``path``: through ``waypoints_m`` (centres) at ``speed_m_s`` (or ``segment_speeds_m_s``, one per
  segment), starting at the first waypoint at ``start_s``; with ``loop`` it returns to the first waypoint
  and goes round again, otherwise it stops at the last one.
* ``random_walk`` (people walking at random, thesis VI-B.2: mean 0.5 m/s, max 1.2 m/s): a random-waypoint
  walk. The walker heads in a straight line to a waypoint drawn uniformly from the part of the workspace
  where its whole footprint fits (the workspace is a box, so the straight path stays inside); on arrival
  it draws the next one. Its speed is redrawn every ``speed_hold_s`` seconds (not at the waypoints) from a
  normal distribution truncated to [``min_speed_m_s``, ``max_speed_m_s``] whose location is solved so the
  truncated mean is ``mean_speed_m_s`` (scale ``speed_std_m_s``). Redrawing on a clock, not per leg
  (slow legs would last longer and pull the average down), makes the time-averaged speed equal the
  distribution's mean. With ``relax_s`` > 0 (default 0.5 s) the walker has inertia: its pace relaxes to the
  drawn speed with that time constant (the social-force model's, Helbing & Molnar 1995) and its direction
  turns at most ``turn_rate_deg_s`` (120 deg/s), so turning back takes about 1.5 s, as a person's does,
  instead of no time; the path curves, so a waypoint is taken within 0.15 m. It walks on the floor (centre at
  z = w/2) unless ``position_m`` gives a start (then its z is kept); without one it starts at a random
  point. Walkers do not avoid each other. By default they do not avoid the vehicle either (the hardest
  case: a person who never looks up). With ``keep_away_m`` > 0 (and ``relax_s`` > 0) a walker notices the
  vehicle's bodies (``world.step(dt, avoid=[p_quad, p_payload])``) nearer than that, horizontally, from its
  centre and not behind it: it turns away (its desired direction is the target's less twice the closeness
  ``w = 1 - d / keep_away_m`` times the unit vector to the body) and slows to ``(1 - w)`` of its pace, as
  people give a drone room; a waypoint that close to the vehicle is given up for another.

Reproducible: each obstacle draws from its own generator seeded by (world seed, obstacle name), so adding
a static obstacle does not change how the others walk. Config objects are pydantic (``StrictModel``)::

    World(specs, workspace, seed)   world.step(dt, avoid=())   world.t_s   world.obstacles -> list[ObstacleTruth]
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from mavp.schema import StrictModel
from mavp.wire import WireError, check_name

Vec3 = tuple[float, float, float]
ObstacleKind = Literal["static", "constant_velocity", "path", "random_walk"]
PERSON_SIZE_M: Vec3 = (0.5, 0.5, 1.8)
RESERVED_NAMES = frozenset({"vehicle", "payload"})  # mocap bodies of the vehicle itself


class Workspace(StrictModel):
    """The axis-aligned flight volume, ENU [m]; thesis default x in [-3, 3], y in [-1.5, 1.5], z in [0, 2.6]."""

    min_m: Vec3 = (-3.0, -1.5, 0.0)
    max_m: Vec3 = (3.0, 1.5, 2.6)

    @model_validator(mode="after")
    def _ordered(self) -> Workspace:
        if not all(hi > lo for lo, hi in zip(self.min_m, self.max_m, strict=True)):
            raise ValueError(f"workspace max_m {self.max_m} must exceed min_m {self.min_m} on every axis")
        return self

    @property
    def lo(self) -> np.ndarray:
        return np.asarray(self.min_m, float)

    @property
    def hi(self) -> np.ndarray:
        return np.asarray(self.max_m, float)

    def contains(self, p: np.ndarray, margin_m: float = 0.0) -> bool:
        """p inside the box shrunk by ``margin_m`` (boundary included)."""
        p = np.asarray(p, float)
        return bool(np.all(p >= self.lo + margin_m) and np.all(p <= self.hi - margin_m))


class ObstacleSpec(StrictModel):
    """One person or obstacle; ``position_m`` is the cuboid's centre, ENU [m]."""

    name: str
    kind: ObstacleKind = "static"
    size_m: Vec3 = Field(default=PERSON_SIZE_M, description="full cuboid dimensions (u, v, w) [m]")
    position_m: Vec3 | None = Field(default=None, description="centre at t = 0 (start) [m]")
    velocity_m_s: Vec3 = Field(default=(0.0, 0.0, 0.0), description="constant_velocity [m/s]")
    bounce: bool = Field(default=False, description="constant_velocity: reflect off workspace walls")
    start_s: float = Field(default=0.0, ge=0, description="constant_velocity/path: motion starts [s]")
    waypoints_m: tuple[Vec3, ...] = Field(default=(), description="path: centres to pass [m]")
    speed_m_s: float = Field(default=0.5, gt=0, description="path: speed along every segment [m/s]")
    segment_speeds_m_s: tuple[float, ...] | None = Field(default=None, description="path: per segment")
    loop: bool = Field(default=False, description="path: return to the first waypoint and repeat")
    mean_speed_m_s: float = Field(default=0.5, gt=0, description="random_walk: time-mean speed [m/s]")
    max_speed_m_s: float = Field(default=1.2, gt=0, description="random_walk: speed cap [m/s]")
    min_speed_m_s: float = Field(default=0.1, ge=0, description="random_walk: slowest walk [m/s]")
    speed_std_m_s: float = Field(default=0.3, gt=0, description="random_walk: scale of the speed law")
    speed_hold_s: float = Field(default=2.0, gt=0, description="random_walk: speed redrawn every [s]")
    relax_s: float = Field(default=0.5, ge=0, description="random_walk: the walker's pace relaxes to the drawn "
                           "speed with this time constant, as in the social-force model (Helbing & Molnar 1995: "
                           "0.5 s), and its heading turns at most turn_rate_deg_s; 0: turns and speed changes "
                           "take no time")
    turn_rate_deg_s: float = Field(default=120.0, gt=0, description="random_walk with relax_s > 0: the "
                                   "fastest turn of the walking direction [deg/s]")
    keep_away_m: float = Field(default=0.0, ge=0, description="random_walk with relax_s > 0: turn away from and "
                               "slow down for the vehicle's bodies nearer than this, horizontally, from the "
                               "walker's centre [m]; 0: the walker never notices the vehicle")

    @model_validator(mode="after")
    def _consistent(self) -> ObstacleSpec:
        try:
            check_name(self.name, "obstacle name")
        except WireError as exc:
            raise ValueError(str(exc)) from None
        if self.name in RESERVED_NAMES:
            raise ValueError(f"obstacle name {self.name!r} is reserved for the vehicle's mocap bodies")
        if any(s <= 0 for s in self.size_m):
            raise ValueError(f"size_m {self.size_m} must be positive")
        if self.kind in ("static", "constant_velocity") and self.position_m is None:
            raise ValueError(f"a {self.kind} obstacle needs position_m (its centre)")
        if self.kind == "path":
            if len(self.waypoints_m) < 2:
                raise ValueError("a path obstacle needs at least two waypoints_m")
            n_seg = len(self.waypoints_m) - (0 if self.loop else 1)
            sp = self.segment_speeds_m_s
            if sp is not None and (len(sp) != n_seg or any(v <= 0 for v in sp)):
                raise ValueError(f"segment_speeds_m_s needs {n_seg} positive speeds, got {sp}")
        if self.kind == "random_walk" and not (
                self.min_speed_m_s < self.mean_speed_m_s < self.max_speed_m_s):
            raise ValueError("random_walk needs min_speed_m_s < mean_speed_m_s < max_speed_m_s")
        if self.keep_away_m > 0 and (self.kind != "random_walk" or self.relax_s <= 0):
            raise ValueError("keep_away_m needs a random_walk with relax_s > 0")
        return self


class WorldSpec(StrictModel):
    """A scenario's world: the workspace and its obstacles (for YAML)."""

    workspace: Workspace = Field(default_factory=Workspace)
    obstacles: tuple[ObstacleSpec, ...] = ()


@dataclass(frozen=True)
class ObstacleTruth:
    """Where an obstacle truly is now: centre, full size and velocity, ENU."""

    name: str
    kind: str
    center_enu_m: np.ndarray
    size_m: np.ndarray
    vel_enu_m_s: np.ndarray

    @property
    def half_size_m(self) -> np.ndarray:
        return 0.5 * self.size_m


@lru_cache(maxsize=64)
def _truncnorm_loc(mean: float, std: float, lo: float, hi: float) -> float:
    """Location of a normal(loc, std) truncated to [lo, hi] whose mean is ``mean``."""
    from scipy.optimize import brentq  # here, not at the top: every process that reads a scenario file
    from scipy.stats import truncnorm  # imports this module, and only the simulator draws walks

    def excess(loc: float) -> float:
        a, b = (lo - loc) / std, (hi - loc) / std
        return float(truncnorm.mean(a, b, loc=loc, scale=std)) - mean
    return float(brentq(excess, lo - 10 * std, hi + 10 * std))


@dataclass
class _Mover:
    spec: ObstacleSpec
    pos: np.ndarray
    vel: np.ndarray = field(default_factory=lambda: np.zeros(3))
    rng: np.random.Generator | None = None
    # path / random walk bookkeeping
    leg: int = 0
    target: np.ndarray | None = None
    speed: float = 0.0
    next_speed_change_s: float = 0.0
    done: bool = False


class World:
    """Moves the obstacles; ``world.obstacles`` is their truth at ``world.t_s``."""

    def __init__(self, specs: list[ObstacleSpec] | tuple[ObstacleSpec, ...] = (),
                 workspace: Workspace | None = None, seed: int = 0) -> None:
        self.workspace = workspace or Workspace()
        self.seed = int(seed)
        self.t_s = 0.0
        names = [s.name for s in specs]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"obstacle names must be unique; repeated: {dup}")
        self._movers = [self._make(s) for s in specs]
        self._avoid: list[np.ndarray] = []

    @classmethod
    def from_spec(cls, spec: WorldSpec, seed: int = 0) -> World:
        return cls(spec.obstacles, spec.workspace, seed)

    # --- construction ---------------------------------------------------------------------------
    def _footprint_box(self, spec: ObstacleSpec) -> tuple[np.ndarray, np.ndarray]:
        """Where the centre may be so the cuboid stays inside the workspace (x, y) and on the floor (z)."""
        half = 0.5 * np.asarray(spec.size_m, float)
        lo, hi = self.workspace.lo + half, self.workspace.hi - half
        if np.any(hi[:2] < lo[:2]):
            raise ValueError(f"obstacle {spec.name!r} of size {spec.size_m} does not fit the workspace")
        return lo, hi

    def _make(self, spec: ObstacleSpec) -> _Mover:
        rng = np.random.default_rng([self.seed, zlib.crc32(spec.name.encode())])
        if spec.kind == "path":
            m = _Mover(spec, np.asarray(spec.waypoints_m[0], float), rng=rng)
            return m
        if spec.kind == "random_walk":
            lo, hi = self._footprint_box(spec)
            if spec.position_m is None:
                pos = rng.uniform(lo, hi)
                pos[2] = self.workspace.lo[2] + 0.5 * spec.size_m[2]
            else:
                pos = np.asarray(spec.position_m, float)
                if np.any(pos[:2] < lo[:2] - 1e-9) or np.any(pos[:2] > hi[:2] + 1e-9):
                    raise ValueError(f"random walker {spec.name!r} starts at {spec.position_m}, where its "
                                     f"footprint leaves the workspace (centre x, y must lie in "
                                     f"[{lo[0]:.2f}, {hi[0]:.2f}] x [{lo[1]:.2f}, {hi[1]:.2f}])")
            m = _Mover(spec, pos, rng=rng)
            m.target = self._random_target(m)
            m.speed = self._random_speed(m)
            m.next_speed_change_s = spec.speed_hold_s
            m.vel = self._heading(m) * m.speed
            return m
        assert spec.position_m is not None  # checked by ObstacleSpec
        return _Mover(spec, np.asarray(spec.position_m, float), rng=rng)

    def _random_target(self, m: _Mover) -> np.ndarray:
        assert m.rng is not None
        lo, hi = self._footprint_box(m.spec)
        t = m.rng.uniform(lo, hi)
        t[2] = m.pos[2]
        return t

    def _random_speed(self, m: _Mover) -> float:
        s = m.spec
        assert m.rng is not None
        loc = _truncnorm_loc(s.mean_speed_m_s, s.speed_std_m_s, s.min_speed_m_s, s.max_speed_m_s)
        a, b = (s.min_speed_m_s - loc) / s.speed_std_m_s, (s.max_speed_m_s - loc) / s.speed_std_m_s
        from scipy.stats import truncnorm

        v = float(truncnorm.rvs(a, b, loc=loc, scale=s.speed_std_m_s, random_state=m.rng))
        return min(max(v, s.min_speed_m_s), s.max_speed_m_s)

    @staticmethod
    def _heading(m: _Mover) -> np.ndarray:
        assert m.target is not None
        d = m.target - m.pos
        n = float(np.linalg.norm(d))
        return d / n if n > 1e-12 else np.zeros(3)

    # --- truth ----------------------------------------------------------------------------------
    @property
    def obstacles(self) -> list[ObstacleTruth]:
        return [ObstacleTruth(m.spec.name, m.spec.kind, m.pos.copy(), np.asarray(m.spec.size_m, float),
                              m.vel.copy()) for m in self._movers]

    def obstacle(self, name: str) -> ObstacleTruth:
        for o in self.obstacles:
            if o.name == name:
                return o
        raise KeyError(f"no obstacle named {name!r}")

    # --- motion ---------------------------------------------------------------------------------
    def step(self, dt: float, avoid: Sequence[np.ndarray] = ()) -> None:
        """Advance every obstacle by ``dt`` seconds (exactly: events inside dt are resolved). ``avoid``: the
        vehicle's body positions (ENU [m]) for walkers with ``keep_away_m``, held over ``dt``."""
        if not (math.isfinite(dt) and dt >= 0):
            raise ValueError(f"dt must be a non-negative finite number of seconds, got {dt}")
        self._avoid = [np.asarray(p, float)[:2] for p in avoid if np.all(np.isfinite(np.asarray(p, float)))]
        t0 = self.t_s
        for m in self._movers:
            kind = m.spec.kind
            if kind == "constant_velocity":
                self._step_cv(m, t0, dt)
            elif kind == "path":
                self._step_path(m, t0, dt)
            elif kind == "random_walk":
                self._step_walk(m, t0, dt)
        self.t_s = t0 + dt

    def _step_cv(self, m: _Mover, t0: float, dt: float) -> None:
        s = m.spec
        active = max(0.0, t0 + dt - max(t0, s.start_s))
        if m.target is None:  # the (signed, after bounces) velocity lives in m.target
            m.target = np.asarray(s.velocity_m_s, float).copy()
        v = m.target
        m.pos = m.pos + v * active
        if s.bounce:
            lo, hi = self._footprint_box(s)
            for i in range(3):
                if v[i] == 0.0 or hi[i] <= lo[i]:
                    continue
                while not lo[i] <= m.pos[i] <= hi[i]:  # elastic reflection off the walls
                    wall = hi[i] if m.pos[i] > hi[i] else lo[i]
                    m.pos[i] = 2 * wall - m.pos[i]
                    v[i] = -v[i]
        m.vel = v.copy() if t0 + dt >= s.start_s else np.zeros(3)

    def _path_geometry(self, m: _Mover) -> tuple[list[np.ndarray], list[float]]:
        s = m.spec
        pts = [np.asarray(p, float) for p in s.waypoints_m]
        if s.loop:
            pts.append(pts[0])
        speeds = list(s.segment_speeds_m_s) if s.segment_speeds_m_s else [s.speed_m_s] * (len(pts) - 1)
        return pts, speeds

    def _step_path(self, m: _Mover, t0: float, dt: float) -> None:
        s = m.spec
        remaining = max(0.0, t0 + dt - max(t0, s.start_s))
        pts, speeds = self._path_geometry(m)
        while remaining > 1e-12 and not m.done:
            goal = pts[m.leg + 1]
            dist = float(np.linalg.norm(goal - m.pos))
            v = speeds[m.leg]
            if dist > v * remaining:
                m.pos = m.pos + (goal - m.pos) / dist * v * remaining
                break
            m.pos = goal.copy()
            remaining -= dist / v
            m.leg += 1
            if m.leg == len(pts) - 1:
                if s.loop:
                    m.leg = 0
                else:
                    m.done = True
        m.vel = np.zeros(3)
        if not m.done and t0 + dt >= s.start_s:
            d = pts[m.leg + 1] - m.pos
            n = float(np.linalg.norm(d))
            if n > 1e-12:
                m.vel = d / n * speeds[m.leg]

    def _step_walk(self, m: _Mover, t0: float, dt: float) -> None:
        if m.spec.relax_s > 0:
            self._step_walk_relaxed(m, t0, dt)
            return
        t, t_end = t0, t0 + dt
        while t < t_end - 1e-12:
            assert m.target is not None
            dist = float(np.linalg.norm(m.target - m.pos))
            t_arrive = t + dist / m.speed
            t_next = min(t_end, t_arrive, m.next_speed_change_s)
            m.pos = m.pos + self._heading(m) * m.speed * (t_next - t)
            t = t_next
            if t >= t_arrive - 1e-12:
                m.pos = m.target.copy()
                m.target = self._random_target(m)
            if t >= m.next_speed_change_s - 1e-12:
                m.speed = self._random_speed(m)
                m.next_speed_change_s = t + m.spec.speed_hold_s
        lo, hi = self._footprint_box(m.spec)
        m.pos[:2] = np.clip(m.pos[:2], lo[:2], hi[:2])  # guards round-off only
        m.vel = self._heading(m) * m.speed

    WALK_SUBSTEP_S = 0.01
    ARRIVE_M = 0.15

    def _step_walk_relaxed(self, m: _Mover, t0: float, dt: float) -> None:
        """The walk with inertia: the walking direction turns towards the target at most ``turn_rate_deg_s``,
        the pace relaxes to the drawn speed with time constant ``relax_s``. A target within ARRIVE_M counts
        as reached; one inside the turning circle, behind, is given up for a new one (a person re-plans
        rather than circling)."""
        s = m.spec
        w_max = np.radians(s.turn_rate_deg_s)
        lo, hi = self._footprint_box(s)
        n = max(1, int(np.ceil(dt / self.WALK_SUBSTEP_S - 1e-9)))
        h = dt / n
        k = 1.0 - np.exp(-h / s.relax_s)
        pace = float(np.linalg.norm(m.vel[:2]))
        psi = float(np.arctan2(m.vel[1], m.vel[0])) if pace > 1e-9 else None
        t = t0
        for _ in range(n):
            assert m.target is not None
            d = (m.target - m.pos)[:2]
            dist = float(np.linalg.norm(d))
            if psi is None:
                psi = float(np.arctan2(d[1], d[0]))
            err = float(np.angle(np.exp(1j * (np.arctan2(d[1], d[0]) - psi))))
            r_turn = pace / w_max if w_max > 0 else 0.0
            near_vehicle = s.keep_away_m > 0 and any(
                float(np.linalg.norm(m.target[:2] - b)) < s.keep_away_m for b in self._avoid)
            if dist < self.ARRIVE_M or (abs(err) > np.pi / 2 and dist < 2.0 * r_turn) or near_vehicle:
                m.target = self._random_target(m)  # (one beside the vehicle is given up: it would be circled)
                continue
            want = m.speed
            if s.keep_away_m > 0 and self._avoid:
                e = np.array([np.cos(psi), np.sin(psi)])
                push = np.zeros(2)
                for b in self._avoid:
                    rel = b - m.pos[:2]
                    r = float(np.linalg.norm(rel))
                    if 1e-9 < r < s.keep_away_m and float(rel @ e) > -0.2 * r:  # near, and not behind
                        w = 1.0 - r / s.keep_away_m
                        push -= 2.0 * w * rel / r
                        want = min(want, m.speed * (1.0 - w))
                if push.any():
                    goal_dir = d / dist + push
                    err = float(np.angle(np.exp(1j * (np.arctan2(goal_dir[1], goal_dir[0]) - psi))))
            psi += float(np.clip(err, -w_max * h, w_max * h))
            pace += (want - pace) * k
            m.pos = m.pos.copy()
            m.pos[:2] += pace * h * np.array([np.cos(psi), np.sin(psi)])
            m.pos[:2] = np.clip(m.pos[:2], lo[:2], hi[:2])  # a curve may graze a wall: it stops there
            t += h
            if t >= m.next_speed_change_s - 1e-12:
                m.speed = self._random_speed(m)
                m.next_speed_change_s = t + s.speed_hold_s
        m.vel = np.zeros(3)
        if psi is not None:
            m.vel[:2] = pace * np.array([np.cos(psi), np.sin(psi)])
