"""The swing envelope (workspace.swing_envelope): the payload's free-swing reach, and the terminal set it makes."""

from __future__ import annotations

import numpy as np
import pytest

from onboard.model import hover_state, step
from onboard.model.kinematics import cable_vector
from onboard.planner import Planner
from onboard.planner.problem import PlannerProblem


def _reach(pr: PlannerProblem, x: np.ndarray) -> np.ndarray:
    return np.asarray(pr.swing_reach(x, pr.pv), float).ravel()


def _free_swing_excursion(x: np.ndarray, vehicle, seconds: float = 2.0) -> np.ndarray:
    """Largest |p_l - p_q| in x and y over a swing under level commands (the one model, RK4)."""
    most = np.zeros(2)
    for _ in range(int(seconds / 0.005)):
        x = step(x, np.zeros(3), 0.005, "rk4", vehicle)
        r = cable_vector(x[9], x[10], vehicle.cable_length_m)
        most = np.maximum(most, np.abs(r[:2]))
    return most


@pytest.mark.parametrize("swing_deg, axis", [((0.0, 25.0), 0), ((20.0, 0.0), 1)])
def test_from_rest_at_an_angle_the_reach_is_the_swings_excursion(small_config, vehicle, swing_deg, axis) -> None:
    pr = PlannerProblem(small_config, vehicle)
    x = hover_state((0.0, 0.0, 1.2), swing_rad=np.radians(swing_deg))
    reach = _reach(pr, x)
    seen = _free_swing_excursion(x, vehicle)
    angle = np.radians(max(swing_deg))
    assert reach[axis] == pytest.approx(vehicle.cable_length_m * np.sin(angle), rel=1e-3)
    assert reach[1 - axis] < 1e-3
    assert seen[axis] <= reach[axis] + 1e-3            # drag only takes energy out
    assert seen[axis] >= 0.97 * reach[axis]            # ... and little of it in one period


def test_a_swinging_rate_counts_and_the_reach_stays_an_upper_bound(small_config, vehicle) -> None:
    """Rate only: the amplitude takes the rate's energy as a pendulum on a fixed pivot (l / g); the level
    quadrotor is pushed back by the cable and the swing is faster, so the reach errs on the safe side."""
    pr = PlannerProblem(small_config, vehicle)
    x = hover_state((0.0, 0.0, 1.2))
    x[15] = 1.5                                        # phi_l_dot [rad/s]: a swing along x
    reach = _reach(pr, x)
    l_m, g = vehicle.cable_length_m, vehicle.gravity_m_s2
    assert reach[0] == pytest.approx(l_m * np.sin(1.5 * np.sqrt(l_m / g)), rel=1e-3)
    seen = _free_swing_excursion(x, vehicle)
    assert 0.5 * reach[0] <= seen[0] <= reach[0] + 1e-3


def test_the_plans_last_state_leaves_the_payload_room_to_swing_inside_the_wall(small_config, vehicle) -> None:
    """Flying fast at the side wall for a goal beside it: with the envelope the plan ends where the payload's
    swing stays inside the wall's plan bound (1.45 m); the thesis' constraints alone end it past that."""
    ws = small_config.workspace.model_dump()
    bound = small_config.workspace.max_enu_m[1] - small_config.workspace.tracking_margin_m
    cfg14 = small_config.replace(horizon=14)

    def worst_terminal_reach(envelope: bool) -> float:
        planner = Planner(cfg14.replace(workspace={**ws, "swing_envelope": envelope}), vehicle)
        x = hover_state((0.0, 0.6, 1.1), velocity_m_s=(0.0, 1.2, 0.0))
        worst = -np.inf
        for _ in range(40):
            res = planner.solve(x, (0.0, 1.35, 1.1))
            end = res.x_traj[-1]
            worst = max(worst, end[7] + _reach(planner.problem, end)[1])
            for _ in range(4):
                x = step(x, res.u0.as_array(), cfg14.dt_s / 4, "rk4", vehicle)
        return worst

    assert worst_terminal_reach(False) > bound + 0.05
    assert worst_terminal_reach(True) <= bound + 5e-3
