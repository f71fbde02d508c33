"""Table IV's pre-generated baseline (article V-B), flown in-process on the simulator's plant.

The thesis' "pre-generated" method solves the whole task offline once (our optimiser with N = 200, here
:func:`onboard.planner.baselines.pregenerate`: converged IPOPT, eq 28 also as a stage cost) and then "simply tracks
it". The tracker (:class:`~onboard.planner.baselines.PregeneratedTracker`, a time-varying LQR along the plan) runs
at the scenario's control rate on the plant's true state, so no estimator or link is involved: its inputs go
straight into :class:`sim_bridge.plant.Plant` (the same plant ``mavp sim`` flies, with the run's variant: under
``mismatch`` the parameter errors, 50 ms lag and wind act on it). Each run writes ``runs/<case with
method=pregenerated>/<variant>/seedNN/{run,metrics,eval}.json`` in the layout of the other runs (``metrics.json``
carries ``offline_s`` and, of it, ``offline_build_s``), so the aggregation treats it like any other method.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from mavp.eval.campaign import Campaign, RunSpec, expand
from mavp.eval.derive import derive
from mavp.sim.metrics import time_to_goal
from mavp.sim.scenario import Scenario, planner_kind

SAMPLE_S = 0.01
_PLANS: dict[str, Any] = {}


def _specs(camp: Campaign, path: Path | None) -> list[RunSpec]:
    """One pre-generated run per (task, variant, seed) of the campaign's NMPC cases."""
    out = []
    for s in expand(camp, path):
        if s.case_values.get("method") != "nmpc":
            continue
        values = {**s.case_values, "method": "pregenerated"}
        case = ",".join(f"{k}={v}" for k, v in values.items())
        out.append(RunSpec(case, values, s.variant, s.seed, s.scenario, f"runs/{case}/{s.variant}/seed{s.seed:02d}"))
    return out


def fly_pregenerated(sc: Scenario, seed: int) -> tuple[dict[str, Any], dict[str, Any]]:
    """Plan offline, replay on the plant; returns (metrics, truth) in the layout of a ``mavp sim`` run."""
    from onboard.model import hover_state, load_vehicle
    from onboard.planner.baselines import pregenerate
    from onboard.planner.config import load_planner_config
    from onboard.planner.types import ObstacleEstimate
    from sim_bridge.clearance import GroundTruthRecorder
    from sim_bridge.plant import Plant
    from sim_bridge.world import World

    vehicle = load_vehicle(sc.vehicle)
    cfg = load_planner_config().replace(**sc.planner) if sc.planner else load_planner_config()
    ws = {"min_enu_m": list(sc.workspace.min_m), "max_enu_m": list(sc.workspace.max_m)}
    cfg = cfg.replace(workspace=ws, dt_s=1.0 / sc.rate_hz)
    assert sc.goal.kind == "point"
    goal = tuple(sc.goal.point_m)
    obstacles = [ObstacleEstimate(o.name, np.asarray(o.position_m, float), np.zeros(3), np.asarray(o.size_m, float),
                                  planner_kind(o.kind))  # as the ground station says: the kind sets the field
                 for o in sc.obstacles if o.position_m is not None]
    x0 = hover_state(sc.start_enu_m)
    key = json.dumps([cfg.model_dump(mode="json"), sc.start_enu_m, goal,
                      [o.model_dump(mode="json") for o in sc.obstacles]], sort_keys=True)
    if key not in _PLANS:  # the offline plan depends on the task only, not on the plant it is flown on
        _PLANS[key] = pregenerate(cfg, vehicle, x0, goal, obstacles)  # type: ignore[arg-type]
    tracker = _PLANS[key]
    plant = Plant(vehicle, sc.fidelity, seed, x0=x0)
    world = World(sc.obstacles, sc.workspace, seed)
    rec = GroundTruthRecorder(plant.vehicle, sc.workspace)
    traj: list[dict[str, Any]] = []
    n = round(sc.duration_s / SAMPLE_S)
    period = 1.0 / sc.rate_hz
    next_tick, u = 0.0, np.zeros(3)
    for _ in range(n):
        if plant.t_s + 1e-9 >= next_tick:  # the tracker runs at the control rate, on the true state
            u = tracker.setpoint(plant.t_s + 1e-9, plant.x).as_array()
            next_tick += period
        plant.step(u, SAMPLE_S)
        world.step(SAMPLE_S)
        rec.record(plant.t_s, plant, world)
        traj.append({"t_s": round(plant.t_s, 6), "pos_enu_m": plant.pos_enu_m.tolist(),
                     "payload_pos_enu_m": plant.payload_pos_enu_m.tolist(), "u": u.tolist(), "obstacles": {}})
    t = np.array([r["t_s"] for r in traj])
    pos = np.array([r["pos_enu_m"] for r in traj])
    ttg = time_to_goal(t, pos, goal, 0.0)
    cl = rec.summary()
    truth = {"trajectory": traj, "clearance": cl, "sim_time_s": plant.t_s, "mission_start_s": 0.0}

    def pick(body: str, kind: str) -> float | None:
        v = cl["min_clearance_m"][body][kind]
        return None if not np.isfinite(v) else float(v)

    metrics = {
        "scenario": sc.name, "seed": seed, "lockstep": True, "outcome": "completed", "reached_goal": ttg is not None,
        "time_to_goal_s": ttg, "collisions": cl["collision_count"], "collision_events": cl["collisions"],
        "min_clearance_m": {b: {"people": pick(b, "dynamic"), "static": pick(b, "static")}
                            for b in ("quad", "payload", "cable")},
        "workspace_breaches": cl["workspace_breach_count"], "planner": {"status": tracker.plan.status.name,
                                                                        "failures": 0},
        "loop": {}, "mission_start_s": 0.0, "mission_end_s": float(t[-1]), "goal_enu_m": list(goal),
        "offline_s": tracker.offline_s, "offline_build_s": tracker.offline_build_s,
        "plan_status": tracker.plan.status.name, "method": "pregenerated",
    }
    return metrics, truth


def run_pregenerated(camp: Campaign, path: Path | None, out: Path, progress: bool = True) -> int:
    """Fly the pre-generated baseline for every (task, variant, seed) not done yet; returns runs flown."""
    flown = 0
    for s in _specs(camp, path):
        d = out / s.rel_dir
        if (d / "metrics.json").exists() and (d / "eval.json").exists():
            continue
        d.mkdir(parents=True, exist_ok=True)
        if progress:
            print(f"[eval] pre-generated: {s.rel_dir}", flush=True)
        metrics, truth = fly_pregenerated(s.scenario, s.seed)
        (d / "run.json").write_text(json.dumps({"case": s.case, "case_values": s.case_values, "variant": s.variant,
                                                "seed": s.seed, "scenario": s.scenario.model_dump(mode="json")}))
        ws = (s.scenario.workspace.min_m, s.scenario.workspace.max_m)
        ev = derive(truth, metrics, [o.model_dump(mode="json") for o in s.scenario.obstacles], ws)
        (d / "eval.json").write_text(json.dumps(ev, default=lambda o: None))
        (d / "metrics.json").write_text(json.dumps(metrics, default=lambda o: None))
        flown += 1
    return flown
