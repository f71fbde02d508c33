"""The short report of a ``mavp sim`` run: ``DIR/report.md`` with a top/side view and distance to goal."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from mavp.sim.scenario import Scenario


def _fmt(v: Any, unit: str = "", nd: int = 2) -> str:
    if v is None:
        return "—"
    if isinstance(v, float):
        return f"{v:.{nd}f}{unit}"
    return f"{v}{unit}"


def _plot(out: Path, sc: Scenario, truth: dict[str, Any], metrics: dict[str, Any]) -> str | None:
    traj = truth.get("trajectory") or []
    if not traj:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = np.array([r["t_s"] for r in traj])
    p = np.array([r["pos_enu_m"] for r in traj])
    pl = np.array([r["payload_pos_enu_m"] for r in traj])
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.2))
    lo, hi = sc.workspace.min_m, sc.workspace.max_m
    for a, (i, j, name) in zip(ax[:2], ((0, 1, "top view (x, y)"), (0, 2, "side view (x, z)")), strict=True):
        a.plot(p[:, i], p[:, j], label="quadrotor")
        a.plot(pl[:, i], pl[:, j], label="payload", alpha=0.7)
        for o in sc.obstacles:
            if o.position_m is not None:
                c, s = o.position_m, o.size_m
                a.add_patch(plt.Rectangle((c[i] - s[i] / 2, c[j] - s[j] / 2), s[i], s[j], color="0.7", alpha=0.5))
        g = metrics.get("goal_enu_m")
        if g is not None:
            a.plot(g[i], g[j], "r*", ms=12, label="goal")
        a.set_xlim(lo[i], hi[i])
        a.set_ylim(lo[j], hi[j])
        a.set_aspect("equal")
        a.set_title(name)
        a.set_xlabel("x [m]")
        a.set_ylabel(("y" if j == 1 else "z") + " [m]")
    ax[0].legend(loc="upper left", fontsize=8)
    g = metrics.get("goal_enu_m")
    if g is not None:
        ax[2].plot(t, np.linalg.norm(p - np.asarray(g), axis=1))
        ax[2].axhline(0.2, color="r", ls="--", lw=0.8, label="0.2 m")
        t0 = metrics.get("mission_start_s")
        if t0 is not None:
            ax[2].axvline(t0, color="k", lw=0.8, label="mission start")
        ax[2].set_title("distance to goal")
        ax[2].set_xlabel("t [s]")
        ax[2].set_ylabel("[m]")
        ax[2].legend(fontsize=8)
    fig.tight_layout()
    name = "flight.png"
    fig.savefig(out / name, dpi=90)
    plt.close(fig)
    return name


def _count(n: int | None) -> str:
    return "unknown (no truth record)" if n is None else str(n)


def write_report(out: Path, sc: Scenario, metrics: dict[str, Any]) -> Path:
    truth_path = out / "truth.json"
    truth = json.loads(truth_path.read_text()) if truth_path.exists() else {}
    png = _plot(out, sc, truth, metrics)
    mc = metrics["min_clearance_m"]
    lines = [
        f"# `mavp sim` report: {sc.name}", "", sc.description, "",
        f"- outcome: **{metrics.get('outcome')}**, seed {metrics['seed']}, "
        f"{'lock-step' if metrics['lockstep'] else 'real time'}, {_fmt(metrics.get('sim_time_s'), ' s')} simulated "
        f"in {_fmt(metrics.get('wall_time_s'), ' s')} wall",
        f"- reached goal: **{metrics['reached_goal']}**, time to goal {_fmt(metrics['time_to_goal_s'], ' s')}, "
        f"path length {_fmt(metrics['path_length_m'], ' m')}",
        f"- collisions: **{_count(metrics['collisions'])}**, workspace breaches: "
        f"**{_count(metrics['workspace_breaches'])}**", "",
        "| body | min clearance to people [m] | to static obstacles [m] |", "| --- | --- | --- |",
    ]
    for body in ("quad", "payload", "cable"):
        lines.append(f"| {body} | {_fmt(mc[body]['people'])} | {_fmt(mc[body]['static'])} |")
    pl, lp, lat = metrics["planner"], metrics["loop"], metrics["latency_ms"]
    lines += [
        "", "| timing | median | p99 | max / count |", "| --- | --- | --- | --- |",
        f"| planner solve [ms] | {_fmt(pl.get('median_ms'))} | {_fmt(pl.get('p99_ms'))} | "
        f"{_fmt(pl.get('max_ms'))} (failures {pl.get('failures')}) |",
        f"| control loop [ms] | {_fmt(lp.get('median_ms'))} | {_fmt(lp.get('p99_ms'))} | "
        f"deadline misses {lp.get('deadline_misses')} |",
        f"| mocap -> setpoint latency [ms] | {_fmt(lat.get('median'))} | {_fmt(lat.get('p99'))} | |", "",
    ]
    if png:
        lines += [f"![flight]({png})", ""]
    lines += ["## Events", ""]
    lines += [f"- t = {_fmt(e['t_s'])} s: {e['text']}" for e in metrics.get("events", [])[:60]]
    lines += ["", "Files: `metrics.json`, `onboard.mcap`, `ground.mcap` (open in Foxglove), `truth.json`, "
              "`config/` (the three processes' configs), `*.out` (their output).", ""]
    path = out / "report.md"
    path.write_text("\n".join(lines))
    return path
