"""Per-run figures that ``metrics.json`` lacks, derived from the simulator's truth (``truth.json``): ``eval.json``.

Computed over the *mission window* [t0, t_end]: t0 = ``mission_start_s`` (the planner took over, "-> nmpc";
else the bridge's first attitude-controlled step), t_end = ``mission_end_s`` (else the last sample).

* ``swing_max_deg``: max over the window of the cable's angle from the vertical, acos(-(p_l - p_q)_z / |p_l - p_q|).
* ``pitch_max_deg``, ``roll_max_deg``: max |u| of the executed commands (the autopilot's output to the plant).
* ``final_distance_m``: |p_q - p_goal| at t_end; ``time_to_goal_from_start_s``: eq 44 from the bridge's
  mission start (the first attitude-controlled step), for scenarios whose goal is accepted later.
* ``workspace_exits``: episodes in which p_q or p_l leaves the workspace box (points, 1 mm tolerance:
  the planner's eq 38-39 constrain these points).
* ``min_ellipsoid_distance_m``: the thesis' "closest approach" (VI-B): the least *metric* distance from the
  quadrotor or the payload point to any dynamic obstacle's collision ellipsoid S_o (semi-axes
  sqrt(3)/2 size + beta_o, ``onboard.model.geometry.ellipsoid_axes_from_cuboid``), negative inside.
* ``close_approaches``: how many times the closest approach fell below ``CLOSE_M`` (the thesis' least
  separation of its two-people flight, VI-B.2): stretches of the full-rate series below it, those less than
  ``CLOSE_MERGE_S`` apart counted as one (an approach that wobbles across the line); ``close_threshold_m``
  records the threshold. Only when ``min_ellipsoid_distance_m`` is given.
* ``passes`` (VI-A): each crossing of the obstacle plane x = ``pass_plane_x``; a pass succeeds when no
  body (quad, payload, cable) touched a static obstacle (truth collision events) within it.
* ``longest_stall_s`` (point goals): the longest stretch of the window in which the quadrotor was slower than
  ``STALL_SPEED_M_S`` horizontally while more than ``STALL_GOAL_M`` from the goal: held up, not arriving.
* ``command_reversals``: control periods in which the pitch or the roll command changed by more than
  ``REVERSAL_DEG`` (with the default 15 deg tilt limit: from one side to at least 5 deg the other way), counted
  over the executed commands; ``command_reversals_per_s`` per second of the window. A plan that switches its way
  round an obstacle from one period to the next shows here.
* ``series``: 10 Hz time series from t0 (t, d_goal, swing theta/phi, pitch/roll commands, closest approach).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from mavp.eval.thesis import TWO_PEOPLE_MIN_FROM_LIMIT_M
from onboard.model.geometry import ellipsoid_axes_from_cuboid

BETA_O_M = 0.2
SERIES_PERIOD_S = 0.1
STALL_SPEED_M_S = 0.1
STALL_GOAL_M = 0.5
REVERSAL_DEG = 20.0
CLOSE_M = TWO_PEOPLE_MIN_FROM_LIMIT_M
CLOSE_MERGE_S = 0.2


def closest_approach_m(pq: np.ndarray, pl: np.ndarray, centres: dict[str, np.ndarray],
                       sizes: dict[str, np.ndarray]) -> np.ndarray:
    """The thesis' closest approach per sample (n,): the least metric distance of the quadrotor point pq (n, 3)
    or the payload point pl (n, 3) to any mover's S_o (semi-axes sqrt(3)/2 size + ``BETA_O_M``), the movers'
    centres (n, 3) per sample by name; +inf without movers."""
    closest = np.full(len(pq), np.inf)
    for name, c in centres.items():
        axes = ellipsoid_axes_from_cuboid(sizes[name], BETA_O_M)
        closest = np.minimum(closest, np.minimum(point_ellipsoid_distance(pq, c, axes),
                                                 point_ellipsoid_distance(pl, c, axes)))
    return closest


def point_ellipsoid_distance(p: np.ndarray, center: np.ndarray, axes: np.ndarray) -> np.ndarray:
    """Metric distance from points p (n, 3) to the ellipsoid surface (centre (3,) or one per point (n, 3));
    negative inside (approximate there).

    Outside: the closest point x_i = a_i^2 y_i / (t + a_i^2) with t > 0 the root of
    sum (a_i y_i / (t + a_i^2))^2 = 1 (Lagrange condition, y = p - c), found by bisection (monotone in t).
    Inside: -(1 - |y/a|) min(a), a lower-bound-like estimate (only the sign matters there).
    """
    y = np.atleast_2d(np.asarray(p, float) - np.asarray(center, float))
    a = np.asarray(axes, float)
    q = np.sqrt(np.sum((y / a) ** 2, axis=1))
    out = np.empty(len(y))
    inside = q <= 1.0
    out[inside] = -(1.0 - q[inside]) * float(a.min())
    yo = np.abs(y[~inside])
    if yo.size:
        lo = np.zeros(len(yo))
        hi = np.full(len(yo), float(np.max(a) * (np.max(np.linalg.norm(yo, axis=1)) + 1.0)))
        a2 = a * a
        for _ in range(80):
            mid = 0.5 * (lo + hi)
            g = np.sum((a * yo / (mid[:, None] + a2)) ** 2, axis=1) - 1.0
            lo = np.where(g > 0, mid, lo)
            hi = np.where(g > 0, hi, mid)
        t = 0.5 * (lo + hi)
        x = a2 * yo / (t[:, None] + a2)
        out[~inside] = np.linalg.norm(yo - x, axis=1)
    return out


def longest_run_s(t: np.ndarray, mask: np.ndarray) -> float:
    """The longest time span over which ``mask`` holds at consecutive samples t."""
    best = cur = 0.0
    for i in range(1, len(t)):
        cur = cur + float(t[i] - t[i - 1]) if mask[i] and mask[i - 1] else 0.0
        best = max(best, cur)
    return best


def command_reversals(u_deg: np.ndarray, threshold_deg: float = REVERSAL_DEG) -> int:
    """Changes of more than ``threshold_deg`` in pitch or roll between consecutive distinct commands (n, 2)."""
    if len(u_deg) < 2:
        return 0
    changed = np.r_[True, np.any(np.diff(u_deg, axis=0) != 0.0, axis=1)]
    steps = np.abs(np.diff(u_deg[changed], axis=0))
    return int(np.sum(np.any(steps > threshold_deg, axis=1)))


def _episodes(mask: np.ndarray) -> int:
    m = mask.astype(int)
    return int(np.sum(np.diff(np.r_[0, m]) == 1))


def close_approaches(t: np.ndarray, d: np.ndarray, below_m: float = CLOSE_M,
                     merge_s: float = CLOSE_MERGE_S) -> int:
    """Stretches of samples (t, d) with d < ``below_m``; a stretch that begins less than ``merge_s`` after the
    last one ended is the same approach."""
    idx = np.flatnonzero(np.asarray(d, float) < below_m)   # inf / nan (no obstacle) never count
    if idx.size == 0:
        return 0
    t = np.asarray(t, float)
    breaks = np.flatnonzero(np.diff(idx) > 1)                # the gaps between stretches of samples
    gaps = t[idx[breaks + 1]] - t[idx[breaks]]               # last sample below -> first sample below again
    return 1 + int(np.sum(gaps >= merge_s))


def derive(truth: dict[str, Any], metrics: dict[str, Any], obstacles: Sequence[dict[str, Any]],
           workspace: tuple[Sequence[float], Sequence[float]], pass_plane_x: float | None = None) -> dict[str, Any]:
    """The eval.json figures of one run (see the module docstring)."""
    traj = truth.get("trajectory") or []
    res: dict[str, Any] = {"samples": len(traj)}
    if not traj:
        return res
    t = np.array([r["t_s"] for r in traj], float)
    pq = np.array([r["pos_enu_m"] for r in traj], float)
    pl = np.array([r["payload_pos_enu_m"] for r in traj], float)
    u = np.array([r["u"] for r in traj], float)
    t0 = metrics.get("mission_start_s")
    if t0 is None:
        t0 = metrics.get("bridge_mission_start_s")
    if t0 is None:
        return res
    t_end = metrics.get("mission_end_s") or float(t[-1])
    w = (t >= t0 - 1e-9) & (t <= t_end + 1e-9)
    if not np.any(w):
        return res
    tw, pqw, plw, uw = t[w], pq[w], pl[w], u[w]
    cable = plw - pqw
    length = np.linalg.norm(cable, axis=1)
    swing = np.degrees(np.arccos(np.clip(-cable[:, 2] / np.maximum(length, 1e-9), -1.0, 1.0)))
    theta = np.degrees(np.arctan2(cable[:, 0], -cable[:, 2]))   # about y: payload ahead (+x) of the quad
    phi = np.degrees(np.arctan2(cable[:, 1], -cable[:, 2]))     # about x: payload to the side (+y)
    res.update(swing_max_deg=float(swing.max()), pitch_max_deg=float(np.degrees(np.abs(uw[:, 0]).max())),
               roll_max_deg=float(np.degrees(np.abs(uw[:, 1]).max())),
               climb_max_m_s=float(np.abs(uw[:, 2]).max()), mission_s=float(tw[-1] - tw[0]))
    reversals = command_reversals(np.degrees(uw[:, :2]))
    res.update(command_reversals=reversals,
               command_reversals_per_s=reversals / res["mission_s"] if res["mission_s"] > 0 else None)
    goal: Any = metrics.get("goal_enu_m")
    d_goal = np.linalg.norm(pqw - np.asarray(goal, float), axis=1) if goal is not None else None
    if d_goal is not None:
        res["final_distance_m"] = float(d_goal[-1])
        vel = np.array([r.get("vel_enu_m_s") or (math.nan,) * 3 for r, keep in zip(traj, w, strict=True) if keep],
                       float)
        if np.all(np.isfinite(vel)):
            slow = (np.linalg.norm(vel[:, :2], axis=1) < STALL_SPEED_M_S) & (d_goal > STALL_GOAL_M)
            res["longest_stall_s"] = longest_run_s(tw, slow)
        bstart = metrics.get("bridge_mission_start_s")
        if bstart is not None:
            from mavp.sim.metrics import time_to_goal

            res["time_to_goal_from_start_s"] = time_to_goal(tw, pqw, goal, float(bstart))
    lo, hi = np.asarray(workspace[0], float), np.asarray(workspace[1], float)
    out = np.zeros(len(tw), bool)
    for p in (pqw, plw):
        out |= np.any(p < lo - 1e-3, axis=1) | np.any(p > hi + 1e-3, axis=1)
    res["workspace_exits"] = _episodes(out)
    res["workspace_exit_s"] = float(np.sum(out) * np.median(np.diff(tw))) if len(tw) > 1 else 0.0
    # closest approach to the dynamic obstacles' S_o (thesis VI-B)
    sizes = {o["name"]: np.asarray(o.get("size_m", (0.5, 0.5, 1.8)), float) for o in obstacles
             if o.get("kind", "static") != "static"}
    recs = [r for r, keep in zip(traj, w, strict=True) if keep]
    centres = {name: np.array([r["obstacles"][name] for r in recs], float) for name in sizes
               if all(name in (r.get("obstacles") or {}) for r in recs)}
    closest = closest_approach_m(pqw, plw, centres, sizes)
    if sizes and np.isfinite(closest).any():
        res["min_ellipsoid_distance_m"] = float(closest.min())
        res["close_approaches"] = close_approaches(tw, closest)
        res["close_threshold_m"] = CLOSE_M
    if pass_plane_x is not None:
        static_cl = _static_clearance(pqw, plw, [o for o in obstacles if o.get("kind", "static") == "static"])
        res["passes"] = _passes(tw, pqw, pass_plane_x, metrics.get("collision_events") or [], static_cl)
    # 10 Hz series for the figures
    step = max(1, round(SERIES_PERIOD_S / max(float(np.median(np.diff(tw))), 1e-3))) if len(tw) > 1 else 1
    sl = slice(None, None, step)
    res["series"] = {
        "t_s": (tw[sl] - t0).round(3).tolist(),
        "d_goal_m": d_goal[sl].round(4).tolist() if d_goal is not None else None,
        "swing_theta_deg": theta[sl].round(3).tolist(), "swing_phi_deg": phi[sl].round(3).tolist(),
        "pitch_cmd_deg": np.degrees(uw[sl, 0]).round(3).tolist(),
        "roll_cmd_deg": np.degrees(uw[sl, 1]).round(3).tolist(),
        "closest_ellipsoid_m": [None if not math.isfinite(v) else round(float(v), 4) for v in closest[sl]],
        "x_m": pqw[sl, 0].round(3).tolist(),
    }
    return res


def _static_clearance(pq: np.ndarray, pl: np.ndarray, static: Sequence[dict[str, Any]],
                      r_q: float = 0.15, r_l: float = 0.09) -> np.ndarray:
    """Least metric clearance of the quadrotor and payload spheres (Bebop 2 radii) to the static cuboids."""
    best = np.full(len(pq), np.inf)
    for o in static:
        c, h = np.asarray(o["position_m"], float), 0.5 * np.asarray(o["size_m"], float)
        for p, r in ((pq, r_q), (pl, r_l)):
            q = np.abs(p - c) - h
            outside = np.linalg.norm(np.maximum(q, 0.0), axis=1)
            sd = np.where(outside > 0, outside, np.max(q, axis=1))
            best = np.minimum(best, sd - r)
    return best


def _passes(t: np.ndarray, pq: np.ndarray, x_plane: float, collisions: list[dict[str, Any]],
            static_cl: np.ndarray) -> list[dict[str, Any]]:
    """Crossings of x = x_plane by the quadrotor; each pass spans the midpoints to its neighbours."""
    side = np.sign(pq[:, 0] - x_plane)
    for i in range(1, len(side)):  # a sample exactly on the plane keeps the side it came from
        if side[i] == 0:
            side[i] = side[i - 1]
    idx = [i for i in range(1, len(side)) if side[i] != 0 and side[i - 1] != 0 and side[i] != side[i - 1]]
    times = [float(t[i]) for i in idx]
    out = []
    for k, (i, tc) in enumerate(zip(idx, times, strict=True)):
        a = 0.5 * (times[k - 1] + tc) if k > 0 else float(t[0])
        b = 0.5 * (tc + times[k + 1]) if k + 1 < len(times) else float(t[-1])
        hits = [c for c in collisions if c.get("kind") == "static"
                and c["t_s"] <= b and (c.get("end_s") is None or c["end_s"] >= a)]
        m = (t >= a) & (t <= b)
        cl = float(static_cl[m].min()) if np.any(m) and np.isfinite(static_cl[m]).any() else None
        out.append({"t_s": tc, "direction": "+x" if side[i] > 0 else "-x", "z_m": float(pq[i, 2]),
                    "min_clearance_m": cl,
                    "contacts": len(hits), "worst_m": min((c["min_clearance_m"] for c in hits), default=None),
                    "success": not hits})
    return out
