"""A static-obstacle scenario flown on the planner's own plant, in-process (no processes, no estimator): a quick
look at how a planner change moves Table IV's tasks and the agile passes (README "static structure's own
potential-field ellipsoid"; the whole stack's figures are `mavp eval`'s)::

    .venv/bin/python -m tools.static_task simple_task|slalom_task|agile_window|agile_bar ['{"planner": "changes"}']
        [--substeps K] [--start-dz-m DZ]

``--substeps K`` steps the plant K times per control period (the command held) and times a point goal at that
resolution (period / K; session 23's 5 ms figures: K = 10); ``--start-dz-m`` starts that far above the
scenario's start (the stack's take-off leaves the vehicle ~4.8 cm above the hover point).

Prints the time to the goal (a point goal: the time after which the distance stays below 0.2 m) or the
waypoints reached and passes flown (a waypoint goal), the least metric clearance of quadrotor, payload and
cable to the true cuboids, and how far either body left the workspace. Measured (session 5, default planner):
simple 2.40 s, slalom 5.25 s, window 6 of 6 passes. With ``{"obstacles": {"static_expanded_buffer_m": null}}``
(beta_e 1.0 for structure too): 3.00 s, 10.90 s, 0 passes; adding ``"deadlock": {"detour_reach_m": 0.2}`` (the
old detour end): slalom 9.30 s. Default planner with only ``detour_reach_m: 0.2``: slalom 6.1 s. Session 16
(the plant is stepped at the planner's dt_s, as the stack's loop runs): simple 2.40 s, slalom 5.30 s, window 6 of 6
passes (+13.8 cm), the high bar 6 of 6 (+20.3 cm) with the swing-up and 0 with ``{"swing_up": {"enabled": false}}``.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from groundstation.config import PointGoalProgram, WaypointGoalProgram
from mavp.sim.scenario import load_scenario
from onboard.model import hover_state, load_vehicle
from onboard.planner.config import load_planner_config
from onboard.planner.planner import Planner
from onboard.planner.types import ObstacleEstimate
from sim_bridge.clearance import point_box_signed_distance, segment_box_signed_distance
from sim_bridge.plant import Plant


def fly(name: str, changes: dict, substeps: int = 1, start_dz_m: float = 0.0) -> str:
    sc = load_scenario(name)
    veh = load_vehicle(sc.vehicle)
    ws = {"min_enu_m": sc.workspace.min_m, "max_enu_m": sc.workspace.max_m}
    cfg = load_planner_config().replace(**{**sc.planner, "workspace": ws}).replace(**changes)
    planner = Planner(cfg, veh, progress=False)
    period = cfg.dt_s
    obs = [ObstacleEstimate(o.name, np.array(o.position_m), np.zeros(3), np.array(o.size_m), "static")
           for o in sc.obstacles]
    g = sc.goal
    if isinstance(g, WaypointGoalProgram):
        wps = [np.array(p, float) for p in g.waypoints_m]
    elif isinstance(g, PointGoalProgram):
        wps = [np.array(g.point_m, float)]
    else:
        raise SystemExit(f"{name}: needs a point or waypoints goal, not {g.kind}")
    start = np.array(sc.start_enu_m, float) + np.array([0.0, 0.0, start_dz_m])
    plant = Plant(veh, x0=hover_state(tuple(start)))
    lo, hi = np.array(sc.workspace.min_m), np.array(sc.workspace.max_m)
    t, i, worst, out, passes, last_x, d_goal = 0.0, 0, np.inf, 0.0, 0, plant.pos_enu_m[0], []
    while t < sc.duration_s and i < len(wps):
        plan = planner.solve(plant.x, wps[i], obs)
        for _ in range(substeps):
            plant.step(plan.u0.as_array(), period / substeps)
            if len(wps) == 1:
                d_goal.append(float(np.linalg.norm(plant.pos_enu_m - wps[0])))
        t += period
        pq, pl = plant.pos_enu_m, plant.payload_pos_enu_m
        out = max(out, float(np.max(np.r_[lo - pq, pq - hi, lo - pl, pl - hi])))
        for o in obs:
            h = o.size_m / 2
            worst = min(worst, point_box_signed_distance(pq, o.center_enu_m, h) - veh.quad_radius_m,
                        point_box_signed_distance(pl, o.center_enu_m, h) - veh.payload_radius_m,
                        segment_box_signed_distance(pq, pl, o.center_enu_m, h)[0])
        if len(wps) > 1:
            if np.sign(pq[0]) != np.sign(last_x) and np.sign(pl[0]) == np.sign(pq[0]):
                passes, last_x = passes + 1, pq[0]
            if np.linalg.norm(pq - wps[i]) < 0.2:
                i += 1
        elif t > 1.0 and all(d < 0.2 for d in d_goal[-20 * substeps:]):
            break
    if len(wps) == 1:
        above = np.flatnonzero(np.array(d_goal) >= 0.2)
        done = bool(d_goal) and d_goal[-1] < 0.2
        ttg = (above[-1] + 1) * period / substeps if len(above) else 0.0
        res = f"time to goal {ttg:.{2 if substeps == 1 else 3}f} s" if done else "goal not reached"
    else:
        res = f"waypoints {i}/{len(wps)}, passes {passes}"
    how = (f" substeps {substeps}" if substeps > 1 else "") + (f" start +{start_dz_m:g} m" if start_dz_m else "")
    return (f"{name} {json.dumps(changes)}{how}: {res}, least clearance {worst * 100:+.1f} cm, "
            f"outside {out * 100:.0f} cm")


if __name__ == "__main__":
    cli = argparse.ArgumentParser(prog="python -m tools.static_task")
    cli.add_argument("scenario")
    cli.add_argument("changes", nargs="?", default="{}", help="planner changes as JSON")
    cli.add_argument("--substeps", type=int, default=1, help="plant steps per control period (timing resolution)")
    cli.add_argument("--start-dz-m", type=float, default=0.0, help="start this far above the scenario's start")
    a = cli.parse_args()
    if a.substeps < 1:
        cli.error("--substeps must be at least 1")
    print(fly(a.scenario, json.loads(a.changes), a.substeps, a.start_dz_m), flush=True)
