"""A height error near the end of a long task. Eq 32 weighs a radian of tilt and a m/s of climb alike (I_3), and
eq 28 divides the terminal distance by the task's length squared, so near the end of a long task a height error is
priced at almost nothing against the climb it takes to remove: on the mismatched plant a plan that had climbed
0.46 m near the goal sank back at ~6 cm/s (the slalom, seed 2: 12.97 s to the goal against 5.7-5.9 s for the
other seeds). Two remedies (ours): ``nav_height_length_m`` (1 m by default since session 19) divides the height
error by at most that length, so it is priced without making a climb cheaper; ``weights.climb_input`` (opt-in)
makes the climb cheaper."""

from __future__ import annotations

import numpy as np

from onboard import model
from onboard.planner.config import load_planner_config
from onboard.planner.planner import Planner
from onboard.planner.problem import PlannerProblem

GOAL = np.array([2.5, 0.0, 1.0])
START = np.array([-2.5, 0.0, 1.0])   # the flight for this goal began 5 m away (the slalom's length)


def test_the_climb_weight_is_w_in_unless_set(vehicle) -> None:
    base = load_planner_config()
    x = model.hover_state((0.0, 0.0, 1.0))
    thesis = PlannerProblem(base.replace(weights={"climb_input": None}), vehicle)
    P = thesis.parameters(x, GOAL, START, []).P
    assert np.all(P[thesis.layout.w_in_climb] == base.weights.inputs)
    ours = PlannerProblem(base.replace(weights={"climb_input": 0.002}), vehicle)
    P = ours.parameters(x, GOAL, START, []).P
    assert np.all(P[ours.layout.w_in_climb] == 0.002) and np.all(P[ours.layout.w_in] == base.weights.inputs)


def test_the_height_normaliser_is_the_tasks_unless_set(vehicle) -> None:
    base = load_planner_config()
    x = model.hover_state((0.0, 0.0, 1.0))
    thesis = PlannerProblem(base.replace(nav_height_length_m=None), vehicle)
    P = thesis.parameters(x, GOAL, START, []).P
    assert np.allclose(P[thesis.layout.nav_scale_z], 1 / 25) and np.allclose(P[thesis.layout.nav_scale], 1 / 25)
    ours = PlannerProblem(base.replace(nav_height_length_m=1.0), vehicle)
    P = ours.parameters(x, GOAL, START, []).P
    assert np.allclose(P[ours.layout.nav_scale_z], 1.0) and np.allclose(P[ours.layout.nav_scale], 1 / 25)
    # never weaker than the horizontal normaliser: a task shorter than the length keeps its own (floored) one
    P = ours.parameters(x, GOAL, GOAL - [0.3, 0.0, 0.0], []).P
    assert np.allclose(P[ours.layout.nav_scale_z], 1 / 0.5**2) and np.allclose(P[ours.layout.nav_scale], 1 / 0.5**2)


def _height_after(vehicle, seconds: float, nav_height_length_m: float | None = None, **weights) -> float:
    """From hover 0.45 m above the goal, on the planner's RK4 model: the quadrotor's height after ``seconds``."""
    cfg = load_planner_config().replace(nav_height_length_m=nav_height_length_m)
    cfg = cfg.replace(weights=weights) if weights else cfg
    planner = Planner(cfg, vehicle, progress=False)
    x = model.hover_state((GOAL[0], GOAL[1], GOAL[2] + 0.45))
    for _ in range(round(seconds / cfg.dt_s)):
        plan = planner.solve(x, GOAL, (), start_enu_m=START)
        x = model.step(x, plan.u0.as_array(), cfg.dt_s, "rk4", vehicle)
    return float(x[8])


def test_a_height_error_near_the_goal_is_flown_out(vehicle) -> None:
    # measured: 1.03 m after 2 s with the height normalised by 1 m, 1.07 m at climb_input 0.001; with the thesis'
    # normaliser and weight 1.33 m, and still 1.10 m after 8 s
    assert abs(_height_after(vehicle, 2.0, nav_height_length_m=1.0) - GOAL[2]) < 0.05
    assert abs(_height_after(vehicle, 2.0, climb_input=0.001) - GOAL[2]) < 0.1
    assert _height_after(vehicle, 2.0) > GOAL[2] + 0.25
