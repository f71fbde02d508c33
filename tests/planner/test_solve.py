"""One solve of the NMPC problem (article III): feasibility, agreement of two methods, symmetry."""

from __future__ import annotations

import numpy as np
import pytest

from onboard.model import hover_state, step
from onboard.model.geometry import cable_cpa, ellipsoid_axes_from_cuboid, quadric
from onboard.planner.config import PlannerConfig
from onboard.planner.planner import Planner
from onboard.planner.types import PlanStatus

from .conftest import PERSON_SIZE_M, person

X0 = hover_state((-0.8, 0.3, 1.1))
GOAL = (2.0, 0.0, 1.1)
PERSON = person("p", 0.5, 0.0)   # inside the potential field's reach: the field shapes the plan


def _converged(cfg: PlannerConfig, method: str) -> PlannerConfig:
    return cfg.replace(solver={**cfg.solver.model_dump(), "method": method, "max_iterations": 200})


def _assert_feasible(res, cfg: PlannerConfig, vehicle, obstacle) -> None:
    lim = cfg.limits
    tilt = np.radians(lim.tilt_max_deg)
    u = res.u_traj
    assert np.all(np.abs(u[:, :2]) <= tilt + 1e-9) and np.all(np.abs(u[:, 2]) <= lim.climb_rate_max_m_s + 1e-9)
    # x_traj obeys the planner's RK2 model exactly (it is the rollout of u_traj) ...
    for k in range(cfg.horizon):
        np.testing.assert_allclose(res.x_traj[k + 1], step(res.x_traj[k], u[k], cfg.dt_s, "rk2", vehicle),
                                   atol=1e-9)
    # ... and so does the solver's own (multiple-shooting) iterate, to tolerance
    assert res.max_defect < 1e-6
    ax_o = ellipsoid_axes_from_cuboid(obstacle.size_m, cfg.obstacles.buffer_m)
    ax_c = ellipsoid_axes_from_cuboid(obstacle.size_m, cfg.obstacles.cable_buffer_m)
    lo, hi = np.array(cfg.workspace.min_enu_m), np.array(cfg.workspace.max_enu_m)
    for k in range(1, cfg.horizon + 1):
        c = obstacle.center_enu_m + obstacle.vel_enu_m_s * k * cfg.dt_s
        p_q, p_l = res.x_traj[k, 6:9], res.payload_traj[k]
        p_c, _ = cable_cpa(p_q, p_l, c, ax_c)
        assert quadric(p_q, c, ax_o) > -1e-6 and quadric(p_l, c, ax_o) > -1e-6
        assert quadric(p_c, c, ax_c) > -1e-6
        assert np.all(p_q >= lo - 1e-6) and np.all(p_q <= hi + 1e-6)
        assert np.all(p_l >= lo - 1e-6) and np.all(p_l <= hi + 1e-6)
    assert res.max_slack < 1e-5 and not res.planning_violation


@pytest.mark.parametrize("method", ["ipopt", "rti"])
def test_a_converged_plan_satisfies_the_dynamics_and_every_constraint(small_config, vehicle, method) -> None:
    cfg = _converged(small_config, method)
    res = Planner(cfg, vehicle).solve(X0, GOAL, [PERSON])
    assert res.status is PlanStatus.CONVERGED, res.message
    _assert_feasible(res, cfg, vehicle, PERSON)
    assert res.obstacles_used == ("p",)
    assert res.x_traj.shape == (cfg.horizon + 1, 16) and res.u_traj.shape == (cfg.horizon, 3)


@pytest.mark.parametrize("planar", [False, True])
def test_gauss_newton_sqp_and_ipopt_agree_on_cost_and_first_input(small_config, vehicle, planar: bool) -> None:
    cfg = small_config.replace(obstacles={**small_config.obstacles.model_dump(), "planar_field": planar})
    a = Planner(_converged(cfg, "ipopt"), vehicle).solve(X0, GOAL, [PERSON])
    b = Planner(_converged(cfg, "rti"), vehicle).solve(X0, GOAL, [PERSON])
    assert a.status is PlanStatus.CONVERGED and b.status is PlanStatus.CONVERGED
    pf_free = Planner(_converged(cfg, "rti"), vehicle).solve(X0, GOAL, [])
    assert a.cost > pf_free.cost + 1e-3  # the potential field is really in play
    assert b.cost == pytest.approx(a.cost, rel=1e-5)
    np.testing.assert_allclose(b.u0.as_array(), a.u0.as_array(), atol=1e-4)
    np.testing.assert_allclose(b.x_traj[:, 6:9], a.x_traj[:, 6:9], atol=1e-3)  # positions [m]
    # the whole state; the planar field leaves the height nearly free (no vertical pull but the inputs'),
    # so there the two solvers' stopping points differ more along that flat valley (1.06e-3 in an
    # input-model state of 0.33 at equal cost to 3e-7)
    np.testing.assert_allclose(b.x_traj, a.x_traj, atol=2e-3 if planar else 1e-3)


def test_with_no_obstacle_the_path_to_a_goal_straight_ahead_is_straight_and_symmetric(small_config,
                                                                                      vehicle) -> None:
    cfg = _converged(small_config, "rti")
    fwd = Planner(cfg, vehicle).solve(hover_state((-1.0, 0.0, 1.2)), (1.0, 0.0, 1.2), [])
    back = Planner(cfg, vehicle).solve(hover_state((1.0, 0.0, 1.2)), (-1.0, 0.0, 1.2), [])
    assert fwd.status is PlanStatus.CONVERGED and back.status is PlanStatus.CONVERGED
    x = fwd.x_traj
    assert np.max(np.abs(x[:, 7])) < 1e-9 and np.max(np.abs(fwd.u_traj[:, 1])) < 1e-9   # no y, no roll
    assert np.max(np.abs(x[:, 8] - 1.2)) < 2e-3                                          # level
    # heads to the goal (the pitch model's right-half-plane zero gives a 0.06 mm initial dip back)
    assert np.all(np.diff(x[:, 6]) > -1e-4) and x[-1, 6] > -0.6
    np.testing.assert_allclose(back.x_traj[:, 6], -x[:, 6], atol=1e-7)                    # mirror image
    np.testing.assert_allclose(back.u_traj[:, 0], -fwd.u_traj[:, 0], atol=1e-7)
    np.testing.assert_allclose(back.u_traj[:, 2], fwd.u_traj[:, 2], atol=1e-7)


def test_an_obstacle_beyond_the_detection_range_changes_nothing(small_config, vehicle) -> None:
    cfg = _converged(small_config, "rti")
    x0 = hover_state((-2.0, 0.0, 1.1))
    far = person("far", -2.0 + 3.51, 0.0, vx=-0.5)  # 3.51 m ahead, walking towards the vehicle
    near = person("near", -2.0 + 2.0, 0.1, vx=-0.5)
    base = Planner(cfg, vehicle).solve(x0, GOAL, [])
    with_far = Planner(cfg, vehicle).solve(x0, GOAL, [far])
    with_near = Planner(cfg, vehicle).solve(x0, GOAL, [near])
    assert with_far.obstacles_used == () and with_near.obstacles_used == ("near",)
    np.testing.assert_array_equal(with_far.u_traj, base.u_traj)
    np.testing.assert_array_equal(with_far.x_traj, base.x_traj)
    assert with_far.cost == base.cost
    assert np.max(np.abs(with_near.x_traj - base.x_traj)) > 1e-3  # one in range does change the plan


def test_more_obstacles_in_range_than_slots_keep_the_nearest(small_config, vehicle) -> None:
    x0 = hover_state((0.0, 0.0, 1.1))
    obs = [person("a", 2.0, 0.0), person("b", 1.0, 1.0), person("c", -1.5, -0.5)]
    res = Planner(small_config, vehicle).solve(x0, GOAL, obs)
    assert set(res.obstacles_used) == {"b", "c"} and res.obstacles_dropped == ("a",)
    assert PERSON_SIZE_M.shape == (3,)
