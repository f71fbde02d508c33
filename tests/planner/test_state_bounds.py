"""A measured state beyond the planner's state bounds (eq 35) must not make the problem infeasible."""

from __future__ import annotations

import numpy as np
import pytest

from onboard import model
from onboard.planner.planner import Planner
from onboard.planner.types import PlanStatus


@pytest.mark.parametrize("method", ["rti", "ipopt"])
def test_a_swing_beyond_its_bound_still_gets_a_fresh_plan_that_brings_it_back(small_config, vehicle,
                                                                             method: str) -> None:
    bound = np.radians(small_config.limits.swing_angle_max_deg)
    # swinging outwards past the bound: the first stages cannot be inside it
    x0 = model.hover_state((0.0, 0.0, 1.3), swing_rad=(0.0, bound + 0.05))
    x0[model.STATE_NAMES.index("phi_l_dot_rad_s")] = 1.0
    planner = Planner(small_config, vehicle, method=method, progress=False)
    plan = planner.solve(x0, (1.0, 0.0, 1.3))
    assert plan.status.fresh and plan.status is not PlanStatus.NO_PLAN, plan.message
    assert plan.physical_violation  # x_0 itself breaches the bound, and the plan says so
    assert planner.consecutive_failures == 0
    swing = np.abs(plan.x_traj[:, model.STATE_NAMES.index("phi_l_rad")])
    assert swing[-1] <= bound + 1e-6  # back inside (to solver tolerance) by the end of the horizon
