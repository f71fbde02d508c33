"""``DIR/report.md`` (markdown + the PNGs beside it, viewable on GitHub) and ``DIR/summary.json``.

The report prints the analysis' numbers (:mod:`mavp.review.analysis`) with fixed formats: times in ms with
three decimals (``solve time [ms]: median 3.008, p99 ...``), distances in metres with three decimals.
``summary.json`` holds the same numbers unrounded, for scripts and tests.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from mavp.flightlog import jsonable
from mavp.review.analysis import analyse, time_origin
from mavp.review.figures import write_figures
from mavp.review.load import FlightData


def fmt(v: Any, nd: int = 3, unit: str = "") -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "—"
    if isinstance(v, float):
        return f"{v:.{nd}f}{unit}"
    return f"{v}{unit}"


def _stats_line(s: dict[str, Any], nd: int = 3) -> str:
    return f"median {fmt(s['median'], nd)}, p99 {fmt(s['p99'], nd)}, max {fmt(s['max'], nd)}"


def _pct(v: float | None) -> str:
    return "—" if v is None else f"{100 * v:.1f} %"


def _section(lines: list[str], title: str, png: str, bullets: list[str]) -> None:
    lines += [f"## {title}", "", f"![{title}]({png})", ""]
    lines += [f"- {b}" for b in bullets]
    lines.append("")


def render(data: FlightData, an: dict[str, Any], figures: list[tuple[str, str]]) -> str:
    s = {k: v["summary"] for k, v in an.items()}
    g, sw, at, cl, pl, lp, ni, mc, tl = (s[k] for k in ("goal", "swing", "attitude", "clearance", "planner", "loop",
                                                         "nis", "mocap", "timeline"))
    inp = data.inputs
    t0 = time_origin(data)
    c = data.cycles
    lines = [f"# Flight review: `{inp.onboard}`", ""]
    lines += [f"- onboard log: `{inp.onboard}` ({c.n} control cycles, t = {fmt(float(c.t_s[0]) - t0, 2)} … "
              f"{fmt(float(c.t_s[-1]) - t0, 2)} s{'' if t0 == 0 else f', t0 = {t0:.3f} s mocap clock'})",
              f"- ground log: {f'`{inp.ground}`' if inp.ground else '— (none)'}; people sizes: "
              f"{data.people_size_source}",
              f"- truth: {f'`{inp.truth}` (simulator; dashed overlays)' if inp.truth else '— (none: a real flight)'}",
              f"- planner and vehicle: {data.config_source}; control rate {fmt(data.rate_hz, 1)} Hz",
              *[f"- note: {n}" for n in data.notes], ""]
    min_q = [v["quad"]["min_m"] for v in cl["people"].values() if v.get("quad")]
    min_l = [v["payload"]["min_m"] for v in cl["people"].values() if v.get("payload")]
    lines += ["| key figure | value |", "| --- | --- |",
              f"| flight states | {' → '.join(tl['states'])} |",
              f"| time to goal (estimate / truth) | {fmt(g['time_to_goal_s'], 2, ' s')} / "
              f"{fmt(g['time_to_goal_truth_s'], 2, ' s')} |",
              f"| min clearance quadrotor / payload to people | {fmt(min(min_q) if min_q else None, 3, ' m')} / "
              f"{fmt(min(min_l) if min_l else None, 3, ' m')} |",
              f"| solve time median / p99 (deadline) | {fmt(pl['solve_ms']['median'])} / "
              f"{fmt(pl['solve_ms']['p99'])} ms ({fmt(pl['deadline_ms'], 0)} ms) |",
              f"| planner failures / deadline misses | {pl['failures']} / {lp['deadline_misses']} |",
              f"| NIS inside the 95 % χ²(5) band | {_pct(ni['inside_band_fraction'])} |",
              f"| mocap dropouts / longest gap | {mc.get('dropouts', '—')} / "
              f"{fmt(mc.get('longest_gap_ms'), 1, ' ms')} |",
              f"| failsafe events | {len(tl['failsafes'])} |", ""]
    bullets: dict[str, list[str]] = {
        "paths.png": [f"goal {g['goal_enu_m']} ({g['goals']} goal(s)); people: {', '.join(data.people) or 'none'}; "
                      "shaded cuboids: each person at the quadrotor's closest approach"],
        "goal_distance.png": [
            f"mission from t = {fmt(g['mission_start_s'], 2, ' s')} (-> nmpc) to {fmt(g['mission_end_s'], 2, ' s')}",
            f"time to goal (distance stays < 0.2 m): estimate {fmt(g['time_to_goal_s'], 2, ' s')}, truth "
            f"{fmt(g['time_to_goal_truth_s'], 2, ' s')}",
            f"distance at the mission end: {fmt(g['distance_at_mission_end_m'], 3, ' m')}"],
        "swing.png": [f"max |θ_l| {fmt(sw['max_theta_l_deg'], 1)}°, max |φ_l| {fmt(sw['max_phi_l_deg'], 1)}° over "
                      f"{sw['over']}; bound ±{sw['limit_deg']:g}°, {sw['cycles_beyond_limit']} cycles beyond"],
        "attitude.png": [
            f"max |pitch cmd| {fmt(at['max_pitch_cmd_deg'], 2)}°, max |roll cmd| {fmt(at['max_roll_cmd_deg'], 2)}° "
            f"(limit {at['tilt_limit_deg']:g}°), max |climb cmd| {fmt(at['max_climb_cmd_m_s'], 2, ' m/s')}",
            f"commands at the tilt limit: {_pct(at['tilt_saturated_fraction'])} of the setpoints sent",
            f"RMS(mocap − input model) in NMPC: pitch {fmt(at['rms_mocap_minus_model_deg']['pitch_deg'], 3)}°, "
            f"roll {fmt(at['rms_mocap_minus_model_deg']['roll_deg'], 3)}°",
            "autopilot-reported attitude: " + ("logged" if at["autopilot_attitude_logged"] else "not in this log")],
        "planner.png": [
            f"solve time [ms]: {_stats_line(pl['solve_ms'])} ({pl['solves']} solves); deadline "
            f"{fmt(pl['deadline_ms'], 1)} ms, {pl['over_deadline']} over",
            f"status counts: {pl['status_counts']}; failures (FALLBACK/NO_PLAN): {pl['failures']}; "
            f"max slack {fmt(pl['max_slack'], 6)}"],
        "loop.png": [
            f"cycle compute time [ms]: {_stats_line(lp['loop_ms'])}; deadline misses {lp['deadline_misses']}",
            f"wall-clock period jitter: std {fmt(lp['wall_period_jitter_ms']['std'], 3)} ms, p99 |jitter| "
            f"{fmt(lp['wall_period_jitter_ms']['p99_abs'], 3)} ms (in lock-step simulation the wall period is the "
            "simulator's pace)"],
        "nis.png": [
            f"{ni['n']} airborne cycles: mean {fmt(ni['mean'], 3)}, median {fmt(ni['median'], 3)} (E = 5); "
            f"inside [{ni['band_95'][0]:.3f}, {ni['band_95'][1]:.3f}]: {_pct(ni['inside_band_fraction'])}, "
            f"below {_pct(ni['below_band_fraction'])}, above {_pct(ni['above_band_fraction'])}",
            f"estimator unhealthy in {ni['unhealthy_cycles']} cycles; mostly below the band means the "
            "measurement noise is smaller than the filter assumes, above means it is larger or the model is off",
            *([f"cable length used: {fmt(ni['cable_length_m']['first_m'], 4, ' m')} at the start, "
               f"{fmt(ni['cable_length_m']['last_m'], 4, ' m')} at the end (measured online: estimation.cable)"]
              if ni.get("cable_length_m") else [])],
        "mocap.png": [
            f"/mocap/vehicle: {mc['frames']} frames, nominal {fmt(mc.get('nominal_rate_hz'), 1, ' Hz')}, "
            f"{mc.get('dropouts', 0)} dropouts (interval > 1.5 × nominal), longest gap "
            f"{fmt(mc.get('longest_gap_ms'), 1, ' ms')}, {mc.get('missing_frames_by_seq', 0)} frames missing by "
            f"frame_seq, {mc.get('out_of_order', 0)} out of order",
            f"end-to-end latency [ms]: {_stats_line(mc['latency_ms'])}; mocap age [ms]: "
            f"{_stats_line(mc['mocap_age_ms'])}"],
        "timeline.png": [f"time in state: {', '.join(f'{k} {v:.2f} s' for k, v in tl['time_in_state_s'].items())}",
                         f"autopilot modes (cycles): {tl['autopilot_modes']}"],
    }
    rows = ["| body | person | min clearance | at t | cycles in S_o | cycles in S_e |",
            "| --- | --- | --- | --- | --- | --- |"]
    for name, v in cl["people"].items():
        for body in ("quad", "payload"):
            b = v.get(body)
            if b:
                rows.append(f"| {body} | {name} | {fmt(b['min_m'], 3, ' m')} | {fmt(b['at_t_s'] - t0, 2, ' s')} | "
                            f"{b['cycles_inside_S_o']} | {b['cycles_inside_S_e']} |")
    truth_min = cl.get("truth_min_m")
    bullets["clearance.png"] = [
        f"limits: contact at 0, β_o = {cl['beta_o_m']:g} m (S_o), β_e = {cl['beta_e_m']:g} m (S_e); "
        "clearances from the estimate and the people's mocap poses",
        *(["truth minimum (simulator): " + ", ".join(f"{k} {fmt(v, 3, ' m')}" for k, v in truth_min.items())]
          if truth_min else []), "", *rows]
    for png, title in figures:
        _section(lines, title, png, bullets.get(png, []))
    lines += ["## Events", "", "Failsafe-looking events in bold (the numbers label the timeline).", "",
              "| # | t [s] | source | event |", "| --- | --- | --- | --- |"]
    fails = {(f["t_s"], f["text"]) for f in tl["failsafes"]}
    for k, (t, src, text) in enumerate(data.events, start=1):
        txt = text.replace("|", "\\|")
        txt = f"**{txt}**" if (t, text) in fails else txt
        lines.append(f"| {k} | {fmt(t - t0, 2)} | {src} | {txt} |")
    lines.append("")
    return "\n".join(lines)


def write_review(data: FlightData, out: str | Path) -> dict[str, Any]:
    """Analyse, draw, write ``report.md`` and ``summary.json`` into ``out``; returns the summary."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    an = analyse(data)
    figures = write_figures(data, an, out)
    (out / "report.md").write_text(render(data, an, figures), encoding="utf-8")
    summary = {"inputs": {k: None if v is None else str(v) for k, v in vars(data.inputs).items()},
               "figures": [f for f, _ in figures], "notes": data.notes,
               **{k: v["summary"] for k, v in an.items()}}
    (out / "summary.json").write_text(json.dumps(jsonable(summary), indent=1), encoding="utf-8")
    return summary
