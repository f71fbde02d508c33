"""Does a pass over the agile high bar exist at all? Converged IPOPT over a long horizon, from a hover in front
of the bar (configs/scenarios/agile_bar.yaml's bar and 1.8 m ceiling), warm-started from a constructed swing
(the quadrotor rises and crosses while the payload swings ahead, then behind). README "Against the thesis'
numbers" cites it::

    .venv/bin/python -m tools.bar_pass_ipopt [--stages 80] [--start-x -2.0] [--buffer 0.2]

``--buffer`` is beta_o of the bar (``obstacles.static_buffer_m``); the potential field is off so that only
feasibility is asked. Prints IPOPT's status, the largest slack (0: a collision-free pass) and the path.
Measured (session 5, 80 stages = 4 s from x = -2.0 m): buffer 0.10 and 0.12 m pass with no slack; 0.14 m
and 0.16 m need slack (0.70, 0.69: no collision-free pass found). Session 16, after the bar stopped counting as a
wall (``PlannerProblem.blocks_height``): buffer 0.2 m passes with no slack, the payload swung up to 0.5 m to the
side of the quadrotor.
"""

from __future__ import annotations

import argparse

import numpy as np

from onboard.model import hover_state, load_vehicle, payload_position
from onboard.planner.baselines import pregenerated_config
from onboard.planner.config import load_planner_config
from onboard.planner.planner import Planner
from onboard.planner.types import ObstacleEstimate, PlanResult

GOAL = (1.5, 0.0, 1.5)
BAR = ObstacleEstimate("bar", np.array([0.0, 0.0, 0.93]), np.zeros(3), np.array([0.04, 3.0, 0.04]), kind="static")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stages", type=int, default=80)
    ap.add_argument("--start-x", type=float, default=-2.0)
    ap.add_argument("--buffer", type=float, default=0.2)
    ap.add_argument("--swing-deg", type=float, default=45.0, help="amplitude of the seeded swing")
    a = ap.parse_args()
    veh = load_vehicle("bebop2")
    cfg = load_planner_config().replace(horizon=18, workspace={"min_enu_m": [-3, -1.5, 0], "max_enu_m": [3, 1.5, 1.8]},
                                        obstacles={"static_buffer_m": a.buffer}, weights={"potential_field": 0.0})
    cfg = pregenerated_config(cfg, a.stages, 1.0)
    cfg = cfg.replace(obstacles={"detection_range_m": 1e3, "slots": 1})
    x0 = hover_state((a.start_x, 0.0, 1.5))
    N = a.stages
    s = np.linspace(0.0, 1.0, N + 1)
    X = np.tile(x0[:, None], (1, N + 1))
    X[6] = a.start_x + (GOAL[0] - a.start_x) * (3 * s**2 - 2 * s**3)
    X[8] = 1.5 + 0.25 * np.sin(np.pi * s)
    phi = np.radians(a.swing_deg) * np.sin(2 * np.pi * s) * np.sin(np.pi * s)  # payload ahead, then behind
    X[10], X[15] = phi, np.gradient(phi, cfg.dt_s)
    X[11], X[13] = np.gradient(X[6], cfg.dt_s), np.gradient(X[8], cfg.dt_s)
    seed = PlanResult.__new__(PlanResult)
    object.__setattr__(seed, "x_traj", X.T.copy())
    object.__setattr__(seed, "u_traj", np.zeros((N, 3)))
    planner = Planner(cfg, veh, progress=False)
    planner.seed(seed)
    plan = planner.solve(x0, np.array(GOAL), [BAR])
    print(f"buffer {a.buffer} m: {plan.message}, largest slack {plan.max_slack:.3g}")
    for k in range(0, N + 1, 5):
        p_l = np.asarray(payload_position(plan.x_traj[k], params=veh)).ravel()
        print(f"  k={k:3d} quadrotor {np.round(plan.x_traj[k][6:9], 2)} payload {np.round(p_l, 2)}")


if __name__ == "__main__":
    main()
