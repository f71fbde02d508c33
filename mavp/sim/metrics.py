"""``metrics.json`` of a ``mavp sim`` run: computed from the simulator's ground truth and the onboard log.

Keys (a stable interface; extend, never rename)::

    scenario, seed, lockstep, reached_goal, time_to_goal_s, path_length_m, collisions,
    min_clearance_m {quad, payload, cable} x {people, static}, workspace_breaches,
    planner {median_ms, p99_ms, max_ms, failures}, loop {median_ms, p99_ms, deadline_misses},
    latency_ms {median, p99}, mocap_lag_ms {median, p99, max} (real time; null in lock-step),
    failsafes [ {t_s, text} ], mission_start_s, sim_time_s, final_state

``time_to_goal_s``: from ``mission_start_s`` (the planner took over at the start point, onboard event
"-> nmpc") to the time after which the distance to the (last point) goal stays below 0.2 m (thesis V)
until ``mission_end_s`` (when the run ended or the landing was commanded); null when never reached.
``path_length_m`` is the quadrotor's path over the same span (to the end when not reached).
Clearances are metric (sim_bridge.clearance): negative means contact.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mavp.flightlog import read_records

GOAL_RADIUS_M = 0.2
FAILSAFE_WORDS = ("stale", "failed", "failing", "lost", "geofence", "battery", "pilot", "timed out", "breach")


def time_to_goal(t: np.ndarray, pos: np.ndarray, goal: Sequence[float], t0: float,
                 radius_m: float = GOAL_RADIUS_M) -> float | None:
    """Seconds from t0 until the distance to ``goal`` stays below ``radius_m`` to the end of the data."""
    d = np.linalg.norm(pos - np.asarray(goal, float), axis=1)
    mask = t >= t0
    if not np.any(mask):
        return None
    tt, dd = t[mask], d[mask]
    outside = np.nonzero(dd >= radius_m)[0]
    if outside.size == 0:
        return 0.0
    last = outside[-1]
    if last == tt.size - 1:
        return None
    return float(tt[last + 1] - t0)


def _pct(values: list[float], q: float) -> float | None:
    return float(np.percentile(np.asarray(values), q)) if values else None


def onboard_log_figures(log_path: Path) -> dict[str, Any]:
    solve, loop, lat, lag, events, fails = [], [], [], [], [], 0
    misses = 0
    mission_start = None
    goals: list[tuple[float, list[float]]] = []
    for rec in read_records(log_path, topics={"/onboard/cycle", "/events"}):
        d = rec.data or {}
        if rec.topic == "/events":
            events.append({"t_s": d.get("t_s"), "text": d.get("text", "")})
            if mission_start is None and "->nmpc" in d.get("text", "").replace(" ", ""):
                mission_start = d.get("t_s")
            continue
        if d.get("loop_ms") is not None:
            loop.append(float(d["loop_ms"]))
        if d.get("latency_ms") is not None:
            lat.append(float(d["latency_ms"]))
        if d.get("mocap_lag_s") is not None:  # real time only
            lag.append(float(d["mocap_lag_s"]) * 1e3)
        misses = max(misses, int(d.get("deadline_misses") or 0))
        plan = d.get("plan")
        if plan:
            solve.append(float(plan["solve_ms"]))
            if plan.get("status") in ("FALLBACK", "NO_PLAN"):
                fails += 1
        elif d.get("planner_error"):  # the solve raised (the loop flew HOLD's setpoint)
            fails += 1
        g = d.get("goal_enu_m")
        if g is not None and d.get("t_s") is not None and (not goals or goals[-1][1] != g):
            goals.append((float(d["t_s"]), list(g)))
    return {
        "planner": {"median_ms": _pct(solve, 50), "p99_ms": _pct(solve, 99), "max_ms": max(solve) if solve else None,
                    "failures": fails, "solves": len(solve)},
        "loop": {"median_ms": _pct(loop, 50), "p99_ms": _pct(loop, 99), "deadline_misses": misses,
                 "cycles": len(loop)},
        "latency_ms": {"median": _pct(lat, 50), "p99": _pct(lat, 99)},
        "mocap_lag_ms": {"median": _pct(lag, 50), "p99": _pct(lag, 99), "max": max(lag) if lag else None},
        "events": events, "mission_start_s": mission_start, "goals": goals,
    }


def compute_metrics(scenario: str, seed: int, lockstep: bool, truth: dict[str, Any], log_path: Path,
                    point_goal: Sequence[float] | None, mission_end_s: float | None = None) -> dict[str, Any]:
    fig = onboard_log_figures(log_path) if log_path.exists() else {
        "planner": {}, "loop": {}, "latency_ms": {}, "mocap_lag_ms": {}, "events": [], "mission_start_s": None,
        "goals": []}
    traj = truth.get("trajectory") or []
    t = np.array([r["t_s"] for r in traj], float) if traj else np.zeros(0)
    pos = np.array([r["pos_enu_m"] for r in traj], float) if traj else np.zeros((0, 3))
    t0 = fig["mission_start_s"]
    if mission_end_s is not None and t.size:  # judge the mission, not the landing after it
        keep = t <= mission_end_s + 1e-9
        t, pos = t[keep], pos[keep]
    goal = point_goal if point_goal is not None else (fig["goals"][-1][1] if fig["goals"] else None)
    ttg = None
    path = None
    if t0 is not None and goal is not None and t.size:
        ttg = time_to_goal(t, pos, goal, t0)
        t_end = t0 + ttg if ttg is not None else t[-1]
        m = (t >= t0) & (t <= t_end + 1e-9)
        seg = pos[m]
        path = float(np.sum(np.linalg.norm(np.diff(seg, axis=0), axis=1))) if len(seg) > 1 else 0.0
    cl = truth.get("clearance") or {}
    mins = cl.get("min_clearance_m") or {}

    def pick(body: str, kind: str) -> float | None:
        v = (mins.get(body) or {}).get(kind)
        return None if v is None or (isinstance(v, float) and not math.isfinite(v)) else v

    failsafes = [e for e in fig["events"] if any(w in (e["text"] or "") for w in FAILSAFE_WORDS)]
    return {
        "scenario": scenario, "seed": seed, "lockstep": lockstep,
        "reached_goal": ttg is not None, "time_to_goal_s": ttg, "path_length_m": path,
        # no clearance record (the simulator's truth is missing): unknown, never "0 collisions"
        "collisions": int(cl.get("collision_count") or 0) if cl else None,
        "collision_events": cl.get("collisions") or [],
        "min_clearance_m": {body: {"people": pick(body, "dynamic"), "static": pick(body, "static")}
                            for body in ("quad", "payload", "cable")},
        "workspace_breaches": int(cl.get("workspace_breach_count") or 0) if cl else None,
        "planner": fig["planner"], "loop": fig["loop"], "latency_ms": fig["latency_ms"],
        "mocap_lag_ms": fig["mocap_lag_ms"],
        "failsafes": failsafes, "events": fig["events"], "mission_start_s": t0, "mission_end_s": mission_end_s,
        "goal_enu_m": list(goal) if goal is not None else None,
        "sim_time_s": truth.get("sim_time_s"), "final_state": truth.get("final"),
    }
