"""Table IV baselines, assistive steering (eq 30) and the compiled build agreeing with the interpreted one."""

from __future__ import annotations

import numpy as np

from onboard.model import hover_state, step
from onboard.planner.baselines import minimal_swing_config, pregenerate
from onboard.planner.metrics import time_to_goal
from onboard.planner.planner import Planner
from onboard.planner.steering import steering_direction

from .conftest import person


def test_steering_picks_the_free_direction_closest_to_the_goal() -> None:
    p_q, goal = np.array([-2.0, 0.0, 1.1]), np.array([2.0, 0.0, 1.1])
    ahead = [np.array([0.0, 0.0, 0.9])], [np.array([1.4, 1.4, 2.5])]
    e = steering_direction(p_q, goal, *ahead, n_directions=8, range_m=3.5)
    assert e is not None and abs(abs(np.degrees(np.arctan2(e[1], e[0]))) - 45.0) < 1e-9
    free = steering_direction(p_q, goal, [], [], n_directions=8, range_m=3.5)
    assert free is not None and np.allclose(free, np.array([1.0, 0.0]), atol=1e-12)
    walled = steering_direction(p_q, goal, [p_q], [np.array([5.0, 5.0, 5.0])], 8, 3.5)
    assert walled is None  # inside an obstacle every direction is blocked: steering switches off


def test_steering_on_turns_the_plan_off_the_obstacle_axis_early(small_config, vehicle) -> None:
    x0 = hover_state((-2.0, 0.0, 1.1))
    walker = [person("walker", 0.8, 0.0, vx=-0.5)]
    steer = small_config.replace(steering={**small_config.steering.model_dump(), "enabled": True})
    plain = Planner(small_config, vehicle).solve(x0, (2.0, 0.0, 1.1), walker)
    turned = Planner(steer, vehicle).solve(x0, (2.0, 0.0, 1.1), walker)
    assert abs(turned.u_traj[:, 1]).max() > abs(plain.u_traj[:, 1]).max() + 0.01  # it rolls aside


def test_minimal_swing_keeps_the_payload_calmer_but_arrives_later(small_config, vehicle) -> None:
    def fly(cfg):
        planner, x = Planner(cfg, vehicle), hover_state((-1.5, 0.0, 1.1))
        swing, t, pos = 0.0, [], []
        for k in range(120):
            x = step(x, planner.solve(x, (1.5, 0.0, 1.1)).u0.as_array(), cfg.dt_s, "rk2", vehicle)
            swing = max(swing, float(np.max(np.abs(x[9:11]))))
            t.append((k + 1) * cfg.dt_s)
            pos.append(x[6:9].copy())
        return swing, time_to_goal(t, np.array(pos), (1.5, 0.0, 1.1))
    swing_default, ttg_default = fly(small_config)
    swing_min, ttg_min = fly(minimal_swing_config(small_config))
    assert swing_min < 0.6 * swing_default
    assert ttg_min > ttg_default


def test_a_pregenerated_plan_replayed_reaches_the_goal_around_a_static_obstacle(small_config, vehicle) -> None:
    x = hover_state((-2.0, 0.0, 1.1))
    box = person("box", 0.0, 0.05)
    tracker = pregenerate(small_config, vehicle, x, (2.0, 0.0, 1.1), [box], horizon=100)
    assert tracker.plan.status.fresh and tracker.plan.max_slack < 1e-5
    t, pos = [], []
    for k in range(100):
        x = step(x, tracker.setpoint(k * tracker.dt_s).as_array(), tracker.dt_s, "rk2", vehicle)
        t.append((k + 1) * tracker.dt_s)
        pos.append(x[6:9].copy())
        assert np.linalg.norm(x[6:8] - box.center_enu_m[:2]) > 0.5   # went round, not through
    assert time_to_goal(t, np.array(pos), (2.0, 0.0, 1.1)) < 4.0
    assert tracker.offline_s > 0


def test_the_compiled_linearisation_gives_the_interpreted_plan(small_config, vehicle) -> None:
    x0, goal, obs = hover_state((-0.8, 0.3, 1.1)), (2.0, 0.0, 1.1), [person("p", 0.5, 0.0)]
    interp = small_config.replace(solver={**small_config.solver.model_dump(), "compile": False})
    compiled = small_config.replace(solver={**small_config.solver.model_dump(), "compile": True})
    a = Planner(interp, vehicle).solve(x0, goal, obs)
    b = Planner(compiled, vehicle).solve(x0, goal, obs)
    np.testing.assert_allclose(b.u_traj, a.u_traj, atol=1e-9)
    assert b.cost == a.cost or abs(b.cost - a.cost) < 1e-9 * max(1.0, abs(a.cost))
