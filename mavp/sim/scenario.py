"""Scenario files (``configs/scenarios/*.yaml``): what ``mavp sim`` flies. A strict, documented schema.

Example::

    name: crossing_perpendicular
    description: thesis VI-B.1, a person walks across the path
    duration_s: 25                     # simulated seconds at most
    seed: 0                            # default seed (``--seed`` overrides)
    vehicle: bebop2                    # configs/vehicles/<name>.yaml
    workspace: {min_m: [-3, -1.5, 0], max_m: [3, 1.5, 2.6]}
    start_enu_m: [-1.5, 0.0, 1.9]      # the vehicle takes off from below this point to its height
    goal: {kind: point, point_m: [1.5, 0.0, 1.9]}       # or waypoints / ellipse (groundstation.config)
    obstacles:                         # sim_bridge.world.ObstacleSpec; people default 0.5 x 0.5 x 1.8 m
      - {name: person1, kind: path, waypoints_m: [[0, 1.4, 0.9], [0, -1.4, 0.9]], speed_m_s: 0.8}
    planner: {horizon: 18}             # onboard.planner.config.PlannerConfig fields to change
    failsafe: {}                       # onboard.safety.fsm.FailsafeConfig fields to change
    onboard: {actuation_lag_s: 0.05}   # onboard.config.OnboardConfig fields to change (not link/zenoh/log)
    fidelity: {actuation_lag_s: 0.05}  # sim_bridge.fidelity.FidelityConfig (mismatch, mocap noise, ...)
    end: {hold_at_goal_s: 2.0, land: true}
    # optional, for the thesis' studies (mavp/eval):
    initial_swing_max_deg: 10          # random initial swing |theta_l|, |phi_l| < 10 deg at the mission start
    obstacles_start_with_mission: true # people stand still until the planner takes over
    random_obstacles: {count: 4, max_speed_m_s: 1.0}   # V-A2: seeded random movers (RandomObstacles)
    # optional, for fault scenarios (SAFETY.md, `mavp faults`):
    faults: [{kind: mocap_dropout, at_s: 3.0, duration_s: 1.0}]      # mavp.sim.faults.FaultSpec
    expect: {ends: landed, events: [[->hold, mocap stale]]}           # mavp.sim.expect.Expectation

The run starts when the vehicle hovers at ``start_enu_m`` (the planner took over from the take-off):
time-to-goal counts from there (thesis V: the time after which the distance to the goal stays < 0.2 m).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import Field, model_validator

from groundstation.config import GoalProgramConfig, NoGoalProgram
from mavp.schema import CONFIG_DIR, StrictModel, load_yaml
from mavp.sim.expect import Expectation
from mavp.sim.faults import FaultSpec
from sim_bridge.fidelity import FidelityConfig
from sim_bridge.world import PERSON_SIZE_M, ObstacleSpec, Workspace

SCENARIO_DIR = CONFIG_DIR / "scenarios"
# OnboardConfig keys mavp sim writes itself; a scenario's ``onboard:`` may set the others
ONBOARD_KEYS_SET_BY_SIM = frozenset({"vehicle", "namespace", "link", "zenoh_connect", "zenoh_listen", "rate_hz",
                                     "planner_overrides", "failsafe", "log", "lockstep"})
Vec3 = tuple[float, float, float]


def planner_kind(world_kind: str) -> str:
    """What the ground station tells the planner an obstacle of the simulator's kind is (``mavp.wire``):
    ``static`` structure, a ``person`` (a random walker, a path follower) or a ``moving`` thing."""
    return {"static": "static", "random_walk": "person", "path": "person"}.get(world_kind, "moving")


class EndConfig(StrictModel):
    hold_at_goal_s: float = Field(2.0, ge=0, description="end this long after a point goal is reached [s]")
    land: bool = Field(True, description="land at the end and wait for touch-down")
    land_timeout_s: float = Field(15.0, gt=0, description="simulated seconds allowed for landing")


class RandomObstacles(StrictModel):
    """Seeded random dynamic obstacles (article V-A2: "randomly placed obstacles with randomised velocities
    <= 1 m/s"). The thesis does not give the generator; ours (the same as ``onboard.planner.scenes``):
    centres uniform over the workspace floor where the footprint fits, at least ``min_distance_m`` (in x, y)
    from the start and the goal; speed uniform in [0, ``max_speed_m_s``], heading uniform in [-pi, pi),
    horizontal; constant velocity, reflected elastically at the workspace walls (a room keeps people in)."""

    count: int = Field(ge=0, le=32, description="number of movers")
    size_m: Vec3 = Field(default=PERSON_SIZE_M, description="full cuboid dimensions [m]")
    max_speed_m_s: float = Field(default=1.0, ge=0)
    min_distance_m: float = Field(default=1.0, ge=0, description="from start and goal, horizontally [m]")
    name_prefix: str = "mover"


class Scenario(StrictModel):
    name: str
    description: str = ""
    duration_s: float = Field(30.0, gt=0, le=7200, description="simulated seconds at most")
    seed: int = Field(0, ge=0)
    vehicle: str = "bebop2"
    workspace: Workspace = Field(default_factory=Workspace)
    start_enu_m: Vec3 = (-2.0, 0.0, 1.0)
    goal: GoalProgramConfig = Field(default_factory=NoGoalProgram)
    obstacles: tuple[ObstacleSpec, ...] = ()
    planner: dict[str, Any] = Field(default_factory=dict, description="PlannerConfig fields to change")
    failsafe: dict[str, Any] = Field(default_factory=dict, description="FailsafeConfig fields to change")
    onboard: dict[str, Any] = Field(default_factory=dict, description="OnboardConfig fields to change")
    fidelity: FidelityConfig = Field(default_factory=FidelityConfig)
    end: EndConfig = Field(default_factory=EndConfig)
    rate_hz: float = Field(20.0, gt=0, le=100, description="onboard control rate")
    faults: tuple[FaultSpec, ...] = Field((), description="fault schedule (mavp.sim.faults, SAFETY.md)")
    expect: Expectation | None = Field(None, description="what the flight must show (mavp.sim.expect; "
                                                          "`mavp faults` checks it)")
    autopilot_params: dict[str, float] = Field(
        default_factory=lambda: {"GUID_TIMEOUT": 0.5},
        description="simulated autopilot parameters (sim_bridge.params); GUID_TIMEOUT 0.5 s as in "
                    "deploy/ardupilot/mocap-guided.param")
    initial_swing_max_deg: float = Field(
        0.0, ge=0, lt=60, description="random initial swing at the mission start: theta_l, phi_l uniform in "
        "(-max, max) per seed (article V-A1: < 10 deg); 0: none")
    obstacles_start_with_mission: bool = Field(
        False, description="obstacle motion starts when the planner takes over (the thesis' t = 0), "
        "so obstacle start_s counts from there")
    random_obstacles: RandomObstacles | None = Field(None, description="seeded random movers, added per seed")

    @model_validator(mode="after")
    def _consistent(self) -> Scenario:
        lo, hi = self.workspace.min_m, self.workspace.max_m
        if not all(a < s < b for a, s, b in zip(lo, self.start_enu_m, hi, strict=True)):
            raise ValueError(f"start_enu_m {self.start_enu_m} is outside the workspace {lo}..{hi}")
        if self.start_enu_m[2] < 0.3:
            raise ValueError("start_enu_m height must be at least 0.3 m (the vehicle takes off to it)")
        names = [o.name for o in self.obstacles]
        if len(set(names)) != len(names):
            raise ValueError(f"obstacle names must be unique: {names}")
        # validate the overrides now, with the real schemas, so a typo fails before any process starts
        from onboard.planner.config import load_planner_config
        from onboard.safety.fsm import FailsafeConfig

        if self.planner:
            load_planner_config().replace(**self.planner)
        if self.failsafe:
            FailsafeConfig.model_validate(self.failsafe)
        if self.onboard:
            from onboard.config import OnboardConfig

            owned = sorted(set(self.onboard) & ONBOARD_KEYS_SET_BY_SIM)
            if owned:
                raise ValueError(f"onboard: {owned} are set by mavp sim itself (use planner:/failsafe:/rate_hz)")
            OnboardConfig.model_validate(self.onboard)
        return self


@dataclass(frozen=True)
class ResolvedScenario:
    """A scenario with its per-seed random draws made: what one run flies."""

    scenario: Scenario                        # obstacles include the random movers; random_obstacles None
    initial_swing_rad: tuple[float, float] | None

    def summary(self) -> dict[str, Any]:
        return {"initial_swing_rad": self.initial_swing_rad,
                "obstacles": [o.model_dump(mode="json", exclude_none=True) for o in self.scenario.obstacles]}


def resolve_scenario(sc: Scenario, seed: int) -> ResolvedScenario:
    """Draw the seeded random parts (initial swing, random movers); independent streams per part."""
    swing = None
    if sc.initial_swing_max_deg > 0:
        lim = math.radians(sc.initial_swing_max_deg)
        a, b = np.random.default_rng([seed, 1]).uniform(-lim, lim, 2)
        swing = (float(a), float(b))
    obstacles = sc.obstacles
    ro = sc.random_obstacles
    if ro is not None and ro.count > 0:
        obstacles = obstacles + _random_movers(sc, ro, np.random.default_rng([seed, 2]))
    return ResolvedScenario(sc.model_copy(update={"obstacles": obstacles, "random_obstacles": None}), swing)


def _random_movers(sc: Scenario, ro: RandomObstacles, rng: np.random.Generator) -> tuple[ObstacleSpec, ...]:
    half = 0.5 * np.asarray(ro.size_m, float)
    lo, hi = np.asarray(sc.workspace.min_m, float) + half, np.asarray(sc.workspace.max_m, float) - half
    keep_clear = [np.asarray(sc.start_enu_m[:2], float)]
    goal = sc.goal.point_m if sc.goal.kind == "point" else None
    if goal is not None:
        keep_clear.append(np.asarray(goal[:2], float))
    out: list[ObstacleSpec] = []
    for _ in range(10000):
        if len(out) == ro.count:
            break
        p = rng.uniform(lo[:2], hi[:2])
        if min(float(np.linalg.norm(p - c)) for c in keep_clear) < ro.min_distance_m:
            continue
        speed, heading = rng.uniform(0.0, ro.max_speed_m_s), rng.uniform(-math.pi, math.pi)
        out.append(ObstacleSpec(
            name=f"{ro.name_prefix}{len(out)}", kind="constant_velocity", size_m=ro.size_m,
            position_m=(float(p[0]), float(p[1]), float(sc.workspace.min_m[2] + half[2])),
            velocity_m_s=(speed * math.cos(heading), speed * math.sin(heading), 0.0), bounce=True))
    else:
        raise ValueError(f"could not place {ro.count} random obstacles {ro.min_distance_m} m from start/goal")
    return tuple(out)


def load_scenario(name_or_path: str | Path) -> Scenario:
    """A scenario by path, or by name from ``configs/scenarios/``."""
    path = Path(name_or_path)
    if not path.suffix and not path.exists():
        path = SCENARIO_DIR / f"{name_or_path}.yaml"
    return load_yaml(Scenario, path)
