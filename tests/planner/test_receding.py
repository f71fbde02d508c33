"""The receding-horizon planner in closed loop on the model: avoidance, slack, fallbacks, budgets."""

from __future__ import annotations

import numpy as np
import pytest

from onboard.model import hover_state, payload_position, step
from onboard.model.geometry import cable_cpa, ellipsoid_axes_from_cuboid, quadric
from onboard.planner.config import PlannerConfig
from onboard.planner.metrics import clearance_m, time_to_goal
from onboard.planner.planner import Planner, PlannerInputError
from onboard.planner.types import PlanStatus

from .conftest import person


def test_a_person_walking_head_on_is_avoided_with_payload_and_cable_clear(small_config, vehicle) -> None:
    """Thesis V-A1: quad from (-2, 0, 1.1) with some swing, a person from (2, 0) at 0.5 m/s towards it."""
    cfg = small_config
    planner = Planner(cfg, vehicle)
    x = hover_state((-2.0, 0.0, 1.1), swing_rad=(np.radians(6.0), np.radians(-8.0)))
    goal = np.array([2.0, 0.0, 1.1])
    ax_o = ellipsoid_axes_from_cuboid([0.5, 0.5, 1.8], cfg.obstacles.buffer_m)
    t, pos, worst = [], [], {"quadrotor": np.inf, "payload": np.inf, "cable": np.inf}
    min_quadric = np.inf
    for k in range(200):
        walker = person("walker", 2.0 - 0.5 * k * cfg.dt_s, 0.0, vx=-0.5)
        res = planner.solve(x, goal, [walker])
        assert res.status.fresh and not res.physical_violation, (k, res.status, res.message)
        x = step(x, res.u0.as_array(), cfg.dt_s, "rk4", vehicle)
        c = walker.center_enu_m + walker.vel_enu_m_s * cfg.dt_s
        p_q, p_l = x[6:9], payload_position(x, vehicle)
        p_c, _ = cable_cpa(p_q, p_l, c, ax_o - cfg.obstacles.buffer_m)
        min_quadric = min(min_quadric, quadric(p_q, c, ax_o), quadric(p_l, c, ax_o),
                          quadric(p_c, c, ax_o - cfg.obstacles.buffer_m))
        for body, d in clearance_m(p_q, p_l, c, walker.size_m, vehicle.quad_radius_m,
                                   vehicle.payload_radius_m).items():
            worst[body] = min(worst[body], d)
        t.append((k + 1) * cfg.dt_s)
        pos.append(x[6:9].copy())
    assert min_quadric > 0.0
    assert min(worst.values()) > 0.2, worst    # metres between the person's cuboid and every body
    ttg = time_to_goal(t, np.array(pos), goal)
    assert ttg < 7.0, ttg
    lo, hi = np.array(cfg.workspace.min_enu_m), np.array(cfg.workspace.max_enu_m)
    assert np.all(np.array(pos) >= lo) and np.all(np.array(pos) <= hi)


def test_a_start_inside_an_ellipsoid_returns_a_flagged_plan_that_uses_slack(small_config, vehicle) -> None:
    planner = Planner(small_config, vehicle)
    x0 = hover_state((0.3, 0.0, 1.1))
    res = planner.solve(x0, (2.0, 0.0, 1.1), [person("in_the_way", 0.0, 0.0)])
    assert res.status.fresh, res.message
    assert res.physical_violation and res.slack_traj[0, 0] > 0.1      # x0 itself breaches S_o
    assert res.planning_violation and res.max_slack > 0.0
    assert np.all(np.isfinite(res.x_traj)) and np.all(np.isfinite(res.u_traj))
    assert res.u0.pitch_cmd_rad > 0.0   # it heads out of the ellipsoid (and on to the goal), +x
    assert res.consecutive_failures == 0


def _hard_bounds(cfg: PlannerConfig) -> PlannerConfig:
    """The state bounds kept hard (no relaxed retry), so a state far beyond them makes the QP fail."""
    return cfg.replace(solver={**cfg.solver.model_dump(), "relax_state_bounds": False})


def test_a_failed_solve_returns_the_shifted_previous_plan_and_counts_failures(small_config, vehicle) -> None:
    planner = Planner(_hard_bounds(small_config), vehicle)
    x0 = hover_state((0.0, 0.0, 1.1))
    first = planner.solve(x0, (1.0, 0.0, 1.1))
    assert first.status is PlanStatus.ITERATE
    wild = x0.copy()
    wild[14] = 3 * small_config.limits.swing_rate_max_rad_s  # beyond the hard state bound: infeasible QP
    second = planner.solve(wild, (1.0, 0.0, 1.1))
    assert second.status is PlanStatus.FALLBACK and second.consecutive_failures == 1
    np.testing.assert_allclose(second.u_traj[:-1], first.u_traj[1:])     # time-shifted previous plan
    assert second.physical_violation                                     # x0 breaches a state bound
    third = planner.solve(wild, (1.0, 0.0, 1.1))
    assert third.status is PlanStatus.FALLBACK and third.consecutive_failures == 2
    recovered = planner.solve(x0, (1.0, 0.0, 1.1))
    assert recovered.status.fresh and recovered.consecutive_failures == 0


def test_a_first_solve_that_fails_returns_a_hold_plan_not_an_exception(small_config, vehicle) -> None:
    wild = hover_state((0.0, 0.0, 1.1))
    wild[14] = 30.0
    res = Planner(_hard_bounds(small_config), vehicle).solve(wild, (1.0, 0.0, 1.1))
    assert res.status is PlanStatus.NO_PLAN and res.consecutive_failures == 1
    np.testing.assert_array_equal(res.u_traj, 0.0)


def test_ipopt_honours_a_time_budget_and_returns_a_flagged_dynamically_exact_plan(small_config,
                                                                                  vehicle) -> None:
    cfg = small_config.replace(solver={**small_config.solver.model_dump(), "method": "ipopt"})
    planner = Planner(cfg, vehicle)
    res = planner.solve(hover_state((-1.0, 0.3, 1.1)), (2.0, 0.0, 1.1), [person("p", 0.5, 0.0)],
                        t_budget_s=1e-3)
    assert res.status is PlanStatus.TIME_BUDGET and res.iterations <= 3
    for k in range(cfg.horizon):
        np.testing.assert_allclose(res.x_traj[k + 1], step(res.x_traj[k], res.u_traj[k], cfg.dt_s, "rk2",
                                                           vehicle), atol=1e-9)


def test_real_time_iterations_in_closed_loop_stay_close_to_the_converged_reference(small_config,
                                                                                 vehicle) -> None:
    """Each RTI solve warm-starts from the shifted previous one; along the closed loop its plans cost
    about what IPOPT's fully converged plans from the same states cost. (One SQP step per period does
    leave linearisation error: a plan may need millimetres of slack at its end, which the 1e4 slack
    price makes visible in the cost, so the median gap is judged.)"""
    rti = Planner(small_config, vehicle)
    ref = Planner(small_config.replace(solver={**small_config.solver.model_dump(), "method": "ipopt"}),
                  vehicle)
    x = hover_state((-1.5, 0.2, 1.1))
    goal, obs = (1.5, 0.0, 1.1), [person("p", 0.3, -0.2)]
    gaps, slack = [], []
    for k in range(40):
        res = rti.solve(x, goal, obs)
        slack.append(res.max_slack)
        if k >= 5 and k % 5 == 0:
            ref.reset()
            best = ref.solve(x, goal, obs, start_enu_m=(-1.5, 0.2, 1.1))
            assert best.status is PlanStatus.CONVERGED
            gaps.append((res.cost - best.cost) / best.cost)
        x = step(x, res.u0.as_array(), small_config.dt_s, "rk2", vehicle)
    assert np.median(gaps) < 0.02 and min(gaps) > -1e-3, gaps
    assert max(slack) < 5e-3


def test_malformed_inputs_are_refused_by_name(small_config, vehicle) -> None:
    planner = Planner(small_config, vehicle)
    with pytest.raises(PlannerInputError, match="state x0"):
        planner.solve(np.zeros(15), (1.0, 0.0, 1.0))
    with pytest.raises(PlannerInputError, match="goal"):
        planner.solve(np.zeros(16), (np.nan, 0.0, 1.0))
