"""The thesis' baselines of Table IV (article V-B), built from the same problem and solvers.

* **Minimal swing**: the NMPC with w_swing = 1 (instead of 0.001), N = 18: :func:`minimal_swing_config`.
* **Pre-generated**: one long offline solve (N = 200, IPOPT to convergence) from start to goal, then
  tracked (:class:`PregeneratedTracker`). Two choices the thesis leaves open, made here:
  (i) with eq 28 as a *terminal* cost only, a 10 s plan has no reason to arrive before its end, while the
  thesis' pre-generated plan arrives *earlier* than the NMPC (2.25 s vs 2.65 s); so the offline problem
  also carries eq 28 as a stage cost (``weights.navigation_stage``, default 1.0 here);
  (ii) "tracked" is open-loop replay of the planned inputs, which is exact when the plant is the planner's
  own RK2 model (the thesis' simulation setting) and drifts under model mismatch: that drift is part of
  what the comparison shows. Obstacles are predicted at constant velocity over the whole plan.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from onboard.model.params import VehicleParams
from onboard.planner.config import PlannerConfig, SolverMethod
from onboard.planner.planner import Planner
from onboard.planner.types import ObstacleEstimate, PlanResult, Setpoint, Vec3

PREGENERATED_HORIZON = 200


def minimal_swing_config(config: PlannerConfig, swing_weight: float = 1.0) -> PlannerConfig:
    """Table IV's "minimal swing" NMPC: the same planner with a high swing weight."""
    return config.replace(weights={**config.weights.model_dump(), "swing": swing_weight})


def pregenerated_config(config: PlannerConfig, horizon: int = PREGENERATED_HORIZON,
                        navigation_stage: float = 1.0) -> PlannerConfig:
    """The offline problem: long horizon, converged IPOPT, eq 28 also as a stage cost."""
    return config.replace(
        horizon=horizon,
        weights={**config.weights.model_dump(), "navigation_stage": navigation_stage},
        solver={**config.solver.model_dump(), "method": SolverMethod.IPOPT.value,
                "ipopt_max_iterations": 3000})


@dataclass(frozen=True)
class PregeneratedTracker:
    """Replays a pre-generated plan: the input of the stage the clock is in, zero after its end."""

    plan: PlanResult
    dt_s: float
    offline_s: float

    def setpoint(self, t_s: float) -> Setpoint:
        k = int(np.floor(t_s / self.dt_s + 1e-9))
        if k < 0 or k >= self.plan.u_traj.shape[0]:
            return Setpoint(0.0, 0.0, 0.0)
        return Setpoint.from_array(self.plan.u_traj[k])


def pregenerate(config: PlannerConfig, vehicle: VehicleParams, x0: np.ndarray, goal_enu_m: Vec3,
                obstacles: Sequence[ObstacleEstimate] = (), horizon: int = PREGENERATED_HORIZON,
                navigation_stage: float = 1.0) -> PregeneratedTracker:
    """Solve the whole task offline once (Table IV "pre-generated") and return its tracker.

    The detection range is lifted for the offline solve (the plan sees every obstacle from the start).
    ``offline_s`` includes building the NLP, as the thesis' "off-line computation" does.
    """
    t0 = time.perf_counter()
    cfg = pregenerated_config(config, horizon, navigation_stage)
    cfg = cfg.replace(obstacles={**cfg.obstacles.model_dump(), "detection_range_m": 1e3,
                                 "slots": max(1, len(obstacles))})
    planner = Planner(cfg, vehicle)
    plan = planner.solve(x0, goal_enu_m, obstacles)
    return PregeneratedTracker(plan=plan, dt_s=cfg.dt_s, offline_s=time.perf_counter() - t0)
