"""Planning with a cable length measured online (Planner.set_cable_length)."""

from __future__ import annotations

import numpy as np
import pytest

from onboard.model import hover_state, step
from onboard.planner import Planner
from onboard.planner.planner import PlannerInputError


def test_the_plan_hangs_and_swings_the_payload_on_the_length_it_was_given(small_config, vehicle) -> None:
    planner = Planner(small_config, vehicle)
    x0 = hover_state((0.0, 0.0, 1.2), (np.radians(15.0), np.radians(-10.0)))
    before = planner.solve(x0, (1.0, 0.0, 1.2))
    short = 0.95 * vehicle.cable_length_m
    planner.set_cable_length(short)
    assert planner.cable_length_m == short
    after = planner.solve(x0, (1.0, 0.0, 1.2))
    for plan, length in ((before, vehicle.cable_length_m), (after, short)):
        cable = plan.payload_traj - plan.x_traj[:, 6:9]
        np.testing.assert_allclose(np.linalg.norm(cable, axis=1), length, atol=1e-9)
    # its prediction is the one model's with that length: the swing of the shorter pendulum, not the old one
    truth = vehicle.replace(cable_length_m=short)
    x = x0.copy()
    for k in range(small_config.horizon):
        x = step(x, after.u_traj[k], small_config.dt_s, "rk2", truth)
    np.testing.assert_allclose(after.x_traj[-1, 9:11], x[9:11], atol=1e-6)
    assert np.max(np.abs(after.x_traj[-1, 9:11] - before.x_traj[-1, 9:11])) > 1e-3


@pytest.mark.parametrize("bad", [float("nan"), 0.0, 0.3, 2.0])
def test_a_cable_length_far_from_the_configured_one_is_refused_and_nothing_changes(small_config, vehicle,
                                                                                  bad) -> None:
    planner = Planner(small_config, vehicle)
    with pytest.raises(PlannerInputError, match="cable length"):
        planner.set_cable_length(bad)
    assert planner.cable_length_m == vehicle.cable_length_m
