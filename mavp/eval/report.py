"""``DIR/report.md`` of a campaign: our numbers beside the thesis', the targets met or not, PNG figures.

Also ``DIR/summary.json``: the per-group statistics (:func:`mavp.eval.aggregate.summarise`) and verdicts.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mavp.eval import derive, figures, thesis
from mavp.eval.aggregate import Group, collided, fmt, group_rows, load_rows, markdown_table, summarise
from mavp.eval.campaign import Campaign
from mavp.eval.thesis import Verdict

SUMMARY_COLUMNS = (
    ("case", "case"), ("variant", "plant"), ("runs", "runs"), ("reached", "reached goal"),
    ("runs_with_collision", "runs w/ collision"), ("runs_with_workspace_exit", "runs w/ workspace exit"),
    ("workspace_breaches", "truth breach episodes"), ("aborted", "aborted"),
    ("time_to_goal_mean_s", "time-to-goal mean [s]"), ("time_to_goal_max_s", "max [s]"),
    ("solve_median_ms", "solve median [ms]"), ("solve_p99_ms", "solve p99 [ms]"),
    ("swing_max_deg", "max swing [deg]"), ("min_clearance_people_m", "min clearance people [m]"),
    ("min_clearance_static_m", "min clearance static [m]"), ("min_ellipsoid_distance_m", "min dist. to S_o [m]"),
)


def _verdicts_table(vs: Sequence[Verdict]) -> str:
    rows = [{"target": v.target, "ours": v.ours, "met": v.mark} for v in vs]
    return markdown_table(rows, (("target", "target"), ("ours", "ours"), ("met", "verdict")))


def _no_violation(groups: Sequence[Group], what: str) -> list[Verdict]:
    out = []
    for variant in ("nominal", "mismatch"):
        gs = [g for g in groups if g.variant == variant]
        if not gs:
            continue
        n = sum(g.n for g in gs)
        col = sum(sum(collided(r) for r in g.rows) for g in gs)
        ws = sum(sum(r["workspace_exits"] > 0 for r in g.rows) for g in gs)
        out.append(Verdict(f"{what}, {variant}: no collision, no workspace breach",
                           f"{col}/{n} runs collided, {ws}/{n} left the workspace", col == 0 and ws == 0))
    return out


def _study_v_a1(groups: list[Group], out: Path) -> tuple[str, list[Verdict]]:
    text = []
    for variant in ("nominal", "mismatch"):
        gs = [g for g in groups if g.variant == variant]
        if gs:
            f = figures.against(gs, "N", "steering", out / f"fig7_{variant}.png",
                                f"Fig. 7 rerun ({variant} plant): head-on swap against N")
            text.append(f"![Fig. 7, {variant}]({f.name})")
    big = [g for g in groups if int(g.values.get("N", 0)) >= thesis.HEAD_ON_MIN_N]
    vs = _no_violation(big, f"head-on, N >= {thesis.HEAD_ON_MIN_N}")
    text.append("Thesis (Fig. 7): solve time rises with N; low N collides or breaches the workspace; "
                "N = 18 chosen. Ours: see the table (per N, steering off/on).")
    return "\n\n".join(text), vs


def _study_v_a2(groups: list[Group], out: Path, wall: float | None) -> tuple[str, list[Verdict]]:
    text = []
    for variant in ("nominal", "mismatch"):
        gs = [g for g in groups if g.variant == variant]
        if gs and len({g.values.get("n_o") for g in gs}) > 1:
            f = figures.against(gs, "n_o", None, out / f"fig9_{variant}.png",
                                f"Fig. 9 rerun ({variant} plant): random movers")
            text.append(f"![Fig. 9, {variant}]({f.name})")
    vs = _no_violation(groups, "2..8 random movers")
    n8 = [g for g in groups if g.values.get("n_o") == 8]
    runs8 = sum(g.n for g in n8)
    # the target is about that campaign: not a part of one, nor one that also flies other counts (its wall time)
    if wall is not None and runs8 >= thesis.MOVERS8_RUNS and runs8 == sum(g.n for g in groups):
        vs.append(Verdict(f"the {runs8}-run 8-obstacle campaign under {thesis.MOVERS8_WALL_LIMIT_S / 60:.0f} min",
                          f"{wall / 60:.1f} min (whole campaign's wall time, 2 jobs)",
                          wall <= thesis.MOVERS8_WALL_LIMIT_S))
    text.append("Thesis (Fig. 9): no violations over 16 runs per n_o; solve time rises with n_o; one deadlock "
                "outlier at 6.")
    text.append(_goal_reach(groups))
    held = _held_up(groups)
    if held:
        text.append(held)
    return "\n\n".join(text), vs


STALLED_S = 3.0   # a run held up this long (eval.json's longest_stall_s) counts as stalled


def _held_up(groups: Sequence[Group]) -> str:
    """Of the runs that missed the goal, how many stalled (eval.json's longest_stall_s >= STALLED_S; the rest kept
    moving), and how often the commands reversed (command_reversals_per_s) in runs with a contact or a workspace
    exit against the others."""
    parts = []
    for variant in ("nominal", "mismatch"):
        rows = [r for g in groups if g.variant == variant for r in g.rows]
        missed_all = [r for r in rows if not r["reached_goal"]]
        missed = [r for r in missed_all if r.get("longest_stall_s") is not None]
        bad = [r["command_reversals_per_s"] for r in rows if r.get("command_reversals_per_s") is not None
               and (collided(r) or r["workspace_exits"] > 0)]
        good = [r["command_reversals_per_s"] for r in rows if r.get("command_reversals_per_s") is not None
                and not (collided(r) or r["workspace_exits"] > 0)]
        if not (missed or good or bad):
            continue
        stalled = sum(r["longest_stall_s"] >= STALLED_S for r in missed)
        held = (f"{stalled} of the {len(missed)} runs that missed the goal stalled" if missed
                else "stalls not recorded" if missed_all else "no run missed the goal")
        rev = ""
        if good:
            rev = (f", and the commands reversed {fmt(float(np.median(good)))}/s in the {len(good)} runs without "
                   "contact or exit")
            if bad:
                rev += f", {fmt(float(np.median(bad)))}/s in the {len(bad)} with one"
        parts.append(f"{variant}: {held}{rev}")
    defs = (f"Stalled: slower than {derive.STALL_SPEED_M_S:g} m/s more than {derive.STALL_GOAL_M:g} m from the goal "
            f"for {STALLED_S:g} s or more; a reversal: the pitch or the roll command changed by more than "
            f"{derive.REVERSAL_DEG:g} deg in one period (medians over runs).")
    return ("Held up or dodging: " + "; ".join(parts) + ". " + defs) if parts else ""


def _goal_reach(groups: Sequence[Group]) -> str:
    """How many runs of each n_o reached the goal, beside the thesis' Fig. 9 (every run did), and where fewer did."""
    parts = []
    for variant in ("nominal", "mismatch"):
        gs = [g for g in groups if g.variant == variant]
        if gs:
            parts.append(f"{variant} " + ", ".join(f"{g.count('reached_goal')}/{g.n} at n_o = {g.values.get('n_o')}"
                                                   for g in gs))
    short = [f"n_o = {g.values.get('n_o')} ({g.variant})" for g in groups if g.count("reached_goal") < g.n]
    verdict = ("Fewer than the thesis' at " + ", ".join(short) + " (the thesis gives neither its movers' size nor "
               "what they do at the walls; ours: configs/scenarios/many_movers.yaml)."
               if short else "As in the thesis.")
    return ("Runs that reached the goal (stayed within 0.2 m of it to the run's end; thesis, Fig. 9: every run, one "
            "late after a temporary deadlock): " + "; ".join(parts) + ". " + verdict)


def _study_v_b(groups: list[Group], out: Path) -> tuple[str, list[Verdict]]:
    rows: list[dict[str, Any]] = []
    vs: list[Verdict] = []
    for g in groups:
        task, method = g.values.get("task"), g.values.get("method")
        th: dict[str, Any] = thesis.table4_row(str(task), str(method))
        label = method if method is not None else ", ".join(  # another axis (mismatch_effects: effect=no_wind)
            f"{k}={v}" for k, v in g.values.items() if k not in ("task", "method") and v is not None) or None
        off = [float(r["offline_s"]) for r in g.rows if r.get("offline_s") is not None]
        build = [float(r["offline_build_s"]) for r in g.rows if r.get("offline_build_s") is not None]
        ttg = g.mean("time_to_goal_s")
        off_mean = sum(off) / len(off) if off else None
        rows.append({"task": task, "method": label, "variant": g.variant, "runs": g.n,
                     "reached": g.count("reached_goal"),
                     "offline": off_mean, "offline_build": sum(build) / len(build) if build else None, "ttg": ttg,
                     "total": (ttg or 0.0) + (off_mean or 0.0) if ttg is not None else None,
                     "th_off": th.get("offline_s"), "th_ttg": th.get("time_to_goal_s"),
                     "collided": sum(collided(r) for r in g.rows)})
        if method == "pregenerated" and th.get("offline_s") is not None and off_mean is not None:
            built = f", of it building the NLP {fmt(rows[-1]['offline_build'])} s" if build else ""
            vs.append(Verdict(f"Table IV pre-generated {task} ({g.variant}): off-line <= {th['offline_s']} s",
                              f"{fmt(off_mean)} s mean{built}", off_mean <= float(th["offline_s"])))
        if thesis.is_nmpc(method) and th:
            ok = ttg is not None and g.count("reached_goal") == g.n and ttg <= float(th["time_to_goal_s"])
            name = "NMPC" if method == "nmpc" else f"NMPC ({method})"
            vs.append(Verdict(f"Table IV {name} {task} ({g.variant}) <= {th['time_to_goal_s']} s",
                              f"{fmt(ttg)} s mean, {g.count('reached_goal')}/{g.n} reached", ok))
    for task in ("simple_task", "slalom_task"):
        for variant in ("nominal", "mismatch"):
            by = {r["method"]: r for r in rows if r["task"] == task and r["variant"] == variant}
            swings = [(k, label) for k, label in (("minimal_swing", "minimal swing"),
                                                  ("minimal_swing_horizon", "minimal swing, p_start = x_0"))
                      if k in by]
            if {"nmpc", "pregenerated"} <= set(by) and swings:
                for key, label in swings:
                    p, n, m = by["pregenerated"]["ttg"], by["nmpc"]["ttg"], by[key]["ttg"]
                    ordered = p is not None and n is not None and m is not None and bool(p < n < m)
                    vs.append(Verdict(f"baselines reproduced, {task} ({variant}): pre-generated < NMPC < {label}",
                                      f"{fmt(p)} / {fmt(n)} / {fmt(m)} s", ordered))
            elif "nmpc" in by:
                vs.append(Verdict(f"baselines reproduced, {task} ({variant})", "pre-generated not run", None))
    table = markdown_table(rows, (("task", "task"), ("method", "method"), ("variant", "plant"), ("runs", "runs"),
                                  ("reached", "reached"), ("collided", "runs w/ collision"),
                                  ("offline", "off-line [s]"), ("offline_build", "of it, building the NLP [s]"),
                                  ("ttg", "time-to-goal [s]"), ("total", "total [s]"),
                                  ("th_off", "thesis off-line [s]"), ("th_ttg", "thesis time-to-goal [s]")))
    return "### Table IV, rerun\n\n" + table, vs


def _study_v_c(groups: list[Group], out: Path) -> tuple[str, list[Verdict]]:
    rows: list[dict[str, Any]] = []
    text: list[str] = []
    vs: list[Verdict] = []
    for g in groups:
        stable = g.count("reached_goal") == g.n and not any(collided(r) for r in g.rows)
        rows.append({"dt": g.values.get("dt_s"), "lag": g.values.get("lag_s"), "variant": g.variant, "runs": g.n,
                     "reached": g.count("reached_goal"), "stable": stable, "ttg": g.mean("time_to_goal_s"),
                     "dist": g.max("final_distance_m"), "swing": g.max("swing_max_deg"),
                     "pitch": g.max("pitch_max_deg"), "roll": g.max("roll_max_deg")})
    text.append(markdown_table(rows, (("dt", "Δt [s]"), ("lag", "lag [s]"), ("variant", "plant"), ("runs", "runs"),
                                      ("reached", "reached"), ("stable", "stable"), ("ttg", "time-to-goal [s]"),
                                      ("dist", "final dist. max [m]"), ("swing", "max swing [deg]"),
                                      ("pitch", "max |pitch| [deg]"), ("roll", "max |roll| [deg]"))))
    for variant in ("nominal", "mismatch"):
        vrows = [r for r in rows if r["variant"] == variant]
        for key, axis, name, ok_at, th_bad in (("dt", "dt_s", "Δt", thesis.STABLE_DT_S, thesis.UNSTABLE_DT_S),
                                               ("lag", "lag_s", "lag", thesis.STABLE_LAG_S, thesis.UNSTABLE_LAG_S)):
            other, other_axis = ("lag", "lag_s") if key == "dt" else ("dt", "dt_s")
            if not vrows or any(r[key] is None for r in vrows):
                continue
            base_other = min(float(r[other]) for r in vrows)  # one axis at a time: the other at its first value
            sweep = sorted((r for r in vrows if abs(float(r[other]) - base_other) < 1e-9), key=lambda r: float(r[key]))
            at = [r for r in sweep if abs(float(r[key]) - ok_at) < 1e-6]
            broken = [float(r[key]) for r in sweep if not r["stable"]]
            where = f"first unstable at {name} = {broken[0]:g} s" if broken else "stable over the whole sweep"
            vs.append(Verdict(f"{variant}: stable at {name} = {ok_at:g} s (thesis: unstable at {th_bad:g} s)",
                              where, bool(at[0]["stable"]) if at else None))
            gs = sorted((g for g in groups if g.variant == variant
                         and abs(float(g.values.get(other_axis) or 0.0) - base_other) < 1e-9),
                        key=lambda g: float(g.values[axis]))
            fig_name = "K2" if key == "dt" else "K3"
            f = figures.series(gs, out / f"fig_{fig_name}_{variant}.png",
                               f"{'Fig. 12a/b, K-2' if key == 'dt' else 'Fig. 12c, K-3'} rerun ({variant}): "
                               f"{name} sweep",
                               axis, ((("d_goal_m",), "distance to goal [m]"),
                                      (("swing_theta_deg", "swing_phi_deg"), "swing θ_l, φ_l [deg]"),
                                      (("pitch_cmd_deg", "roll_cmd_deg"), "pitch, roll command [deg]")))
            text.append(f"![{name} sweep, {variant}]({f.name})")
    return "\n\n".join(text), vs


def _study_vi_a(groups: list[Group], out: Path) -> tuple[str, list[Verdict]]:
    rows: list[dict[str, Any]] = []
    vs: list[Verdict] = []
    for g in groups:
        expected = g.n * thesis.PASSES_PER_RUN
        ok = g.total("passes_succeeded")
        rows.append({"task": g.values.get("task"), "variant": g.variant, "runs": g.n, "passes": g.total("passes_total"),
                     "clean": g.total("passes_ok"), "ok": ok, "expected": expected,
                     "rate": ok / expected if expected else None,
                     "clear": g.min("min_clearance_static_m"), "swing": g.max("swing_max_deg")})
        if g.variant == "mismatch":
            vs.append(Verdict(f"{g.values.get('task')}: >= {thesis.AGILE_TARGET_SUCCESS:.0%} of passes succeed "
                              "(mismatch)",
                              f"{ok}/{expected} = {ok / expected:.0%}" if expected else "—",
                              bool(expected and ok / expected >= thesis.AGILE_TARGET_SUCCESS)))
    f = figures.pass_clearance(groups, out / "fig13.png", "Fig. 13 rerun: least clearance per pass")
    table = markdown_table(rows, (("task", "task"), ("variant", "plant"), ("runs", "runs"), ("passes", "crossings"),
                                  ("clean", "crossings without contact"), ("ok", "passes succeeded"),
                                  ("expected", "passes asked"),
                                  ("rate", "success rate"), ("clear", "min clearance [m]"),
                                  ("swing", "max swing [deg]")))
    note = (f"A pass succeeds when the vehicle crosses x = 0 without any contact (truth collision events); "
            f"{thesis.PASSES_PER_RUN} are asked per run, so a deadlock counts as failed passes; crossings beyond "
            f"them (an overshoot crossed back) add no success, and each crossing with a contact takes one away. "
            f"Thesis: {thesis.AGILE_REAL_SUCCESS:.0%} of 48 real flights succeeded.")
    return f"{table}\n\n{note}\n\n![Fig. 13]({f.name})", vs


def _study_vi_b1(groups: list[Group], out: Path) -> tuple[str, list[Verdict]]:
    rows = []
    for g in groups:
        task = str(g.values.get("task"))
        rows.append({"task": task, "variant": g.variant, "runs": g.n, "ours": g.min("min_ellipsoid_distance_m"),
                     "thesis": thesis.CROSSING_MIN_SEPARATION_M.get(task),
                     "collided": sum(collided(r) for r in g.rows),
                     "exits": sum(r["workspace_exits"] > 0 for r in g.rows), "ttg": g.mean("time_to_goal_s")})
    table = markdown_table(rows, (("task", "task"), ("variant", "plant"), ("runs", "runs"),
                                  ("ours", "min dist. to S_o, ours [m]"), ("thesis", "thesis [m]"),
                                  ("collided", "runs w/ collision"), ("exits", "runs w/ workspace exit"),
                                  ("ttg", "time-to-goal [s]")))
    return table, _no_violation(groups, "crossing")


def _study_vi_b2(groups: list[Group], out: Path) -> tuple[str, list[Verdict]]:
    vs: list[Verdict] = []
    rows: list[dict[str, Any]] = []
    limit = thesis.TWO_PEOPLE_MIN_FROM_LIMIT_M
    for g in groups:
        d = g.min("min_ellipsoid_distance_m")
        # the thesis' figure is one flight's least separation; ours the least over n runs, a stricter statistic,
        # so the table also says how many runs kept it and the median run's least separation
        minima = g.col("min_ellipsoid_distance_m")
        kept = sum(v >= limit for v in minima)
        # None: a run derived before they were counted, so the group's total is unknown
        approaches: list[int | None] = [r.get("close_approaches") for r in g.rows]
        close: int | None = None
        if approaches and all(n is not None for n in approaches):
            close = sum(int(n or 0) for n in approaches)
        loops = [v for r in g.rows for v in ((r.get("series_loop") or {}).get("loop_ms") or []) if v is not None]
        solves = [v for r in g.rows for v in ((r.get("series_loop") or {}).get("solve_ms") or []) if v is not None]
        lm = sum(loops) / len(loops) if loops else None
        sm = sum(solves) / len(solves) if solves else None
        rows.append({"case": g.case, "variant": g.variant, "runs": g.n, "mission": g.min("mission_s"), "d": d,
                     "d_med": g.median("min_ellipsoid_distance_m"), "kept": f"{kept}/{len(minima)}",
                     "close": close,
                     "collided": sum(collided(r) for r in g.rows), "loop": lm, "solve": sm,
                     "th_d": thesis.TWO_PEOPLE_MIN_FROM_LIMIT_M, "th_loop": thesis.LOOP_MEAN_MS,
                     "th_solve": thesis.SOLVE_MEAN_MS_N18_2OBS})
        who = "" if g.case == "base" else f"{g.case}, "
        vs.append(Verdict(f"{who}{g.variant}: min separation from the collision limit >= {limit} m, no collision",
                          f"{fmt(d)} m ({kept} of {len(minima)} runs >= {limit} m), {rows[-1]['collided']} runs "
                          f"collided", d is not None and d >= limit and rows[-1]["collided"] == 0))
    table = markdown_table(rows, (("case", "case"), ("variant", "plant"), ("runs", "runs"), ("mission", "flown [s]"),
                                  ("d", "min dist. to S_o [m]"), ("d_med", "median run's min [m]"),
                                  ("kept", f"runs >= {limit} m"), ("close", f"approaches < {limit} m"),
                                  ("th_d", "thesis [m]"),
                                  ("collided", "runs w/ collision"),
                                  ("loop", "loop mean [ms]"), ("th_loop", "thesis [ms]"), ("solve", "NMPC mean [ms]"),
                                  ("th_solve", "thesis [ms]")))
    f = _fig15(groups, out)
    note = (f"The thesis' {limit} m is the least separation of one real 150 s flight; ours is the least over every run "
            f"of a group (the verdict), beside the median run's least separation, the runs that kept {limit} m and how "
            f"many times, over all runs, the separation fell below it (dips less than 0.2 s apart counted once). "
            f"Loop times are wall clock under lock-step on a shared 2-core machine.")
    return f"{table}\n\n{note}\n\n![Fig. 15]({f.name})", vs


def _fig15(groups: list[Group], out: Path) -> Path:
    plt = figures._plt()
    fig, ax = plt.subplots(2, 1, figsize=(10, 5.5), sharex=True)
    for g in groups:
        for r in g.rows[:1]:
            s, sl = r.get("series") or {}, r.get("series_loop") or {}
            if s.get("t_s"):
                y = [float("nan") if v is None else v for v in s["closest_ellipsoid_m"]]
                ax[0].plot(s["t_s"], y, lw=0.8, label=g.variant)
            if sl.get("t_s"):
                ax[1].plot(sl["t_s"], sl["loop_ms"], lw=0.5, label=f"{g.variant} loop")
                ax[1].plot(sl["t_s"], [float("nan") if v is None else v for v in sl["solve_ms"]], lw=0.5,
                           label=f"{g.variant} NMPC")
    ax[0].axhline(0.0, color="k", lw=0.8)
    ax[0].set_ylabel("closest approach to S_o [m]")
    ax[1].set_ylabel("time [ms]")
    ax[1].set_xlabel("time from mission start [s]")
    for a in ax:
        a.grid(alpha=0.3)
        if a.get_legend_handles_labels()[0]:   # runs without series (none flown yet) draw nothing to label
            a.legend(fontsize=7)
    fig.suptitle("Fig. 15 rerun: two people walking at random")
    fig.tight_layout()
    p = out / "fig15.png"
    fig.savefig(p, dpi=110)
    plt.close(fig)
    return p


def write_campaign_report(camp: Campaign, out: Path) -> Path:
    """Aggregate ``out/runs`` and write ``out/report.md``, ``out/summary.json`` and the figures."""
    out = Path(out)
    rows = load_rows(out)
    axis_names = [a.name for a in camp.axes]
    if camp.study == "V-B" and "method" not in axis_names:
        axis_names.append("method")
    for r in rows:  # pre-generated rows carry offline_s (and, of it, offline_build_s) in metrics.json
        if r.get("method") == "pregenerated":
            m = json.loads((out / "runs" / r["case"] / r["variant"] / f"seed{int(r['seed']):02d}" /
                            "metrics.json").read_text())
            r["offline_s"], r["offline_build_s"] = m.get("offline_s"), m.get("offline_build_s")
    groups = group_rows(rows, axis_names)
    walls = json.loads((out / "wall_times.json").read_text()) if (out / "wall_times.json").exists() else []
    wall = sum(w["wall_s"] for w in walls) if walls else None
    study_text, verdicts = "", list[Verdict]()
    if camp.study == "V-A1":
        study_text, verdicts = _study_v_a1(groups, out)
    elif camp.study == "V-A2":
        study_text, verdicts = _study_v_a2(groups, out, wall)
    elif camp.study == "V-B":
        study_text, verdicts = _study_v_b(groups, out)
    elif camp.study == "V-C":
        study_text, verdicts = _study_v_c(groups, out)
    elif camp.study == "VI-A":
        study_text, verdicts = _study_vi_a(groups, out)
    elif camp.study == "VI-B.1":
        study_text, verdicts = _study_vi_b1(groups, out)
    elif camp.study == "VI-B.2":
        study_text, verdicts = _study_vi_b2(groups, out)
    summaries = [summarise(g) for g in groups]
    seeds = sorted({r["seed"] for r in rows})
    lines = [
        f"# Campaign `{camp.name}` (thesis {camp.study})", "", camp.description, "",
        f"Base scenario `{camp.scenario}`; {len(rows)} runs flown through `mavp sim` (lock-step): "
        f"{len(groups)} groups, seeds {seeds}; plants: `nominal` (the planner's own model, finer integration) and "
        "`mismatch` (payload mass ±20 %, cable ±5 %, 50 ms lag, mocap noise + 2 % dropouts, light wind; "
        "`mavp.eval.realism`)." + (f" Wall time: {wall / 60:.1f} min." if wall else ""), "",
        "## Targets", "", _verdicts_table(verdicts) if verdicts else "(none for this study)", "",
        "## Study", "", study_text, "",
        "## All groups", "", markdown_table(summaries, SUMMARY_COLUMNS), "",
        "Clearances are metric, to the true cuboids (negative: contact); 'min dist. to S_o' is the thesis' "
        "closest approach: quadrotor or payload point to a moving obstacle's collision ellipsoid (β_o = 0.2 m). "
        "'Workspace exit': the quadrotor or payload point left the workspace box during the mission; 'truth "
        "breach episodes': the simulator's own count (sim_bridge.clearance, body spheres, whole run including "
        "take-off and landing). 'aborted': a process of the run failed (re-flown when the campaign is resumed).",
    ]
    (out / "report.md").write_text("\n".join(lines) + "\n")
    (out / "summary.json").write_text(json.dumps(
        {"campaign": camp.name, "study": camp.study, "groups": summaries,
         "verdicts": [{"target": v.target, "ours": v.ours, "met": v.met} for v in verdicts], "wall_s": wall},
        indent=1, default=_plain))
    return out / "report.md"


def _plain(o: Any) -> Any:
    return str(o)
