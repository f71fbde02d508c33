"""``mavp bench planner``: closed-loop planner benchmark on the model (article V-A), with plan quality
judged against fully converged IPOPT.

For each case (scene, N, obstacle count) and run, the planner under test flies the scene in closed loop
(plant: the one model, RK4 with 4 substeps per period, i.e. a little finer than the planner's RK2);
every ``ref_every``-th state along the way is re-solved by converged IPOPT warm-started from the tested
plan (same state, same obstacles: the *cost gap*); and, with ``reference`` on, IPOPT flies the same
scene (same random draw) in closed loop for time-to-goal and clearance. Each case's planner has as many
obstacle slots as the scene has people (1 for head-on). Timings are wall clock, in-process.

JSON output (``--json FILE``), a stable interface (schema ``mavp.bench.planner/1``)::

    {"schema": "mavp.bench.planner/1", "method": str, "compile": bool, "plant": str, "runs": int,
     "blasfeo": "tuned" | "bundled" | null,   # BLASFEO under HPIPM (onboard/planner/blasfeo.py); null: unused
     "cases": [{
        "scene": "head_on" | "random", "horizon": int, "obstacles": int, "runs": int,
        "startup_s": float,            # Planner construction, first in this process (may compile)
        "startup_cached_s": float,     # Planner construction again (cached build)
        "solve_time_ms": {"median", "p99", "max", "mean"},
        "solve_cpu_ms": {"median", "p99", "max", "mean"},   # the solving thread's CPU time: robust to a
                                                             # machine loaded by other processes
        "iterations": {"median", "max"},
        "failures": int,               # FALLBACK or NO_PLAN results
        "planning_violations": int,    # plans needing slack > 1e-4 anywhere
        "physical_violations": int,    # measured states breaching a constraint
        "collisions": int,             # steps with metric clearance < 0 for any body
        "workspace_breaches": int,     # steps with quadrotor or payload outside the workspace
        "min_clearance_m": float,      # least metric clearance, any body to any person cuboid
        "time_to_goal_s": {"median", "max", "per_run": [float]},   # eq 44; inf: not reached
        "cost_gap": {"median", "p90", "max", "samples"},            # (J - J_ipopt) / J_ipopt
        "reference": null | {"solve_time_ms": {...}, "time_to_goal_s": {...}, "min_clearance_m",
                             "collisions", "physical_violations", "workspace_breaches", "failures"},
        "time_to_goal_ratio": float | null   # median over runs of t_goal / t_goal(IPOPT)
     }]}
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import typer

from onboard.model import default_vehicle, payload_position, step
from onboard.model.params import VehicleParams
from onboard.planner import blasfeo
from onboard.planner.config import PlannerConfig, load_planner_config
from onboard.planner.metrics import GOAL_RADIUS_M, clearance_m, time_to_goal
from onboard.planner.planner import Planner
from onboard.planner.scenes import Scene, head_on, random_movers
from onboard.planner.types import PlanResult, PlanStatus

SCHEMA = "mavp.bench.planner/1"
SETTLE_S = 1.0  # stop an episode after this long within the goal radius


@dataclass
class Episode:
    solve_ms: list[float] = field(default_factory=list)
    cpu_ms: list[float] = field(default_factory=list)
    iterations: list[int] = field(default_factory=list)
    failures: int = 0
    planning_violations: int = 0
    physical_violations: int = 0
    collisions: int = 0
    workspace_breaches: int = 0
    min_clearance_m: float = float("inf")
    time_to_goal_s: float = float("inf")
    samples: list[tuple[np.ndarray, np.ndarray, list[Any], PlanResult]] = field(default_factory=list)


def run_episode(planner: Planner, scene: Scene, vehicle: VehicleParams, t_max_s: float,
                plant: str = "rk4", sample_every: int = 0) -> Episode:
    """Fly ``scene`` in closed loop; every ``sample_every``-th (state, plan) is kept for reference solves."""
    cfg = planner.config
    dt, ep = cfg.dt_s, Episode()
    x, t_hist, p_hist, inside_s = scene.x0.copy(), [0.0], [scene.x0[6:9].copy()], 0.0
    lo, hi = np.array(cfg.workspace.min_enu_m), np.array(cfg.workspace.max_enu_m)
    planner.reset()
    for k in range(round(t_max_s / dt)):
        obs = scene.obstacles()
        c0 = time.thread_time()
        res = planner.solve(x, scene.goal, obs)
        ep.cpu_ms.append((time.thread_time() - c0) * 1e3)
        ep.solve_ms.append(res.solve_time_s * 1e3)
        ep.iterations.append(res.iterations)
        ep.failures += not res.status.fresh
        ep.planning_violations += res.planning_violation
        ep.physical_violations += res.physical_violation
        if sample_every and k % sample_every == 0:
            ep.samples.append((x.copy(), scene.goal, obs, res))
        if plant == "rk2":
            x = step(x, res.u0.as_array(), dt, "rk2", vehicle)
        else:
            for _ in range(4):
                x = step(x, res.u0.as_array(), dt / 4, "rk4", vehicle)
        scene.advance(dt)
        p_q, p_l = x[6:9], payload_position(x, vehicle)
        for o in scene.obstacles():
            c = clearance_m(p_q, p_l, o.center_enu_m, o.size_m, vehicle.quad_radius_m, vehicle.payload_radius_m)
            m = min(c.values())
            ep.min_clearance_m = min(ep.min_clearance_m, m)
            ep.collisions += m < 0
        ep.workspace_breaches += bool(np.any(np.r_[p_q, p_l] < np.r_[lo, lo] - 1e-3) or
                                      np.any(np.r_[p_q, p_l] > np.r_[hi, hi] + 1e-3))
        t_hist.append((k + 1) * dt)
        p_hist.append(p_q.copy())
        inside_s = inside_s + dt if np.linalg.norm(p_q - scene.goal) < GOAL_RADIUS_M else 0.0
        if inside_s >= SETTLE_S:
            break
    ep.time_to_goal_s = time_to_goal(t_hist, np.array(p_hist), scene.goal)
    return ep


def _stats(v: list[float]) -> dict[str, float]:
    a = np.asarray(v, float)
    if a.size == 0:
        return {"median": float("nan"), "p99": float("nan"), "max": float("nan"), "mean": float("nan")}
    return {"median": float(np.median(a)), "p99": float(np.percentile(a, 99)), "max": float(a.max()),
            "mean": float(a.mean())}


def _configure(base: PlannerConfig, horizon: int, slots: int, method: str, compile_: bool) -> PlannerConfig:
    return base.replace(horizon=horizon, obstacles={**base.obstacles.model_dump(), "slots": slots},
                        solver={**base.solver.model_dump(), "method": method, "compile": compile_})


def _cost_gaps(reference: Planner, samples: list, start: np.ndarray) -> list[float]:
    """(J - J*) / J* with J* from converged IPOPT warm-started from the tested plan, same state."""
    gaps = []
    for x, goal, obs, plan in samples:
        reference.reset()
        reference.seed(plan)
        ref = reference.solve(x, goal, obs, start_enu_m=start)
        if ref.status is PlanStatus.CONVERGED and ref.cost > 0:
            gaps.append((plan.cost - ref.cost) / ref.cost)
    return gaps


def run_case(base: PlannerConfig, vehicle: VehicleParams, scene_name: str, horizon: int, n_obstacles: int,
             runs: int, seed: int, method: str, compile_: bool, reference: bool, plant: str,
             ref_every: int, t_max_s: float) -> dict[str, Any]:
    slots = 1 if scene_name == "head_on" else n_obstacles
    cfg = _configure(base, horizon, slots, method, compile_)
    t0 = time.perf_counter()
    planner = Planner(cfg, vehicle)
    startup = time.perf_counter() - t0
    t0 = time.perf_counter()
    planner = Planner(cfg, vehicle, progress=False)
    startup_cached = time.perf_counter() - t0
    ref_planner = Planner(_configure(base, horizon, slots, "ipopt", False), vehicle)

    def make(r: int) -> Scene:
        rng = np.random.default_rng(seed + 1000 * r + horizon + 100 * n_obstacles)
        if scene_name == "head_on":
            return head_on(rng)
        return random_movers(rng, n_obstacles, cfg.workspace.min_enu_m, cfg.workspace.max_enu_m)

    eps, refs, gaps = [], [], []
    for r in range(runs):
        scene = make(r)
        start = scene.x0[6:9].copy()  # eq 28's p_start: where the episode began
        ep = run_episode(planner, scene, vehicle, t_max_s, plant, ref_every if reference else 0)
        eps.append(ep)
        if reference:
            gaps += _cost_gaps(ref_planner, ep.samples, start)
            refs.append(run_episode(ref_planner, make(r), vehicle, t_max_s, plant))
    ttg = [e.time_to_goal_s for e in eps]
    out: dict[str, Any] = {
        "scene": scene_name, "horizon": horizon, "obstacles": n_obstacles if scene_name == "random" else 1,
        "runs": runs, "startup_s": startup, "startup_cached_s": startup_cached,
        "solve_time_ms": _stats([t for e in eps for t in e.solve_ms]),
        "solve_cpu_ms": _stats([t for e in eps for t in e.cpu_ms]),
        "iterations": {"median": float(np.median([i for e in eps for i in e.iterations])),
                       "max": int(max(i for e in eps for i in e.iterations))},
        "failures": sum(e.failures for e in eps),
        "planning_violations": sum(e.planning_violations for e in eps),
        "physical_violations": sum(e.physical_violations for e in eps),
        "collisions": sum(e.collisions for e in eps),
        "workspace_breaches": sum(e.workspace_breaches for e in eps),
        "min_clearance_m": min(e.min_clearance_m for e in eps),
        "time_to_goal_s": {"median": float(np.median(ttg)), "max": float(np.max(ttg)), "per_run": ttg},
        "cost_gap": ({"median": float(np.median(gaps)), "p90": float(np.percentile(gaps, 90)),
                      "max": float(np.max(gaps)), "samples": len(gaps)} if gaps else None),
        "reference": None, "time_to_goal_ratio": None,
    }
    if reference:
        rttg = [e.time_to_goal_s for e in refs]
        out["reference"] = {"solve_time_ms": _stats([t for e in refs for t in e.solve_ms]),
                            "time_to_goal_s": {"median": float(np.median(rttg)), "max": float(np.max(rttg)),
                                               "per_run": rttg},
                            "min_clearance_m": min(e.min_clearance_m for e in refs),
                            "collisions": sum(e.collisions for e in refs),
                            "physical_violations": sum(e.physical_violations for e in refs),
                            "workspace_breaches": sum(e.workspace_breaches for e in refs),
                            "failures": sum(e.failures for e in refs)}
        ratios = [a / b for a, b in zip(ttg, rttg, strict=True) if np.isfinite(a) and np.isfinite(b) and b > 0]
        out["time_to_goal_ratio"] = float(np.median(ratios)) if ratios else None
    return out


def _row(c: dict[str, Any]) -> str:
    st, ref = c["solve_time_ms"], c["reference"]
    gap = c["cost_gap"]
    ref_ms = f"{ref['solve_time_ms']['median']:7.1f}" if ref else "      -"
    ref_ttg = f"{ref['time_to_goal_s']['median']:5.2f}" if ref else "    -"
    ratio = f"{c['time_to_goal_ratio']:5.3f}" if c["time_to_goal_ratio"] is not None else "    -"
    gaps = f"{gap['median'] * 100:6.2f}/{gap['p90'] * 100:6.2f}" if gap else "      -/     -"
    return (f"{c['scene']:8s} {c['horizon']:3d} {c['obstacles']:3d} | {st['median']:6.2f} {st['p99']:6.2f} "
            f"{st['max']:6.2f} | {c['iterations']['median']:4.1f} | {c['failures']:3d} {c['planning_violations']:4d} "
            f"{c['physical_violations']:4d} {c['collisions']:4d} {c['workspace_breaches']:4d} | "
            f"{c['time_to_goal_s']['median']:5.2f} {ref_ttg} {ratio} | {c['min_clearance_m']:5.2f} "
            f"{(ref['min_clearance_m'] if ref else float('nan')):5.2f} | {gaps} | {ref_ms} | "
            f"{c['startup_cached_s']:5.2f} | {c['solve_cpu_ms']['median']:6.2f} {c['solve_cpu_ms']['p99']:6.2f}")


HEADER = ("scene      N   K | solve ms: med    p99    max | iter | fail plan phys coll wksp | "
          "t_goal  ipopt ratio | clear ipopt | gap%: med/p90 | ipopt ms | start s | cpu ms: med p99")


def bench_planner(
    horizon: Annotated[list[int] | None, typer.Option("--horizon", help="N values (head-on sweep)")] = None,
    obstacles: Annotated[list[int] | None, typer.Option("--obstacles", help="obstacle counts (random)")] = None,
    json_path: Annotated[Path | None, typer.Option("--json", help="write results as JSON")] = None,
    runs: Annotated[int, typer.Option(help="runs per case (thesis: 16)")] = 4,
    scenes: Annotated[list[str] | None, typer.Option("--scene", help="head_on and/or random")] = None,
    method: Annotated[str, typer.Option(help="planner method under test: rti | ipopt")] = "rti",
    compile_: Annotated[bool, typer.Option("--compile/--no-compile", help="gcc -O3 build (cached)")] = True,
    reference: Annotated[bool, typer.Option("--reference/--no-reference",
                                            help="judge plans against converged IPOPT")] = True,
    plant: Annotated[str, typer.Option(help="rk4 (4 substeps) or rk2 (the planner's own model)")] = "rk4",
    ref_every: Annotated[int, typer.Option(help="reference-solve every k-th step")] = 10,
    random_horizon: Annotated[int, typer.Option(help="N for the random-obstacle sweep")] = 18,
    t_max_s: Annotated[float, typer.Option(help="episode time limit [s]")] = 15.0,
    seed: Annotated[int, typer.Option(help="random seed")] = 0,
    config: Annotated[str, typer.Option(help="planner config name or path")] = "default",
) -> dict[str, Any]:
    """Closed-loop planner benchmark (thesis V-A1 head-on swap over N, V-A2 random movers over n_o)."""
    horizons = horizon or [10, 14, 18, 22, 26]
    counts = obstacles or [2, 4, 6, 8]
    todo = scenes or ["head_on", "random"]
    base, vehicle = load_planner_config(config), default_vehicle()
    cases = [("head_on", n, 1) for n in horizons if "head_on" in todo]
    cases += [("random", random_horizon, k) for k in counts if "random" in todo]
    print(f"planner bench: method {method}, compile {compile_}, plant {plant}, {runs} runs per case")
    print(HEADER, flush=True)
    results = []
    for scene_name, n, k in cases:
        c = run_case(base, vehicle, scene_name, n, k, runs, seed, method, compile_, reference, plant,
                     ref_every, t_max_s)
        results.append(c)
        print(_row(c), flush=True)
    used = blasfeo.active()
    print(f"BLASFEO under HPIPM: {used or 'unused'}")
    report = {"schema": SCHEMA, "method": method, "compile": compile_, "plant": plant, "runs": runs,
              "blasfeo": used, "cases": results}
    if json_path is not None:
        json_path.write_text(json.dumps(report, indent=2, default=float))
        print(f"wrote {json_path}")
    return report


if __name__ == "__main__":
    typer.run(bench_planner)
