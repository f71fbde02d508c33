"""Table IV's pre-generated baseline on its own (the figures README quotes beside `mavp eval table4`'s): the
off-line time of the seeded solve (the default) and, with ``--cold``, of the solve from hover with zero inputs;
each plan's time to the goal; and how closely the tracker follows the seeded plan on the nominal plant::

    .venv/bin/python -m tools.pregen_offline simple_task|slalom_task [--cold]

Measured (session 21, with the NLP's stage-wise derivatives, compiled and cached): simple task 2.7 s off-line
seeded against 18.2 s cold, both plans 2.1 s to the goal, the tracked flight within 2.4 mm of the plan; slalom 5.9 s
seeded, 4.95 s to the goal, within 6.8 mm. Session 6 (casadi's derivatives of the whole graph): 12.5 s seeded, 37.8 s
cold, slalom 17.5 s. (A cold slalom solve runs for minutes.)
"""

from __future__ import annotations

import sys

import numpy as np

from groundstation.config import PointGoalProgram
from mavp.eval.pregen import _PLANS, fly_pregenerated
from mavp.eval.realism import apply_variant
from mavp.sim.metrics import time_to_goal
from mavp.sim.scenario import load_scenario, planner_kind
from onboard.model import hover_state, load_vehicle
from onboard.planner.baselines import PregeneratedTracker, pregenerate
from onboard.planner.config import load_planner_config
from onboard.planner.types import ObstacleEstimate


def plan_ttg(tracker: PregeneratedTracker, goal: np.ndarray) -> float | None:
    X = tracker.plan.x_traj
    return time_to_goal(np.arange(X.shape[0]) * tracker.dt_s, X[:, 6:9], tuple(goal), 0.0)


def main(name: str, cold: bool) -> None:
    sc = apply_variant(load_scenario(name).model_copy(update={"duration_s": 30.0}), "nominal", 0)
    if not isinstance(sc.goal, PointGoalProgram):
        raise SystemExit(f"{name}: needs a point goal, not {sc.goal.kind}")
    goal = np.asarray(sc.goal.point_m, float)
    metrics, truth = fly_pregenerated(sc, 0)
    tracker = next(iter(_PLANS.values()))
    t = np.array([r["t_s"] for r in truth["trajectory"]])
    pos = np.array([r["pos_enu_m"] for r in truth["trajectory"]])
    k = np.arange(tracker.plan.x_traj.shape[0])
    flown = np.array([pos[np.argmin(np.abs(t - kk * tracker.dt_s))] for kk in k[1:]])
    err = float(np.max(np.linalg.norm(flown - tracker.plan.x_traj[1:, 6:9], axis=1)))
    print(f"{name} seeded: off-line {tracker.offline_s:.1f} s, plan {plan_ttg(tracker, goal)} s to the goal, "
          f"flown {metrics['time_to_goal_s']} s, largest deviation from the plan {err * 1e3:.1f} mm", flush=True)
    if cold:
        cfg = load_planner_config().replace(**sc.planner) if sc.planner else load_planner_config()
        cfg = cfg.replace(workspace={"min_enu_m": list(sc.workspace.min_m), "max_enu_m": list(sc.workspace.max_m)})
        obs = [ObstacleEstimate(o.name, np.asarray(o.position_m, float), np.zeros(3), np.asarray(o.size_m, float),
                                planner_kind(o.kind)) for o in sc.obstacles if o.position_m is not None]
        c = pregenerate(cfg, load_vehicle(sc.vehicle), hover_state(sc.start_enu_m), tuple(goal), obs,
                        warm_start=False)
        print(f"{name} cold: off-line {c.offline_s:.1f} s, plan {plan_ttg(c, goal)} s to the goal, "
              f"status {c.plan.status.name}", flush=True)


if __name__ == "__main__":
    main(sys.argv[1], "--cold" in sys.argv[2:])
