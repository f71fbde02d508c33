"""The direct HPIPM QP, the refining iteration and the workspace body margin."""

from __future__ import annotations

import numpy as np

from onboard.model import hover_state, step
from onboard.model.layout import VEL
from onboard.planner import Planner
from onboard.planner.base import Iterate
from onboard.planner.config import PlannerConfig

from .conftest import person


def _with(cfg: PlannerConfig, **solver: object) -> PlannerConfig:
    return cfg.replace(solver={**cfg.solver.model_dump(), **solver})


def test_the_direct_hpipm_qp_and_casadis_conic_interface_take_the_same_step(small_config, vehicle) -> None:
    # one person in two slots: the direct QP drops the empty slot's rows, casadi's keeps them (a_j = 0); every
    # other row is kept here (no row screening), as in casadi's: screening has its own tests below
    # both QPs solved to 1e-11: at 1e-9 the walking person's widening S_o leaves 1e-5 of solver tolerance in u
    direct = Planner(_with(small_config, qp_backend="hpipm", qp_mode="robust", qp_tolerance=1e-11,
                           qp_row_screen=None), vehicle)
    conic = Planner(_with(small_config, qp_backend="casadi", qp_mode="robust", qp_tolerance=1e-11), vehicle)
    x = hover_state((-1.5, 0.1, 1.1), swing_rad=(0.08, -0.05))
    people = [person("p", 0.3, 0.0, vx=-0.5)]
    for _ in range(3):  # a few receding steps, so the warm start is a shifted plan, not zeros
        a = direct.solve(x, (2.0, 0.0, 1.1), people)
        b = conic.solve(x, (2.0, 0.0, 1.1), people)
        assert a.status.fresh and b.status.fresh
        np.testing.assert_allclose(a.u_traj, b.u_traj, atol=1e-5)
        assert abs(a.cost - b.cost) <= 1e-6 * b.cost
        x = step(x, a.u0.as_array(), small_config.dt_s, "rk4", vehicle)



def test_row_screening_takes_the_full_qps_step(small_config, vehicle) -> None:
    # rows far from their bounds are left out of the QP and checked afterwards: the same step as with every row
    screened = Planner(_with(small_config, qp_mode="robust", qp_tolerance=1e-9), vehicle)
    full = Planner(_with(small_config, qp_mode="robust", qp_tolerance=1e-9, qp_row_screen=None), vehicle)
    assert screened.config.solver.qp_row_screen is not None  # the default screens
    x = hover_state((-1.0, 0.1, 1.1), swing_rad=(0.08, -0.05))
    people = [person("p", 0.0, 0.0, vx=-0.5)]
    left_out = 0
    for _ in range(6):
        a = screened.solve(x, (2.0, 0.0, 1.1), people)
        b = full.solve(x, (2.0, 0.0, 1.1), people)
        assert a.status.fresh and b.status.fresh
        np.testing.assert_allclose(a.u_traj, b.u_traj, atol=1e-5)
        assert abs(a.cost - b.cost) <= 1e-6 * b.cost
        _, used, present = screened.method.last_qp_rows  # type: ignore[attr-defined]
        left_out += present - used
        x = step(x, b.u0.as_array(), small_config.dt_s, "rk4", vehicle)
    assert left_out > 0


def test_a_row_the_screened_step_breaks_is_put_back(small_config, vehicle) -> None:
    # 0.4 m from the plan's bound at x = 2.9 (3 m less the tracking margin), goal beyond it: with a 5 cm screen
    # the wall row is left out, the cold-start step crosses it, and the check puts it back: the full QP's step
    bound = small_config.workspace.max_enu_m[0] - small_config.workspace.tracking_margin_m
    x0 = hover_state((bound - 0.4, 0.0, 1.1))
    out = {}
    for screen in (0.05, None):
        planner = Planner(_with(small_config, qp_mode="robust", qp_tolerance=1e-9, qp_row_screen=screen), vehicle)
        pr = planner.problem
        P = pr.parameters(x0, np.array([6.0, 0.0, 1.1]), x0[6:9], []).P
        U = np.zeros((3, pr.N))
        guess = Iterate(X=planner._assess(x0, U, None, None).X, U=U, S=np.zeros((3, pr.N + 1)))
        out[screen] = planner.method.solve(x0, P, guess, None)
        assert out[screen].ok
        first, used, present = planner.method.last_qp_rows  # type: ignore[attr-defined]
        if screen is not None:
            assert first < used < present  # screened out, then put back
    np.testing.assert_allclose(out[0.05].iterate.U, out[None].iterate.U, atol=1e-5)
    assert np.max(out[0.05].iterate.X[6]) <= bound + 1e-6


def _fly_head_on(planner: Planner, steps: int) -> np.ndarray:
    x = hover_state((-2.0, 0.0, 1.1), swing_rad=(0.1, 0.05))
    px, slack = 1.5, []
    for _ in range(steps):
        res = planner.solve(x, (2.0, 0.0, 1.1), [person("p", px, 0.05, vx=-0.5)])
        slack.append(res.max_slack)
        for _ in range(4):
            x = step(x, res.u0.as_array(), planner.config.dt_s / 4, "rk4", planner.vehicle)
        px -= 0.5 * planner.config.dt_s
    return np.array(slack)


def test_a_refining_iteration_removes_the_slack_one_real_time_iteration_leaves(small_config, vehicle) -> None:
    # the refuge would keep it far off: no slack to remove; the scene was measured with 5 cm tracking margin (at
    # the default 10 cm the narrower room leaves the envelope's residue at 1.07 cm, 15 plans, against 0.78 cm, 12)
    close = small_config.replace(refuge={"enabled": False},
                                 workspace={**small_config.workspace.model_dump(), "tracking_margin_m": 0.05})
    thesis = close.replace(workspace={**close.workspace.model_dump(), "swing_envelope": False})
    rti = _fly_head_on(Planner(_with(thesis, refine_iterations=0), vehicle), 50)
    refined = _fly_head_on(Planner(_with(thesis, refine_iterations=1), vehicle), 50)
    assert np.sum(rti > 1e-4) >= 3          # one Gauss-Newton step leaves millimetres on the payload's bound
    assert np.sum(refined > 1e-4) < np.sum(rti > 1e-4)
    assert refined.max() < 0.1 * rti.max()
    # the swing envelope's rows (sqrt and sin of the swing) are more curved: one refining iteration does not
    # remove their linearisation residue (converged IPOPT needs no slack on this flight), it stays millimetres
    enveloped = _fly_head_on(Planner(_with(close, refine_iterations=1), vehicle), 50)
    assert 1e-4 < enveloped.max() < 0.01


def _climb_to_the_ceiling(cfg: PlannerConfig, vehicle) -> float:
    planner = Planner(cfg, vehicle)
    x = hover_state((-1.0, 0.0, 2.0), swing_rad=(0.15, 0.1))
    z_max = x[8]
    for _ in range(60):  # the goal lies above the ceiling: the plan presses against it
        res = planner.solve(x, (1.5, 0.3, 2.9))
        for _ in range(4):
            x = step(x, res.u0.as_array(), cfg.dt_s / 4, "rk4", vehicle)
        z_max = max(z_max, x[8])
    return float(z_max)


def test_the_workspace_margins_keep_a_plan_pressed_against_the_ceiling_below_it(small_config, vehicle) -> None:
    ceiling = small_config.workspace.max_enu_m[2]
    ws = small_config.workspace.model_dump()

    def z_max(body: bool, tracking: float) -> float:
        cfg = small_config.replace(workspace={**ws, "body_margin": body, "tracking_margin_m": tracking})
        return _climb_to_the_ceiling(cfg, vehicle)

    assert abs(z_max(False, 0.0) - ceiling) < 0.01      # the thesis' bound on the centre: it rides the ceiling
    assert z_max(False, 0.05) <= ceiling - 0.05 + 2e-3   # the tracking margin leaves 5 cm for tracking error
    assert z_max(True, 0.0) + vehicle.quad_radius_m <= ceiling + 2e-3   # the body margin: the body stays in


def _squeezed_between_a_person_and_the_wall(cfg: PlannerConfig, vehicle, wall_slack: float) -> np.ndarray:
    """Summed slacks [s_c, s_q, s_l] of the plan of a vehicle at 2 m/s along the wall y = -1.5, 0.6 m short of
    a person who stands 1 m off the wall: it can neither stop (0.77 m at 15 deg tilt) nor pass on either side
    within both the person's S_o and the payload's wall bound, so the plan must give up one of them."""
    c = cfg.replace(refuge={"enabled": False},
                    weights={**cfg.weights.model_dump(), "wall_slack": wall_slack})
    planner = Planner(c, vehicle)
    x = hover_state((0.0, -1.2, 1.1))
    x[VEL] = (2.0, 0.0, 0.0)
    for _ in range(3):
        res = planner.solve(x, (2.5, -1.2, 1.1), [person("p", 0.6, -1.0)])
    assert res.status.fresh
    return np.asarray(res.slack_traj)[1:].sum(axis=0)


def test_a_plan_that_cannot_keep_both_gives_up_the_persons_buffer_before_the_wall(small_config, vehicle) -> None:
    one_price = _squeezed_between_a_person_and_the_wall(small_config, vehicle, 1.0)     # the thesis
    wall_dear = _squeezed_between_a_person_and_the_wall(small_config, vehicle, 10.0)
    assert one_price[2] > 5e-3                    # priced alike, the plan needs 8.5 mm of payload wall slack (summed)
    assert wall_dear[1] < 1e-6 and wall_dear[2] < 1e-6   # walls dear: none past a wall bound ...
    assert wall_dear[0] > one_price[0]                   # ... and a little deeper into the person's buffer
