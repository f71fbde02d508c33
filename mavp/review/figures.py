"""The review's figures (matplotlib, Agg): one PNG per section, written into the report directory.

Every function takes the loaded flight and the analysis (:func:`mavp.review.analysis.analyse`) and returns
the file name it wrote. Time axes are ``t_s - t0`` (mocap clock; t0 = 0 for a simulated clock). The
mission (mavp's "-> nmpc" to the landing) is shaded in light green wherever time is on the x axis.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from mavp.review.analysis import time_origin
from mavp.review.load import FlightData

DPI = 90
FIGURES: list[tuple[str, str]] = []   # (file name, title), filled by @figure in report order


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def figure(name: str, title: str) -> Callable[[Callable[..., Any]], Callable[..., str]]:
    def deco(fn: Callable[..., Any]) -> Callable[..., str]:
        def run(data: FlightData, an: dict[str, Any], out: Path) -> str:
            plt = _plt()
            fig = fn(data, an, plt)
            fig.suptitle(title, fontsize=11)
            fig.tight_layout()
            fig.savefig(out / name, dpi=DPI)
            plt.close(fig)
            return name
        FIGURES.append((name, title))
        run.__name__ = fn.__name__
        run.__doc__ = fn.__doc__
        return run
    return deco


def _t(data: FlightData) -> np.ndarray:
    return data.cycles.t_s - time_origin(data)


def _mission(ax: Any, data: FlightData, an: dict[str, Any]) -> None:
    g = an["goal"]["summary"]
    if g["mission_start_s"] is not None:
        t0 = time_origin(data)
        ax.axvspan(g["mission_start_s"] - t0, g["mission_end_s"] - t0, color="tab:green", alpha=0.07, lw=0)


def _xlabel(ax: Any, data: FlightData) -> None:
    t0 = time_origin(data)
    ax.set_xlabel("t [s]" if t0 == 0.0 else f"t − {t0:.3f} [s] (mocap clock)")


def _box(ax: Any, plt: Any, lo: Any, hi: Any, i: int, j: int, **kw: Any) -> None:
    ax.add_patch(plt.Rectangle((lo[i], lo[j]), hi[i] - lo[i], hi[j] - lo[j], fill=False, **kw))


@figure("paths.png", "Top and side views: quadrotor, payload, people and goal")
def paths(data: FlightData, an: dict[str, Any], plt: Any) -> Any:
    from mavp.review.analysis import positions

    pq, pl = positions(data)
    ws = data.planner.workspace
    fig, axes = plt.subplots(1, 2, figsize=(14, 4.6))
    truth = (data.truth or {}).get("trajectory") or []
    cl = an["clearance"]["summary"]["people"]
    for ax, (i, j, name) in zip(axes, ((0, 1, "top view (x, y)"), (0, 2, "side view (x, z)")), strict=True):
        _box(ax, plt, ws.min_enu_m, ws.max_enu_m, i, j, ls=":", color="0.5", label="workspace")
        ax.plot(pq[:, i], pq[:, j], color="tab:blue", lw=1.4, label="quadrotor (estimate)")
        ax.plot(pl[:, i], pl[:, j], color="tab:orange", lw=1.0, alpha=0.8, label="payload (estimate)")
        if truth:
            tq = np.array([r["pos_enu_m"] for r in truth])
            tl = np.array([r["payload_pos_enu_m"] for r in truth])
            ax.plot(tq[:, i], tq[:, j], "k--", lw=0.7, alpha=0.6, label="quadrotor (truth)")
            ax.plot(tl[:, i], tl[:, j], ":", color="0.3", lw=0.7, alpha=0.6, label="payload (truth)")
        for k, person in enumerate(data.people):
            ms = data.mocap[person]
            col = plt.cm.Dark2(k % 8)
            ax.plot(ms.pos_enu_m[:, i], ms.pos_enu_m[:, j], color=col, lw=1.0, alpha=0.8, label=person)
            size = data.people_sizes[person]
            at = (cl.get(person, {}).get("quad") or {}).get("at_t_s")
            if at is not None and ms.stamp_s.size:   # the person's cuboid at the closest approach
                c = ms.pos_enu_m[int(np.argmin(np.abs(ms.stamp_s - at)))]
                ax.add_patch(plt.Rectangle((c[i] - size[i] / 2, c[j] - size[j] / 2), size[i], size[j],
                                           color=col, alpha=0.25))
        goals = an["timeline"]["goals"]
        for n, (_, g) in enumerate(goals):
            ax.plot(g[i], g[j], "r*", ms=13, label="goal" if n == 0 else None)
        ok = np.isfinite(pq[:, 0])
        if np.any(ok):
            ax.plot(pq[ok][0, i], pq[ok][0, j], "o", color="tab:blue", ms=5, label="start")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(name, fontsize=10)
        ax.set_xlabel("x (east) [m]")
        ax.set_ylabel(("y (north)" if j == 1 else "z (up)") + " [m]")
        ax.grid(alpha=0.3)
    axes[1].legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
    return fig


@figure("goal_distance.png", "Distance to goal")
def goal_distance(data: FlightData, an: dict[str, Any], plt: Any) -> Any:
    from mavp.sim.metrics import GOAL_RADIUS_M

    fig, ax = plt.subplots(figsize=(10, 3.6))
    g = an["goal"]
    ax.plot(_t(data), g["d"], label="estimate")
    if g["truth_t"] is not None:
        ax.plot(g["truth_t"] - time_origin(data), g["truth_d"], "k--", lw=0.8, label="truth")
    ax.axhline(GOAL_RADIUS_M, color="r", ls="--", lw=0.8, label=f"{GOAL_RADIUS_M} m (reached)")
    ttg, t0 = g["summary"]["time_to_goal_s"], g["summary"]["mission_start_s"]
    if ttg is not None and t0 is not None:
        ax.axvline(t0 + ttg - time_origin(data), color="g", lw=0.8, label=f"time to goal {ttg:.2f} s")
    _mission(ax, data, an)
    ax.set_ylabel("|p_q − p_goal| [m]")
    _xlabel(ax, data)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return fig


@figure("swing.png", "Swing angles against the planner's bound")
def swing(data: FlightData, an: dict[str, Any], plt: Any) -> Any:
    s = an["swing"]
    fig, ax = plt.subplots(figsize=(10, 3.6))
    t = _t(data)
    ax.plot(t, s["theta_deg"], label="θ_l (about y)")
    ax.plot(t, s["phi_deg"], label="φ_l (about x)")
    for sign in (1, -1):
        ax.axhline(sign * s["limit_deg"], color="r", ls="--", lw=0.8,
                   label=f"±{s['limit_deg']:g}° (swing_angle_max_deg)" if sign > 0 else None)
    _mission(ax, data, an)
    lim = 1.15 * s["limit_deg"]
    ax.set_ylim(-lim, lim)
    ax.set_ylabel("[deg]")
    _xlabel(ax, data)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, ncol=3)
    return fig


@figure("attitude.png", "Commanded against achieved pitch, roll and climb rate")
def attitude(data: FlightData, an: dict[str, Any], plt: Any) -> Any:
    a = an["attitude"]
    t = _t(data)
    fig, axes = plt.subplots(3, 1, figsize=(10, 8), sharex=True)
    lim_deg = np.degrees(a["tilt_limit_rad"])
    for k, (ax, name) in enumerate(zip(axes[:2], ("pitch (model, +: towards +x)", "roll (model, +: towards −y)"),
                                       strict=True)):
        ax.step(t, np.degrees(a["cmd"][:, k]), where="post", color="k", lw=1.0, label="command")
        ax.plot(t, np.degrees(a["model"][:, k]), color="tab:blue", label="input model (estimate)")
        if a["mocap_t"] is not None:
            ax.plot(a["mocap_t"] - time_origin(data), np.degrees(a["mocap_tilt"][:, k]), color="tab:orange",
                    lw=0.8, alpha=0.8, label="mocap attitude")
        if a["has_autopilot"]:
            ax.plot(t, np.degrees(a["autopilot"][:, k]), color="tab:purple", lw=0.8, label="autopilot")
        for sign in (1, -1):
            ax.axhline(sign * lim_deg, color="r", ls="--", lw=0.7)
        ax.set_ylabel(f"{name.split()[0]} [deg]")
        ax.set_title(name, fontsize=9, loc="left")
    ax = axes[2]
    ax.step(t, a["cmd"][:, 2], where="post", color="k", lw=1.0, label="command")
    ax.plot(t, a["model"][:, 2], color="tab:blue", label="input model (estimate)")
    ax.plot(t, a["est_vz"], color="tab:green", lw=0.8, label="estimated ż_q")
    if a["has_autopilot"]:
        ax.plot(t, a["autopilot"][:, 2], color="tab:purple", lw=0.8, label="autopilot")
    for sign in (1, -1):
        ax.axhline(sign * a["climb_limit_m_s"], color="r", ls="--", lw=0.7, label="limit" if sign > 0 else None)
    ax.set_ylabel("climb rate [m/s]")
    for ax in axes:
        _mission(ax, data, an)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, ncol=4, loc="upper right")
    axes[2].legend(fontsize=7, ncol=5, loc="upper right")
    if not a["has_autopilot"]:
        axes[0].text(0.01, 0.04, "no autopilot attitude in this log", transform=axes[0].transAxes, fontsize=7,
                     color="0.4")
    _xlabel(axes[2], data)
    return fig


@figure("clearance.png", "Clearance to people against the limits")
def clearance(data: FlightData, an: dict[str, Any], plt: Any) -> Any:
    c = an["clearance"]
    t = _t(data)
    fig, axes = plt.subplots(2, 1, figsize=(10, 6.4), sharex=True)
    for k, (name, d) in enumerate(c["per_person"].items()):
        col = plt.cm.Dark2(k % 8)
        axes[0].plot(t, d["quad"], color=col, label=f"{name}: quadrotor")
        axes[0].plot(t, d["payload"], color=col, ls="--", label=f"{name}: payload")
        axes[1].plot(t, d["quad_S_o"], color=col, label=f"{name}: quadrotor in S_o")
        axes[1].plot(t, d["payload_S_o"], color=col, ls="--", label=f"{name}: payload in S_o")
        axes[1].plot(t, d["quad_S_e"], color=col, lw=0.7, alpha=0.6, label=f"{name}: quadrotor in S_e")
    axes[0].axhline(0.0, color="r", lw=1.0, label="contact")
    axes[0].axhline(c["beta_o_m"], color="r", ls="--", lw=0.8, label=f"β_o = {c['beta_o_m']:g} m")
    axes[0].axhline(c["beta_e_m"], color="orange", ls="--", lw=0.8, label=f"β_e = {c['beta_e_m']:g} m")
    axes[0].set_ylabel("metric clearance [m]")
    axes[0].set_title("distance to the person's cuboid minus the body radius", fontsize=9, loc="left")
    fin = [v for d in c["per_person"].values() for v in (d["quad"], d["payload"])]
    top = max((float(np.nanmax(v)) for v in fin if np.any(np.isfinite(v))), default=3.0)
    axes[0].set_ylim(-0.2, min(top * 1.05, 4.0) if top > 0 else 1.5)
    axes[1].axhline(0.0, color="r", lw=1.0, label="shell surface")
    axes[1].set_yscale("symlog", linthresh=1.0)
    axes[1].set_ylim(bottom=-1.05)
    axes[1].set_ylabel("quadric d_o (eq 16)")
    axes[1].set_title("planner's shells: d_o < 0 inside (S_o: β_o, S_e: β_e)", fontsize=9, loc="left")
    for ax in axes:
        _mission(ax, data, an)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=3, loc="upper right")
    if not c["per_person"]:
        axes[0].text(0.5, 0.5, "no people in the mocap log", ha="center", transform=axes[0].transAxes)
    _xlabel(axes[1], data)
    return fig


@figure("planner.png", "Planner: solve time against the deadline, status over time")
def planner(data: FlightData, an: dict[str, Any], plt: Any) -> Any:
    p = an["planner"]
    c = data.cycles
    sm = c.solve_ms[np.isfinite(c.solve_ms)]
    fig, axes = plt.subplots(1, 3, figsize=(15, 3.8), gridspec_kw={"width_ratios": [1, 1.4, 1.4]})
    dl = p["deadline_ms"]
    if sm.size:
        axes[0].hist(sm, bins=min(40, max(10, sm.size // 5)), color="tab:blue", alpha=0.8)
        axes[0].axvline(float(np.median(sm)), color="k", lw=1.0, label=f"median {np.median(sm):.2f} ms")
    axes[0].axvline(dl, color="r", ls="--", lw=1.0, label=f"deadline 1/rate = {dl:.0f} ms")
    axes[0].set_xlabel("solve time [ms]")
    axes[0].set_ylabel("solves")
    axes[0].legend(fontsize=7)
    t = _t(data)
    axes[1].plot(t, c.solve_ms, ".", ms=3)
    axes[1].axhline(dl, color="r", ls="--", lw=1.0)
    axes[1].set_ylabel("solve time [ms]")
    labels = sorted({s for s in c.plan_status if s is not None})
    ys = [labels.index(s) if s is not None else np.nan for s in c.plan_status]
    axes[2].plot(t, ys, "|", ms=10)
    axes[2].set_yticks(range(len(labels)), labels)
    axes[2].set_ylim(-0.5, max(len(labels), 1) - 0.5)
    axes[2].set_ylabel("status")
    for ax in axes[1:]:
        _mission(ax, data, an)
        _xlabel(ax, data)
        ax.grid(alpha=0.3)
    return fig


@figure("loop.png", "Control loop: compute time and period jitter")
def loop(data: FlightData, an: dict[str, Any], plt: Any) -> Any:
    lp = an["loop"]
    c = data.cycles
    t = _t(data)
    fig, axes = plt.subplots(1, 3, figsize=(15, 3.8))
    axes[0].plot(t, c.loop_ms, lw=0.8)
    axes[0].axhline(lp["period_ms"], color="r", ls="--", lw=1.0, label=f"period {lp['period_ms']:.0f} ms")
    axes[0].set_ylabel("cycle compute time [ms]")
    axes[0].legend(fontsize=7)
    axes[1].plot(t[1:], lp["wall_period_ms"], lw=0.8, label="wall clock")
    axes[1].plot(t[1:], lp["clock_period_ms"], lw=0.8, label="mocap clock")
    axes[1].axhline(lp["period_ms"], color="r", ls="--", lw=1.0)
    axes[1].set_ylabel("cycle interval [ms]")
    axes[1].legend(fontsize=7)
    for ax in axes[:2]:
        _mission(ax, data, an)
        _xlabel(ax, data)
        ax.grid(alpha=0.3)
    jit = lp["wall_period_ms"] - lp["period_ms"]
    jit = jit[np.isfinite(jit)]
    if jit.size:
        axes[2].hist(jit, bins=40, color="tab:gray")
    axes[2].set_xlabel("wall interval − period [ms]")
    axes[2].set_ylabel("cycles")
    return fig


@figure("nis.png", "Estimator NIS against the 95 % χ²(5) band")
def nis(data: FlightData, an: dict[str, Any], plt: Any) -> Any:
    n = an["nis"]
    lo, hi = n["band"]
    fig, ax = plt.subplots(figsize=(10, 3.6))
    t = _t(data)
    v = data.cycles.nis
    ax.axhspan(lo, hi, color="tab:green", alpha=0.15, label=f"95 % χ²(5): [{lo:.2f}, {hi:.2f}]")
    ax.axhline(5.0, color="tab:green", lw=0.8, label="E[NIS] = 5")
    ax.semilogy(t, np.where(v > 0, v, np.nan), ".", ms=3, color="tab:blue", label="NIS (last accepted frame)")
    unhealthy = ~data.cycles.healthy & np.all(np.isfinite(data.cycles.x), axis=1)
    if np.any(unhealthy):
        ax.plot(t[unhealthy], np.full(int(unhealthy.sum()), hi), "rx", label="estimator unhealthy")
    s = n["summary"]
    if s["inside_band_fraction"] is not None:
        ax.text(0.01, 0.04, f"airborne: {100 * s['inside_band_fraction']:.0f} % inside, "
                f"{100 * s['below_band_fraction']:.0f} % below, {100 * s['above_band_fraction']:.0f} % above",
                transform=ax.transAxes, fontsize=8)
    ax.set_ylabel("NIS")
    _xlabel(ax, data)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, loc="upper right")
    return fig


@figure("mocap.png", "Mocap: frame intervals, dropouts and latency")
def mocap(data: FlightData, an: dict[str, Any], plt: Any) -> Any:
    m = an["mocap"]
    t0 = time_origin(data)
    fig, axes = plt.subplots(1, 2, figsize=(15, 3.8))
    if m["stamp_t"] is not None:
        axes[0].plot(m["stamp_t"] - t0, m["stamp_dt_ms"], lw=0.7, label="/mocap/vehicle stamp interval")
        axes[0].axhline(m["nominal_ms"], color="k", ls=":", lw=0.8, label=f"nominal {m['nominal_ms']:.1f} ms")
        for n, (t, dt) in enumerate(m["gaps"]):
            axes[0].axvspan(t - t0, t - t0 + dt, color="r", alpha=0.3, label="dropout" if n == 0 else None)
    axes[0].set_ylabel("interval [ms]")
    axes[0].legend(fontsize=7)
    t = _t(data)
    axes[1].plot(t, data.cycles.latency_ms, ".", ms=3, label="end-to-end latency (capture → setpoint)")
    axes[1].plot(t, data.cycles.mocap_age_s * 1e3, lw=0.8, label="mocap age at the cycle")
    axes[1].set_ylabel("[ms]")
    axes[1].legend(fontsize=7)
    for ax in axes:
        _mission(ax, data, an)
        _xlabel(ax, data)
        ax.grid(alpha=0.3)
    return fig


@figure("timeline.png", "Timeline: flight states, autopilot modes, goals and events")
def timeline(data: FlightData, an: dict[str, Any], plt: Any) -> Any:
    tl = an["timeline"]
    c = data.cycles
    t = _t(data)
    t0 = time_origin(data)
    fig, ax = plt.subplots(figsize=(14, 4.8))
    states = list(dict.fromkeys(c.state))
    modes = list(dict.fromkeys(c.autopilot_mode))
    rows = [f"state: {s}" for s in states] + [f"mode: {m}" for m in modes]
    ax.step(t, [states.index(s) for s in c.state], where="post", color="tab:blue", lw=1.5)
    ax.step(t, [len(states) + modes.index(m) for m in c.autopilot_mode], where="post", color="tab:purple", lw=1.5)
    ax.set_yticks(range(len(rows)), rows, fontsize=8)
    fails = {(x[0], x[2]) for x in tl["failsafes"]}
    top = len(rows) - 0.5
    span = max(float(np.nanmax(t) - np.nanmin(t)), 1e-6)
    last_x, level = -np.inf, 0
    for k, (te, _, text) in enumerate(data.events, start=1):   # numbered as in the report's event table
        if not np.isfinite(te):
            continue
        x = te - t0
        level = level + 1 if x - last_x < 0.02 * span else 0
        last_x = x
        bad = (te, text) in fails
        ax.axvline(x, color="r" if bad else "0.6", lw=0.8 if bad else 0.5, ls="-" if bad else ":")
        ax.text(x, top + 0.35 + 0.45 * (level % 4), str(k), ha="center", va="bottom", fontsize=7,
                color="r" if bad else "0.25")
    for n, (tg, _) in enumerate(tl["goals"]):
        ax.plot(tg - t0, -0.4, "r*", ms=9, label="new goal" if n == 0 else None)
    ax.set_ylim(-0.8, top + 2.3)
    ax.text(0.0, 1.0, " event numbers: see the report's event table (red: failsafe)", transform=ax.transAxes,
            fontsize=7, va="bottom", color="0.3")
    _mission(ax, data, an)
    _xlabel(ax, data)
    ax.grid(alpha=0.3, axis="x")
    if tl["goals"]:
        ax.legend(fontsize=7, loc="lower right")
    return fig


def write_figures(data: FlightData, an: dict[str, Any], out: Path) -> list[tuple[str, str]]:
    """Every figure into ``out``; returns (file name, title) in report order."""
    fns = (paths, goal_distance, swing, attitude, clearance, planner, loop, nis, mocap, timeline)
    titles = dict(FIGURES)
    return [(name, titles[name]) for name in (fn(data, an, out) for fn in fns)]
