"""The numbers of a flight review, computed from :class:`mavp.review.load.FlightData` (no truth needed).

Conventions: times are on the mocap clock (the cycles' ``t_s``); positions ENU [m]; the estimate's state x
is :data:`onboard.model.layout.STATE_NAMES`. Each function returns plain arrays and a ``summary`` dict of
JSON-ready numbers (``summary.json``; NaN-free: unknown values are None).

* Attitude: the input model's pitch/roll/climb (article eq 2, :func:`onboard.model.outputs` on the logged
  estimate x and the command u) against the command; the mocap attitude's model tilt through its thrust
  axis (:func:`mavp.frames.model_tilt_from_thrust_axis_enu`); the autopilot's attitude when the log has
  ``autopilot_attitude_ned_rad`` (roll, pitch, yaw NED, :func:`mavp.frames.model_tilt_from_q_body_to_ned`).
* Clearance (SEED-NOTES erratum 8: report metres): the signed distance from the body centre to the person's
  cuboid minus the body radius (the quantity ``sim_bridge.clearance`` measures on the truth), so <= 0 is
  contact; and the planner's quadric d_o(p, S) = (p - p_o)^T Omega (p - p_o) - 1 (eq 16) of S_o and S_e,
  < 0 inside the shell.
* NIS: the 5-dof UKF NIS of the last accepted frame; a consistent filter keeps 95 % of it inside the
  two-sided chi^2(5) band [chi^2_0.025, chi^2_0.975] = [0.831, 12.83], mean 5.
"""

from __future__ import annotations

import math
from collections import Counter
from typing import Any

import numpy as np

from mavp.review.load import Cycles, FlightData, MocapSeries
from mavp.sim.metrics import FAILSAFE_WORDS, GOAL_RADIUS_M, time_to_goal
from onboard.model.layout import IDX, POS

NIS_DOF = 5
FAILED_STATUSES = ("FALLBACK", "NO_PLAN")
AIRBORNE_STATES = ("takeoff", "hover", "nmpc", "land")
ENDING_STATES = ("land", "landed", "idle", "pilot")


def chi2_band(dof: int = NIS_DOF, mass: float = 0.95) -> tuple[float, float]:
    from scipy.stats import chi2

    a = (1.0 - mass) / 2.0
    return float(chi2.ppf(a, dof)), float(chi2.ppf(1.0 - a, dof))


def _num(v: Any) -> float | None:
    try:
        f = float(v)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None


def _stats(a: np.ndarray) -> dict[str, float | None]:
    a = a[np.isfinite(a)]
    if a.size == 0:
        return {"median": None, "p99": None, "max": None, "mean": None, "n": 0}
    return {"median": float(np.median(a)), "p99": float(np.percentile(a, 99)), "max": float(a.max()),
            "mean": float(a.mean()), "n": int(a.size)}


def time_origin(data: FlightData) -> float:
    """0 for a simulated clock (small stamps), else the first cycle's stamp (a real mocap clock)."""
    t0 = float(np.nanmin(data.cycles.t_s))
    return 0.0 if t0 < 1e6 else t0


def mission_start(data: FlightData) -> float | None:
    for t, _, text in data.events:
        if "->nmpc" in text.replace(" ", "") and math.isfinite(t):
            return t
    for t, s in zip(data.cycles.t_s, data.cycles.state, strict=True):
        if s == "nmpc":
            return float(t)
    return None


def mission_end(data: FlightData) -> float:
    """The first cycle after the mission start in a landing/ground state (the landing is not judged)."""
    t0 = mission_start(data)
    c = data.cycles
    if t0 is not None:
        for t, s in zip(c.t_s, c.state, strict=True):
            if t > t0 and s in ENDING_STATES:
                return float(t)
    return float(c.t_s[-1])


def airborne(data: FlightData) -> np.ndarray:
    """Cycles with an estimate in an airborne state (statistics of swing and NIS use these)."""
    c = data.cycles
    return np.array([s in AIRBORNE_STATES for s in c.state]) & np.all(np.isfinite(c.x), axis=1)


def in_mission(data: FlightData) -> np.ndarray:
    """Cycles from the mission start (-> nmpc) to the mission end, with an estimate."""
    c = data.cycles
    t0 = mission_start(data)
    if t0 is None:
        return np.zeros(c.n, bool)
    return (c.t_s >= t0) & (c.t_s <= mission_end(data)) & np.all(np.isfinite(c.x), axis=1)


def positions(data: FlightData) -> tuple[np.ndarray, np.ndarray]:
    """Estimated quadrotor and payload positions per cycle (NaN without an estimate)."""
    from onboard.model import payload_position

    x = data.cycles.x
    pq = x[:, POS].copy()
    pl = np.full_like(pq, np.nan)
    ok = np.all(np.isfinite(x), axis=1)
    if np.any(ok):
        pl[ok] = payload_position(x[ok], data.vehicle)
    return pq, pl


def goal_distance(data: FlightData) -> dict[str, Any]:
    c = data.cycles
    pq, _ = positions(data)
    d = np.linalg.norm(pq - c.goal_enu_m, axis=1)
    t0 = mission_start(data)
    has_goal = np.all(np.isfinite(c.goal_enu_m), axis=1)
    last_goal = c.goal_enu_m[has_goal][-1] if np.any(has_goal) else None
    ttg = None
    t_end = mission_end(data)
    ok = np.all(np.isfinite(pq), axis=1) & (c.t_s <= t_end + 1e-9)
    if t0 is not None and last_goal is not None and np.any(ok):
        ttg = time_to_goal(c.t_s[ok], pq[ok], last_goal, t0, GOAL_RADIUS_M)
    truth_t = truth_d = None
    truth_ttg = None
    traj = (data.truth or {}).get("trajectory") or []
    if traj and np.any(has_goal):
        truth_t = np.array([r["t_s"] for r in traj], float)
        tp = np.array([r["pos_enu_m"] for r in traj], float)
        idx = np.clip(np.searchsorted(c.t_s, truth_t, side="right") - 1, 0, c.n - 1)
        truth_d = np.linalg.norm(tp - c.goal_enu_m[idx], axis=1)
        keep = truth_t <= t_end + 1e-9
        if t0 is not None and last_goal is not None and np.any(keep):
            truth_ttg = time_to_goal(truth_t[keep], tp[keep], last_goal, t0, GOAL_RADIUS_M)
    fin = d[np.isfinite(d) & (c.t_s <= t_end + 1e-9)]
    return {"d": d, "truth_t": truth_t, "truth_d": truth_d, "summary": {
        "mission_start_s": t0, "mission_end_s": t_end, "time_to_goal_s": ttg, "time_to_goal_truth_s": truth_ttg,
        "distance_at_mission_end_m": float(fin[-1]) if fin.size else None, "goal_enu_m": None if last_goal is None
        else [float(v) for v in last_goal], "goals": len(set(c.goal_id[has_goal].tolist()))}}


def swing(data: FlightData) -> dict[str, Any]:
    x = data.cycles.x
    th = np.degrees(x[:, IDX["theta_l_rad"]])
    ph = np.degrees(x[:, IDX["phi_l_rad"]])
    lim = float(data.planner.limits.swing_angle_max_deg)
    air = in_mission(data)

    def mx(a: np.ndarray) -> float | None:
        a = np.abs(a[air & np.isfinite(a)])
        return float(a.max()) if a.size else None

    return {"theta_deg": th, "phi_deg": ph, "limit_deg": lim, "summary": {
        "max_theta_l_deg": mx(th), "max_phi_l_deg": mx(ph), "limit_deg": lim,
        "cycles_beyond_limit": int(np.sum(air & ((np.abs(th) > lim) | (np.abs(ph) > lim)))),
        "over": "the mission (mission start to the landing)"}}


def _mocap_tilt(ms: MocapSeries) -> tuple[np.ndarray, np.ndarray]:
    """(stamp_s, (m, 2) model pitch, roll [rad]) of the vehicle's mocap attitude (thrust axis R(q) e_z)."""
    from mavp.frames import model_tilt_from_thrust_axis_enu, quat_to_rotmat

    ok = np.all(np.isfinite(ms.q_wxyz), axis=1)
    out = np.full((ms.stamp_s.size, 2), np.nan)
    for i in np.nonzero(ok)[0]:
        d = quat_to_rotmat(ms.q_wxyz[i]) @ np.array([0.0, 0.0, 1.0])
        out[i] = model_tilt_from_thrust_axis_enu(d)
    return ms.stamp_s, out


def attitude(data: FlightData) -> dict[str, Any]:
    """Commanded, model-estimated, mocap-measured and autopilot-reported pitch, roll [rad], climb [m/s]."""
    from mavp.frames import model_tilt_from_q_body_to_ned, quat_from_euler
    from onboard.model import outputs

    c = data.cycles
    model = np.full((c.n, 3), np.nan)
    for i in range(c.n):
        if np.all(np.isfinite(c.x[i])):
            u = c.setpoint[i] if np.all(np.isfinite(c.setpoint[i])) else np.zeros(3)
            o = outputs(c.x[i], u, data.vehicle)
            model[i] = (o["pitch_rad"], o["roll_rad"], o["climb_rate_m_s"])
    est_vz = c.x[:, IDX["vz_q_m_s"]]
    ap = np.full((c.n, 3), np.nan)
    has_ap = bool(np.any(np.all(np.isfinite(c.autopilot_attitude_ned_rad), axis=1)))
    for j in np.nonzero(np.all(np.isfinite(c.autopilot_attitude_ned_rad), axis=1))[0]:
        r, p, y = c.autopilot_attitude_ned_rad[j]
        pm, rm, _ = model_tilt_from_q_body_to_ned(quat_from_euler(r, p, y))
        ap[j, :2] = (pm, rm)
    ap[:, 2] = -c.autopilot_vel_ned_m_s[:, 2]
    mt = mtilt = None
    rms: dict[str, float | None] = {"pitch_deg": None, "roll_deg": None}
    if "vehicle" in data.mocap:
        mt, mtilt = _mocap_tilt(data.mocap["vehicle"])
        ok = np.all(np.isfinite(mtilt), axis=1)
        if np.sum(ok) > 1:
            for k, name in ((0, "pitch_deg"), (1, "roll_deg")):
                at = np.interp(c.t_s, mt[ok], mtilt[ok, k], left=np.nan, right=np.nan)
                e = np.degrees(at - model[:, k])
                e = e[np.isfinite(e) & np.array([s == "nmpc" for s in c.state])]
                rms[name] = float(np.sqrt(np.mean(e * e))) if e.size else None
    lim = math.radians(data.planner.limits.tilt_max_deg)
    sp = c.setpoint
    sent = np.all(np.isfinite(sp), axis=1)
    sat = (np.abs(sp[:, 0]) >= lim - 1e-6) | (np.abs(sp[:, 1]) >= lim - 1e-6)

    def mx(a: np.ndarray, deg: bool = True) -> float | None:
        a = np.abs(a[np.isfinite(a)])
        return (float(np.degrees(a.max())) if deg else float(a.max())) if a.size else None

    return {"cmd": sp, "model": model, "est_vz": est_vz, "autopilot": ap, "has_autopilot": has_ap,
            "mocap_t": mt, "mocap_tilt": mtilt, "tilt_limit_rad": lim,
            "climb_limit_m_s": float(data.planner.limits.climb_rate_max_m_s), "summary": {
                "max_pitch_cmd_deg": mx(sp[:, 0]), "max_roll_cmd_deg": mx(sp[:, 1]),
                "max_climb_cmd_m_s": mx(sp[:, 2], deg=False),
                "tilt_limit_deg": float(data.planner.limits.tilt_max_deg),
                "tilt_saturated_fraction": float(np.mean(sat[sent])) if np.any(sent) else None,
                "rms_mocap_minus_model_deg": rms, "autopilot_attitude_logged": has_ap}}


def interp_person(ms: MocapSeries, t: np.ndarray, max_gap_s: float = 0.5) -> np.ndarray:
    out = np.full((t.size, 3), np.nan)
    ok = np.all(np.isfinite(ms.pos_enu_m), axis=1)
    st, p = ms.stamp_s[ok], ms.pos_enu_m[ok]
    if st.size == 0:
        return out
    order = np.argsort(st)
    st, p = st[order], p[order]
    for k in range(3):
        out[:, k] = np.interp(t, st, p[:, k])
    j = np.clip(np.searchsorted(st, t), 0, st.size - 1)
    near = np.minimum(np.abs(st[j] - t), np.abs(st[np.maximum(j - 1, 0)] - t))
    out[(near > max_gap_s) | (t < st[0] - max_gap_s) | (t > st[-1] + max_gap_s)] = np.nan
    return out


def box_signed_distance(p: np.ndarray, center: np.ndarray, size: np.ndarray) -> np.ndarray:
    """Row-wise signed distance to an axis-aligned box (> 0 outside, the depth < 0 inside)."""
    q = np.abs(p - center) - np.asarray(size) / 2.0
    outside = np.linalg.norm(np.maximum(q, 0.0), axis=-1)
    return np.where(outside > 0.0, outside, np.max(q, axis=-1))


def clearance(data: FlightData) -> dict[str, Any]:
    """Per person: metric clearance of quadrotor and payload [m], and the quadrics of S_o, S_e."""
    from onboard.model.geometry import ellipsoid_axes_from_cuboid, quadric

    c = data.cycles
    pq, pl = positions(data)
    beta_o = float(data.planner.obstacles.buffer_for("person"))
    beta_e = float(data.planner.obstacles.expanded_for("person"))
    radii = {"quad": data.vehicle.quad_radius_m, "payload": data.vehicle.payload_radius_m}
    per: dict[str, dict[str, np.ndarray]] = {}
    summ: dict[str, Any] = {"beta_o_m": beta_o, "beta_e_m": beta_e, "people": {}}
    for name in data.people:
        size = np.asarray(data.people_sizes[name], float)
        pp = interp_person(data.mocap[name], c.t_s)
        ax_o, ax_e = ellipsoid_axes_from_cuboid(size, beta_o), ellipsoid_axes_from_cuboid(size, beta_e)
        d: dict[str, np.ndarray] = {}
        s: dict[str, Any] = {"size_m": [float(v) for v in size]}
        for body, p in (("quad", pq), ("payload", pl)):
            d[body] = box_signed_distance(p, pp, size) - radii[body]
            d[f"{body}_S_o"] = np.asarray(quadric(p, pp, ax_o), float)
            d[f"{body}_S_e"] = np.asarray(quadric(p, pp, ax_e), float)
            fin = np.isfinite(d[body])
            if np.any(fin):
                i = int(np.nanargmin(np.where(fin, d[body], np.inf)))
                s[body] = {"min_m": float(d[body][i]), "at_t_s": float(c.t_s[i]),
                           "cycles_inside_S_o": int(np.sum(d[f"{body}_S_o"] < 0)),
                           "cycles_inside_S_e": int(np.sum(d[f"{body}_S_e"] < 0))}
            else:
                s[body] = None
        per[name] = d
        summ["people"][name] = s
    mins = (data.truth or {}).get("clearance", {}).get("min_clearance_m") if data.truth else None
    if mins:
        summ["truth_min_m"] = {b: _num((mins.get(b) or {}).get("dynamic")) for b in ("quad", "payload", "cable")}
    return {"per_person": per, "beta_o_m": beta_o, "beta_e_m": beta_e, "summary": summ}


def planner(data: FlightData) -> dict[str, Any]:
    c = data.cycles
    deadline_ms = 1e3 / data.rate_hz
    ran = np.isfinite(c.solve_ms)
    counts = Counter(s for s in c.plan_status if s is not None)
    sm = c.solve_ms[ran]
    st = _stats(c.solve_ms)
    slack = c.max_slack[np.isfinite(c.max_slack)]
    return {"deadline_ms": deadline_ms, "summary": {
        "solves": int(ran.sum()), "solve_ms": st, "deadline_ms": deadline_ms,
        "over_deadline": int(np.sum(sm > deadline_ms)), "status_counts": dict(sorted(counts.items())),
        "failures": int(sum(counts[s] for s in FAILED_STATUSES)),
        "max_slack": float(slack.max()) if slack.size else None}}


def loop(data: FlightData) -> dict[str, Any]:
    c = data.cycles
    period = 1.0 / data.rate_hz
    dw = np.diff(c.wall_unix_s) * 1e3
    dt = np.diff(c.t_s) * 1e3
    jit = dw - period * 1e3
    jit = jit[np.isfinite(jit)]
    summary_misses = (data.summary or {}).get("deadline_misses")
    dm = c.deadline_misses[np.isfinite(c.deadline_misses)]
    return {"wall_period_ms": dw, "clock_period_ms": dt, "period_ms": period * 1e3, "summary": {
        "cycles": c.n, "loop_ms": _stats(c.loop_ms), "period_ms": period * 1e3,
        "deadline_misses": int(summary_misses if summary_misses is not None else (dm.max() if dm.size else 0)),
        "wall_period_jitter_ms": {"std": float(np.std(jit)) if jit.size else None,
                                  "p99_abs": float(np.percentile(np.abs(jit), 99)) if jit.size else None},
        "clock_period_ms": _stats(dt)}}


def nis(data: FlightData) -> dict[str, Any]:
    c = data.cycles
    lo, hi = chi2_band()
    v = c.nis[np.isfinite(c.nis) & airborne(data)]
    inside = (v >= lo) & (v <= hi)
    return {"band": (lo, hi), "summary": {
        "dof": NIS_DOF, "band_95": [lo, hi], "n": int(v.size), "over": "airborne cycles",
        "mean": float(v.mean()) if v.size else None, "median": float(np.median(v)) if v.size else None,
        "inside_band_fraction": float(inside.mean()) if v.size else None,
        "above_band_fraction": float(np.mean(v > hi)) if v.size else None,
        "below_band_fraction": float(np.mean(v < lo)) if v.size else None,
        "unhealthy_cycles": int(np.sum(~c.healthy & np.all(np.isfinite(c.x), axis=1))),
        "cable_length_m": _cable(c)}}


def _cable(c: Cycles) -> dict[str, float] | None:
    """The estimator's cable length: first and last value logged (they differ once it has been measured)."""
    v = c.cable_length_m[np.isfinite(c.cable_length_m)]
    return {"first_m": float(v[0]), "last_m": float(v[-1])} if v.size else None


def mocap(data: FlightData, gap_factor: float = 1.5) -> dict[str, Any]:
    """Dropouts of the vehicle's mocap stream: stamp intervals > ``gap_factor`` x the nominal (median)."""
    c = data.cycles
    ms = data.mocap.get("vehicle")
    out: dict[str, Any] = {"stamp_t": None, "stamp_dt_ms": None, "gaps": [], "summary": {
        "frames": 0, "latency_ms": _stats(c.latency_ms), "mocap_age_ms": _stats(c.mocap_age_s * 1e3)}}
    if ms is None or ms.stamp_s.size < 2:
        return out
    dts = np.diff(ms.stamp_s)
    nominal = float(np.median(dts[dts > 0])) if np.any(dts > 0) else math.nan
    gaps = [(float(ms.stamp_s[i]), float(dts[i])) for i in np.nonzero(dts > gap_factor * nominal)[0]]
    seq = np.diff(ms.frame_seq)
    out.update(stamp_t=ms.stamp_s[1:], stamp_dt_ms=dts * 1e3, gaps=gaps, nominal_ms=nominal * 1e3)
    out["summary"].update({
        "frames": int(ms.stamp_s.size), "nominal_rate_hz": 1.0 / nominal if nominal > 0 else None,
        "dropouts": len(gaps), "longest_gap_ms": max((g[1] for g in gaps), default=0.0) * 1e3,
        "missing_frames_by_seq": int(np.sum(np.maximum(seq - 1, 0))),
        "out_of_order": int(np.sum(dts <= 0))})
    return out


def timeline(data: FlightData) -> dict[str, Any]:
    """State segments, goal changes, events and the failsafe-looking ones among them."""
    c = data.cycles
    segs: list[tuple[float, float, str]] = []
    for t, s in zip(c.t_s, c.state, strict=True):
        if segs and segs[-1][2] == s:
            segs[-1] = (segs[-1][0], float(t), s)
        else:
            segs.append((float(t), float(t), s))
    goals: list[tuple[float, list[float]]] = []
    last = None
    for t, gid, g in zip(c.t_s, c.goal_id, c.goal_enu_m, strict=True):
        if np.all(np.isfinite(g)) and gid != last:
            last = gid
            goals.append((float(t), [float(v) for v in g]))
    failsafes = [(t, s, x) for t, s, x in data.events if any(w in x for w in FAILSAFE_WORDS)]
    modes = Counter(c.autopilot_mode)
    time_in: dict[str, float] = {}
    for a, b, s in segs:
        time_in[s] = time_in.get(s, 0.0) + (b - a)
    return {"segments": segs, "goals": goals, "failsafes": failsafes, "summary": {
        "states": [s for _, _, s in segs], "time_in_state_s": time_in, "events": len(data.events),
        "failsafes": [{"t_s": t, "text": x} for t, _, x in failsafes],
        "goal_changes": len(goals), "autopilot_modes": dict(modes)}}


def analyse(data: FlightData) -> dict[str, Any]:
    """Every analysis, keyed by section; ``result[k]["summary"]`` are the report's numbers."""
    return {"goal": goal_distance(data), "swing": swing(data), "attitude": attitude(data),
            "clearance": clearance(data), "planner": planner(data), "loop": loop(data), "nis": nis(data),
            "mocap": mocap(data), "timeline": timeline(data)}
