"""Table IV baselines, assistive steering (eq 30) and the compiled build agreeing with the interpreted one."""

from __future__ import annotations

import numpy as np
import pytest

from onboard.model import hover_state, step
from onboard.planner.baselines import minimal_swing_config, nmpc_flight, pregenerate
from onboard.planner.metrics import time_to_goal
from onboard.planner.planner import Planner, PlannerInputError
from onboard.planner.steering import steering_direction
from onboard.planner.types import ObstacleEstimate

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


def _ttg(X: np.ndarray, goal, dt: float) -> float | None:
    return time_to_goal(np.arange(1, X.shape[0]) * dt, X[1:, 6:9], goal)


BOX_TASK = (hover_state((-1.5, 0.0, 1.0)), (1.5, 0.0, 1.0), person("box", 0.0, 0.05))


@pytest.fixture(scope="module")
def box_tracker(small_config, vehicle):
    x0, goal, box = BOX_TASK
    return pregenerate(small_config, vehicle, x0, goal, [box], horizon=100)


def test_the_pregenerated_plan_arrives_before_the_nmpc_it_was_seeded_with(small_config, vehicle,
                                                                          box_tracker) -> None:
    """Table IV's order: the whole-task plan (seeded with the NMPC's own flight) beats the NMPC."""
    x0, goal, box = BOX_TASK
    X_nmpc, _ = nmpc_flight(small_config, vehicle, x0, goal, [box], 100)
    tracker = box_tracker
    assert tracker.plan.status.fresh and tracker.plan.max_slack < 1e-5
    t_nmpc, t_pre = _ttg(X_nmpc, goal, small_config.dt_s), _ttg(tracker.plan.x_traj, goal, small_config.dt_s)
    assert t_nmpc is not None and t_pre is not None and t_pre < t_nmpc - 0.1


def test_the_pregenerated_plan_goes_through_a_gate_to_the_goal_not_to_the_gap(small_config, vehicle) -> None:
    """A gate (pole + panel, the slalom's): the receding-horizon deadlock breaker would aim the plan at the
    gap; the offline solve must aim at the goal."""
    x0, goal = hover_state((-1.5, 0.0, 1.0)), (1.5, 0.0, 1.0)
    gate = [ObstacleEstimate("pole", np.array([0.0, -0.15, 1.3]), np.zeros(3), np.array([0.1, 0.1, 2.6]), "static"),
            ObstacleEstimate("panel", np.array([0.0, 1.0, 1.3]), np.zeros(3), np.array([0.1, 1.0, 2.6]), "static")]
    tracker = pregenerate(small_config, vehicle, x0, goal, gate, horizon=100)
    X = tracker.plan.x_traj
    assert tracker.plan.status.fresh and tracker.plan.max_slack < 1e-5
    assert np.linalg.norm(X[-1, 6:9] - np.asarray(goal)) < 0.1
    assert X[np.argmin(np.abs(X[:, 6])), 7] < -0.3  # crossed x = 0 through the gap, below the pole


def test_tracking_the_pregenerated_plan_corrects_the_drift_of_replaying_it(vehicle, box_tracker) -> None:
    """On a plant the plan was not made for (payload +20 %, cable +5 %, quadrotor +10 %), replaying the
    inputs drifts off the plan; the LQR tracker follows it and reaches the goal."""
    x0, goal, _ = BOX_TASK
    tracker = box_tracker
    wrong = vehicle.replace(mass_payload_kg=vehicle.mass_payload_kg * 1.2, cable_length_m=vehicle.cable_length_m * 1.05,
                            mass_quad_kg=vehicle.mass_quad_kg * 1.1)
    dt = tracker.dt_s

    def fly(track: bool) -> tuple[float, np.ndarray]:
        x, pos, worst = x0.copy(), [], 0.0
        for k in range(140):
            u = tracker.setpoint(k * dt, x if track else None).as_array()
            x = step(x, u, dt, "rk2", wrong)
            pos.append(x[6:9].copy())
            ref = tracker.plan.x_traj[min(k + 1, tracker.plan.x_traj.shape[0] - 1), 6:9]
            worst = max(worst, float(np.linalg.norm(x[6:9] - ref)))
        return worst, np.array(pos)

    drift_replay, _ = fly(False)
    drift_track, pos = fly(True)
    assert drift_track < 0.5 * drift_replay
    assert time_to_goal(np.arange(1, 141) * dt, pos, goal) is not None
    assert np.all(np.abs(tracker.setpoint(0.3, x0 + 1.0).as_array()) <= tracker.u_ub + 1e-12)  # clipped


def test_a_warm_start_of_the_wrong_shape_is_refused(small_config, vehicle) -> None:
    planner = Planner(small_config, vehicle)
    N = planner.problem.N
    with pytest.raises(PlannerInputError, match="warm start"):
        planner.seed_trajectory(np.zeros((N, 16)), np.zeros((N, 3)))
    with pytest.raises(PlannerInputError, match="warm start"):
        planner.seed_trajectory(np.full((N + 1, 16), np.nan), np.zeros((N, 3)))


def test_eq28s_normaliser_reads_p_start_as_the_flights_start_or_the_horizons(small_config, vehicle) -> None:
    x = hover_state((0.5, 0.0, 1.1))
    goal, start = (1.5, 0.0, 1.1), (-1.5, 0.0, 1.1)
    pr = Planner(small_config, vehicle).problem
    assert pr.parameters(x, goal, start, []).P[pr.layout.nav_scale, 0] == pytest.approx(1 / 3.0**2)
    hz = Planner(small_config.replace(nav_scale_from="horizon"), vehicle).problem
    assert hz.parameters(x, goal, start, []).P[hz.layout.nav_scale, 0] == pytest.approx(1 / 1.0**2)


def test_the_minimal_swing_baseline_settles_only_with_p_start_at_the_horizon(small_config, vehicle) -> None:
    """Table IV's simple task (configs/scenarios/simple_task.yaml). w_swing = 1 makes every acceleration dear:
    with eq 28 normalised by the flight's 3 m, the terminal pull near the goal is too weak to brake after the
    turn round the pole, and the plan circles the goal; normalised by the distance left it settles (Table IV's
    minimal-swing row, configs/campaigns/table4.yaml)."""
    pole = ObstacleEstimate("pole", np.array([0.0, 0.0, 1.3]), np.zeros(3), np.array([0.1, 0.1, 2.6]), "static")
    goal = (1.5, 0.0, 1.0)

    def fly(cfg):
        planner, x = Planner(cfg, vehicle), hover_state((-1.5, 0.0, 1.0))
        t, pos = [], []
        for k in range(400):  # 20 s
            x = step(x, planner.solve(x, goal, [pole]).u0.as_array(), cfg.dt_s, "rk4", vehicle)
            t.append((k + 1) * cfg.dt_s)
            pos.append(x[6:9].copy())
        return time_to_goal(t, np.array(pos), goal)
    literal = fly(minimal_swing_config(small_config))
    horizon = fly(minimal_swing_config(small_config.replace(nav_scale_from="horizon")))
    nmpc = fly(small_config)
    assert literal == float("inf")
    assert nmpc < horizon < 10.0
