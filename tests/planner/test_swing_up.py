"""The thesis' high bar (VI-A (i), configs/scenarios/agile_bar.yaml) on the planner's model: a bar that only a
swung load clears is no wall (``PlannerProblem.blocks_height``), the swing-up (onboard/planner/swing_up.py)
pumps the payload's swing sideways, and the pass is then flown without touching the bar; without the swing-up
the plan stops in front of it (the deadlock the thesis reports)."""

from __future__ import annotations

import numpy as np
import pytest

from mavp.sim.scenario import load_scenario
from onboard import model
from onboard.model.geometry import ellipsoid_axes_from_cuboid
from onboard.planner import swing_up
from onboard.planner.config import load_planner_config
from onboard.planner.planner import Planner
from onboard.planner.problem import PlannerProblem
from onboard.planner.types import ObstacleEstimate
from sim_bridge.clearance import point_box_signed_distance, segment_box_signed_distance


def _bar_scene() -> tuple[object, list[ObstacleEstimate]]:
    sc = load_scenario("agile_bar")
    bar = [ObstacleEstimate(o.name, np.array(o.position_m), np.zeros(3), np.array(o.size_m), "static")
           for o in sc.obstacles]
    return sc, bar


def _config(sc, **changes):
    base = load_planner_config()
    ws = {"min_enu_m": list(sc.workspace.min_m), "max_enu_m": list(sc.workspace.max_m)}
    return base.replace(**sc.planner).replace(workspace=ws, obstacles={"slots": 1}, **changes)


def test_a_bar_under_a_low_ceiling_is_no_wall_but_a_person_is(vehicle) -> None:
    sc, bar = _bar_scene()
    pr = PlannerProblem(_config(sc), vehicle)
    b = pr.config.obstacles.buffer_m
    top = float(ellipsoid_axes_from_cuboid(bar[0].size_m, b)[2])
    # S_o's top (1.165 m) is above z_max - l (1.03 m): at rest the payload cannot pass, swung to 60 deg it can
    assert bar[0].center_enu_m[2] + top > sc.workspace.max_m[2] - vehicle.cable_length_m
    assert not pr.blocks_height(float(bar[0].center_enu_m[2]), top)
    assert pr.blocks_height(0.9, float(ellipsoid_axes_from_cuboid([0.5, 0.5, 1.8], b)[2]))


def test_the_lateral_rate_is_the_payloads_sideways_velocity(vehicle) -> None:
    x = model.hover_state((0.0, 0.0, 1.5))
    x[model.IDX["theta_l_rad"]], x[model.IDX["phi_l_rad"]] = 0.3, -0.2
    x[model.IDX["theta_l_dot_rad_s"]], x[model.IDX["phi_l_dot_rad_s"]] = 1.1, 0.7
    dt = 1e-6
    x2 = x.copy()
    x2[9:11] += dt * x[14:16]
    p1, p2 = (np.asarray(model.payload_position(s, vehicle)).ravel() for s in (x, x2))
    v = (p2 - p1) / dt
    for n in (np.array([1.0, 0.0]), np.array([0.0, 1.0]), np.array([0.6, -0.8])):
        got = swing_up.lateral_rate(0.3, -0.2, 1.1, 0.7, vehicle.cable_length_m, n)
        assert got == pytest.approx(float(v[:2] @ n), abs=1e-5)


def test_the_pump_offsets_the_goal_against_the_sideways_swing(vehicle) -> None:
    goal, l = np.array([1.5, 0.0, 1.5]), vehicle.cable_length_m
    x = model.hover_state((-1.0, 0.0, 1.5))  # flying +x: left is +y, where theta_l swings the payload

    def with_rate(theta_dot: float) -> np.ndarray:
        s = x.copy()
        s[model.IDX["theta_l_dot_rad_s"]] = theta_dot
        return swing_up.pump_goal(goal, s, l, 0.5)

    np.testing.assert_allclose(with_rate(0.5), [1.5, -0.5, 1.5])   # the load swings left: accelerate right
    np.testing.assert_allclose(with_rate(-0.5), [1.5, 0.5, 1.5])
    np.testing.assert_allclose(with_rate(0.0), [1.5, 0.5, 1.5])    # at rest: left


def test_only_structure_the_hanging_payload_would_hit_triggers_it(vehicle) -> None:
    _, bar = _bar_scene()
    c, l = bar[0].center_enu_m, vehicle.cable_length_m
    ax = ellipsoid_axes_from_cuboid(bar[0].size_m, 0.2)
    goal = np.array([1.5, 0.0, 1.5])
    assert swing_up.blocker_over(np.array([-1.0, 0.0, 1.5]), goal, l, [c], [ax], 1.5) == 0
    assert swing_up.blocker_over(np.array([-2.0, 0.0, 1.5]), goal, l, [c], [ax], 1.5) is None  # too far ahead
    assert swing_up.blocker_over(np.array([0.5, 0.0, 1.5]), goal, l, [c], [ax], 1.5) is None   # behind
    high = np.array([1.5, 0.0, 2.2])  # the hanging payload 1.43 m up, above S_o's 1.165 m top
    assert swing_up.blocker_over(np.array([-1.0, 0.0, 2.2]), high, l, [c], [ax], 1.5) is None
    pole = ellipsoid_axes_from_cuboid(np.array([0.1, 0.1, 2.6]), 0.2)
    assert swing_up.blocker_over(np.array([-1.0, 0.0, 1.5]), goal, l, [np.array([0, 0, 1.3])], [pole], 1.5) is None


def _fly_passes(vehicle, seconds: float, **changes) -> tuple[int, float, np.ndarray]:
    """Passes over the bar (both bodies to the far side) flown on the planner's RK4 model from the scenario's
    start through its waypoints, the least metric clearance to the bar's cuboid [m], and the quadrotor's x."""
    sc, bar = _bar_scene()
    cfg = _config(sc, **changes)
    planner = Planner(cfg, vehicle, progress=False)
    x = model.hover_state(tuple(sc.start_enu_m))
    wps = [np.array(w, float) for w in sc.goal.waypoints_m]
    i, passes, side, clear, xs = 0, 0, -1.0, np.inf, []
    h = bar[0].size_m / 2
    for _ in range(round(seconds / cfg.dt_s)):
        plan = planner.solve(x, wps[i], bar)
        x = model.step(x, plan.u0.as_array(), cfg.dt_s, "rk4", vehicle)
        pq, pl = x[6:9].copy(), np.asarray(model.payload_position(x, vehicle)).ravel()
        xs.append(pq[0])
        clear = min(clear, point_box_signed_distance(pq, bar[0].center_enu_m, h) - vehicle.quad_radius_m,
                    point_box_signed_distance(pl, bar[0].center_enu_m, h) - vehicle.payload_radius_m,
                    segment_box_signed_distance(pq, pl, bar[0].center_enu_m, h)[0])
        if np.sign(pq[0]) != side and np.sign(pl[0]) != side:
            passes, side = passes + 1, -side
        if np.linalg.norm(pq - wps[i]) < sc.goal.tolerance_m and i + 1 < len(wps):
            i += 1
    return passes, float(clear), np.array(xs)


def test_the_bar_is_passed_with_the_swing_up_and_not_without(vehicle) -> None:
    passes, clear, _ = _fly_passes(vehicle, 12.0)
    assert passes >= 2          # there and back (all six: python -m tools.static_task agile_bar)
    assert clear > 0.05         # quadrotor, payload and cable never within 5 cm of the bar
    passes, clear, xs = _fly_passes(vehicle, 12.0, swing_up={"enabled": False})
    assert passes == 0 and xs.max() < -0.2 and clear > 0.0  # held in front of it, untouched
