"""Offset-free MPC: an external force the estimator measured enters the planner's model.

Without it a steady force (wind, an unmodelled payload mass) holds the vehicle off the goal, because the
planner believes a level vehicle stays put; with it the plan tilts against the force and the offset goes.
"""

from __future__ import annotations

import numpy as np
import pytest

from onboard import model
from onboard.planner.planner import Planner, PlannerInputError

GOAL = np.array([0.5, 0.0, 1.0])
FORCE_N = np.array([-0.12, 0.08, 0.0])   # ~0.4 m/s of wind on the 0.28 N s/m drag, from the north-west


def _hold(cfg, vehicle, told: bool, seconds: float = 5.0) -> np.ndarray:
    """Fly to GOAL on the model (RK4) under FORCE_N; the planner is told the force or not."""
    planner = Planner(cfg, vehicle, progress=False)
    x = model.hover_state((0.0, 0.0, 1.0))
    w = np.concatenate([FORCE_N, np.zeros(3)])
    for _ in range(round(seconds / cfg.dt_s)):
        plan = planner.solve(x, GOAL, (), disturbance_n=FORCE_N if told else None)
        for _ in range(5):
            x = model.step(x, plan.u0.as_array(), cfg.dt_s / 5, "rk4", vehicle, disturbance=w)
    return x[6:9]


def test_a_steady_force_leaves_an_offset_unless_the_model_carries_it(small_config, vehicle) -> None:
    off_told = float(np.linalg.norm(_hold(small_config, vehicle, told=True) - GOAL))
    off_blind = float(np.linalg.norm(_hold(small_config, vehicle, told=False) - GOAL))
    assert off_told < 0.03
    assert off_blind > 3 * off_told and off_blind > 0.05


def test_the_force_is_clipped_and_malformed_forces_are_refused(small_config, vehicle) -> None:
    planner = Planner(small_config, vehicle, progress=False)
    pr = planner.problem
    sp = pr.parameters(model.hover_state(), GOAL, (0, 0, 1), (), disturbance_n=[5.0, -5.0, 0.1])
    lim = small_config.limits.disturbance_max_n
    np.testing.assert_allclose(sp.P[pr.layout.disturbance, 0], [lim, -lim, 0.1])
    with pytest.raises(PlannerInputError, match="disturbance_n"):
        planner.solve(model.hover_state(), GOAL, (), disturbance_n=[np.nan, 0.0, 0.0])
    with pytest.raises(PlannerInputError, match="disturbance_n"):
        planner.solve(model.hover_state(), GOAL, (), disturbance_n=[0.1, 0.0])
