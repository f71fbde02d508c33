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
    fidelity: {actuation_lag_s: 0.05}  # sim_bridge.fidelity.FidelityConfig (mismatch, mocap noise, ...)
    end: {hold_at_goal_s: 2.0, land: true}

The run starts when the vehicle hovers at ``start_enu_m`` (the planner took over from the take-off):
time-to-goal counts from there (thesis V: the time after which the distance to the goal stays < 0.2 m).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from pydantic import Field, model_validator

from groundstation.config import GoalProgramConfig, NoGoalProgram
from mavp.schema import CONFIG_DIR, StrictModel, load_yaml
from sim_bridge.fidelity import FidelityConfig
from sim_bridge.world import ObstacleSpec, Workspace

SCENARIO_DIR = CONFIG_DIR / "scenarios"
Vec3 = tuple[float, float, float]


class EndConfig(StrictModel):
    hold_at_goal_s: float = Field(2.0, ge=0, description="end this long after a point goal is reached [s]")
    land: bool = Field(True, description="land at the end and wait for touch-down")
    land_timeout_s: float = Field(15.0, gt=0, description="simulated seconds allowed for landing")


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
    fidelity: FidelityConfig = Field(default_factory=FidelityConfig)
    end: EndConfig = Field(default_factory=EndConfig)
    rate_hz: float = Field(20.0, gt=0, le=100, description="onboard control rate")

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
        return self


def load_scenario(name_or_path: str | Path) -> Scenario:
    """A scenario by path, or by name from ``configs/scenarios/``."""
    path = Path(name_or_path)
    if not path.suffix and not path.exists():
        path = SCENARIO_DIR / f"{name_or_path}.yaml"
    return load_yaml(Scenario, path)
