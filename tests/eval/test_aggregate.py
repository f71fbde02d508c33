"""Aggregation and the report, on synthetic run directories written here (no flights)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from mavp.eval.aggregate import group_rows, load_rows, passes_succeeded, summarise
from mavp.eval.campaign import Campaign
from mavp.eval.derive import close_approaches, command_reversals, derive, point_ellipsoid_distance
from mavp.eval.report import write_campaign_report
from mavp.schema import load_model


def _write_run(root: Path, case: str, values: dict[str, Any], variant: str, seed: int, ttg: float | None,
               collisions: int = 0, solve_ms: float = 3.0, ev: dict[str, Any] | None = None,
               extra: dict[str, Any] | None = None) -> None:
    d = root / "runs" / case / variant / f"seed{seed:02d}"
    d.mkdir(parents=True)
    (d / "run.json").write_text(json.dumps({"case": case, "case_values": values, "variant": variant, "seed": seed}))
    m = {"scenario": "s", "seed": seed, "outcome": "completed", "reached_goal": ttg is not None, "time_to_goal_s": ttg,
         "collisions": collisions, "workspace_breaches": 0,
         "min_clearance_m": {"quad": {"people": 0.5, "static": None}, "payload": {"people": 0.4, "static": None},
                             "cable": {"people": 0.45, "static": None}},
         "planner": {"median_ms": solve_ms, "p99_ms": 2 * solve_ms, "failures": 0}, "loop": {"median_ms": 8.0},
         **(extra or {})}
    (d / "metrics.json").write_text(json.dumps(m))
    (d / "eval.json").write_text(json.dumps(ev or {"workspace_exits": 0, "swing_max_deg": 12.0}))


def test_groups_average_time_to_goal_over_the_runs_that_got_there(tmp_path: Path) -> None:
    for seed, ttg in enumerate([2.0, 3.0, None]):
        _write_run(tmp_path, "N=18", {"N": 18}, "nominal", seed, ttg)
    _write_run(tmp_path, "N=10", {"N": 10}, "nominal", 0, 4.0, collisions=2)
    groups = group_rows(load_rows(tmp_path), ["N"])
    assert [g.case for g in groups] == ["N=10", "N=18"]            # numeric axis order
    s = summarise(groups[1])
    assert s["runs"] == 3 and s["reached"] == 2
    assert s["time_to_goal_mean_s"] == pytest.approx(2.5)
    assert s["min_clearance_people_m"] == pytest.approx(0.4)      # least over bodies and runs
    assert summarise(groups[0])["runs_with_collision"] == 1


def test_head_on_report_flags_a_collision_at_n_at_least_14_and_not_at_10(tmp_path: Path) -> None:
    camp = load_model(Campaign, {"name": "h", "study": "V-A1", "scenario": "head_on", "seeds": 2,
                                 "axes": [{"name": "N", "path": "planner.horizon", "values": [10, 18]},
                                          {"name": "steering", "path": "planner.steering.enabled",
                                           "values": [False]}]})
    for seed in range(2):
        _write_run(tmp_path, "N=10,steering=False", {"N": 10, "steering": False}, "nominal", seed, 5.0, collisions=1)
        _write_run(tmp_path, "N=18,steering=False", {"N": 18, "steering": False}, "nominal", seed, 4.0,
                   collisions=seed)            # seed 1 collides
    report = write_campaign_report(camp, tmp_path).read_text()
    summary = json.loads((tmp_path / "summary.json").read_text())
    (v,) = summary["verdicts"]
    assert v["met"] is False and "1/2 runs collided" in v["ours"]    # only N >= 14 counts
    assert "NOT met" in report and (tmp_path / "fig7_nominal.png").stat().st_size > 1000


@pytest.mark.parametrize(("runs", "counts"), [(16, [8]), (6, [8]), (16, [2, 8])])
def test_the_timing_target_is_judged_on_a_16_run_8_mover_campaign_only(tmp_path: Path, runs: int,
                                                                      counts: list[int]) -> None:
    camp = load_model(Campaign, {"name": "m", "study": "V-A2", "scenario": "many_movers", "seeds": runs,
                                 "axes": [{"name": "n_o", "path": "random_obstacles.count", "values": counts}]})
    for n_o in counts:
        for seed in range(runs):
            _write_run(tmp_path, f"n_o={n_o}", {"n_o": n_o}, "mismatch", seed, 9.0)
    (tmp_path / "wall_times.json").write_text(json.dumps([{"runs": runs, "flown": runs, "wall_s": 420.0}]))
    write_campaign_report(camp, tmp_path)
    timing = [v for v in json.loads((tmp_path / "summary.json").read_text())["verdicts"] if "min" in v["target"]]
    if runs == 16 and counts == [8]:
        assert [(v["met"], v["ours"].split(" (")[0]) for v in timing] == [(True, "7.0 min")]
    else:   # a 6-run part of a larger sweep, or a sweep that also flies 2 movers, says nothing about the 16-run
        assert timing == []  # campaign's time


def test_movers_report_counts_the_runs_that_reached_the_goal_beside_the_thesis(tmp_path: Path) -> None:
    camp = load_model(Campaign, {"name": "m", "study": "V-A2", "scenario": "many_movers", "seeds": 2,
                                 "axes": [{"name": "n_o", "path": "random_obstacles.count", "values": [2, 8]}]})
    for seed in range(2):
        _write_run(tmp_path, "n_o=2", {"n_o": 2}, "nominal", seed, 6.0)
        _write_run(tmp_path, "n_o=8", {"n_o": 8}, "nominal", seed, 9.0 if seed == 0 else None)
    report = write_campaign_report(camp, tmp_path).read_text()
    assert "nominal 2/2 at n_o = 2, 1/2 at n_o = 8." in report
    assert "Fewer than the thesis' at n_o = 8 (nominal) (" in report


def test_movers_report_says_how_many_missed_runs_stalled_and_how_often_commands_reversed(tmp_path: Path) -> None:
    camp = load_model(Campaign, {"name": "m", "study": "V-A2", "scenario": "many_movers", "seeds": 3,
                                 "axes": [{"name": "n_o", "path": "random_obstacles.count", "values": [8]}]})
    for seed, (ttg, stall, rev, exits) in enumerate([(None, 4.0, 1.0, 0), (None, 0.5, 3.0, 1), (7.0, 0.0, 2.0, 0)]):
        _write_run(tmp_path, "n_o=8", {"n_o": 8}, "nominal", seed, ttg, ev={
            "workspace_exits": exits, "longest_stall_s": stall, "command_reversals_per_s": rev})
    report = write_campaign_report(camp, tmp_path).read_text()
    # seed 0 stalled 4 s, seed 1 kept moving (and left the room), seed 2 arrived
    assert ("nominal: 1 of the 2 runs that missed the goal stalled, and the commands reversed 1.50/s in the 2 runs "
            "without contact or exit, 3.00/s in the 1 with one.") in report


def test_derive_times_the_longest_stall_away_from_the_goal_and_counts_command_reversals() -> None:
    t = np.arange(0.0, 10.0, 0.025)
    x = np.where(t < 3.0, -2.0 + 0.5 * t, np.where(t < 7.0, -0.5, -0.5 + 0.5 * (t - 7.0)))  # held 4 s at -0.5
    vx = np.where((t >= 3.0) & (t < 7.0), 0.0, 0.5)
    period = np.floor(t / 0.05 + 1e-9).astype(int)                    # commands change once per 0.05 s
    pitch = np.where((period % 40 == 0) & (period > 0), -0.25, 0.25)   # 28.6 deg swings at periods 40, 80, 120, 160
    pitch = np.where(period == 100, 0.15, pitch)                       # a 5.7 deg change: no reversal
    traj = [{"t_s": float(ti), "pos_enu_m": [float(xi), 0.0, 1.0], "vel_enu_m_s": [float(vi), 0.0, 0.0],
             "payload_pos_enu_m": [float(xi), 0.0, 0.23], "u": [float(pi), 0.0, 0.0]}
            for ti, xi, vi, pi in zip(t, x, vx, pitch, strict=True)]
    metrics = {"mission_start_s": 0.0, "mission_end_s": float(t[-1]), "goal_enu_m": [1.0, 0.0, 1.0]}
    ev = derive({"trajectory": traj}, metrics, [], ((-3, -1.5, 0), (3, 1.5, 2.6)))
    assert ev["longest_stall_s"] == pytest.approx(4.0, abs=0.05)
    assert ev["command_reversals"] == 8             # into and out of each of the four swings
    assert ev["command_reversals_per_s"] == pytest.approx(ev["command_reversals"] / ev["mission_s"])
    assert command_reversals(np.array([[0.0, 0.0], [0.0, 0.0], [0.0, 25.0]])) == 1  # roll too; repeats are one command


def test_table4_report_puts_the_thesis_time_beside_ours_and_checks_the_ordering(tmp_path: Path) -> None:
    camp = load_model(Campaign, {"name": "t4", "study": "V-B", "scenario": "simple_task", "seeds": 1, "axes": [
        {"name": "task", "path": "scenario", "values": ["simple_task"]},
        {"name": "method", "values": ["nmpc", "minimal_swing"], "sets": [{}, {"planner.weights.swing": 1.0}]}]})
    _write_run(tmp_path, "task=simple_task,method=nmpc", {"task": "simple_task", "method": "nmpc"}, "nominal", 0, 2.5)
    _write_run(tmp_path, "task=simple_task,method=minimal_swing", {"task": "simple_task", "method": "minimal_swing"},
               "nominal", 0, 6.0)
    _write_run(tmp_path, "task=simple_task,method=pregenerated", {"task": "simple_task", "method": "pregenerated"},
               "nominal", 0, 2.2, extra={"offline_s": 3.0, "offline_build_s": 1.25})
    write_campaign_report(camp, tmp_path)
    verdicts = {v["target"]: v for v in json.loads((tmp_path / "summary.json").read_text())["verdicts"]}
    assert verdicts["Table IV NMPC simple_task (nominal) <= 2.65 s"]["met"] is True
    order = next(v for k, v in verdicts.items() if k.startswith("baselines reproduced, simple_task (nominal)"))
    assert order["met"] is True and order["ours"] == "2.20 / 2.50 / 6.00 s"
    offline = verdicts["Table IV pre-generated simple_task (nominal): off-line <= 2.91 s"]
    assert offline["met"] is False and offline["ours"] == "3.00 s mean, of it building the NLP 1.25 s"  # > 2.91
    # off-line, of it the NLP's build, time-to-goal, total, then the thesis' off-line and time-to-goal
    assert "| simple_task | pregenerated | nominal | 1 | 1 | 0 | 3.00 | 1.25 | 2.20 | 5.20 | 2.91 | 2.25 |" in \
        (tmp_path / "report.md").read_text()


def test_table4_report_checks_the_ordering_for_each_reading_of_eq28(tmp_path: Path) -> None:
    camp = load_model(Campaign, {"name": "t4", "study": "V-B", "scenario": "simple_task", "seeds": 1, "axes": [
        {"name": "task", "path": "scenario", "values": ["simple_task"]},
        {"name": "method", "values": ["nmpc", "minimal_swing", "minimal_swing_horizon"],
         "sets": [{}, {"planner.weights.swing": 1.0},
                  {"planner.weights.swing": 1.0, "planner.nav_scale_from": "horizon"}]}]})
    for method, ttg in (("nmpc", 2.5), ("minimal_swing", None), ("minimal_swing_horizon", 5.2)):
        _write_run(tmp_path, f"task=simple_task,method={method}", {"task": "simple_task", "method": method},
                   "nominal", 0, ttg)
    _write_run(tmp_path, "task=simple_task,method=pregenerated", {"task": "simple_task", "method": "pregenerated"},
               "nominal", 0, 2.2, extra={"offline_s": 3.0})
    write_campaign_report(camp, tmp_path)
    verdicts = {v["target"]: v for v in json.loads((tmp_path / "summary.json").read_text())["verdicts"]}
    literal = verdicts["baselines reproduced, simple_task (nominal): pre-generated < NMPC < minimal swing"]
    horizon = verdicts["baselines reproduced, simple_task (nominal): pre-generated < NMPC < minimal swing, "
                       "p_start = x_0"]
    assert literal["met"] is False            # it never held the goal
    assert horizon["met"] is True and horizon["ours"] == "2.20 / 2.50 / 5.20 s"
    assert "| simple_task | minimal_swing_horizon | nominal | 1 | 1 | 0 |" in (tmp_path / "report.md").read_text()
    assert "7.10 |" in (tmp_path / "report.md").read_text().split("minimal_swing_horizon")[1].splitlines()[0]


def test_table4_report_judges_the_nmpcs_options_against_the_nmpcs_row(tmp_path: Path) -> None:
    camp = load_model(Campaign, {"name": "t4", "study": "V-B", "scenario": "slalom_task", "seeds": 1, "axes": [
        {"name": "task", "path": "scenario", "values": ["slalom_task"]},
        {"name": "method", "values": ["nmpc", "nmpc_climb", "nmpc_literal", "nmpc_flight", "nmpc_h2", "pregen_x"],
         "sets": [{}, {"planner.weights.climb_input": 0.001}, {"planner.nav_height_length_m": None},
                  {"planner.nav_height_length_m": 1.0}, {"planner.nav_height_length_m": 2.0}, {}]}]})
    for method, ttg in (("nmpc", 7.6), ("nmpc_climb", 5.3), ("nmpc_literal", 5.2), ("nmpc_flight", 5.4),
                        ("nmpc_h2", 5.3), ("pregen_x", 5.0)):
        _write_run(tmp_path, f"task=slalom_task,method={method}", {"task": "slalom_task", "method": method},
                   "mismatch", 0, ttg)
    write_campaign_report(camp, tmp_path)
    verdicts = {v["target"]: v for v in json.loads((tmp_path / "summary.json").read_text())["verdicts"]}
    assert verdicts["Table IV NMPC slalom_task (mismatch) <= 5.35 s"]["met"] is False
    assert verdicts["Table IV NMPC (nmpc_climb) slalom_task (mismatch) <= 5.35 s"]["met"] is True
    assert "5.35 |" in (tmp_path / "report.md").read_text().split("| nmpc_climb |")[1].splitlines()[0]
    assert verdicts["Table IV NMPC (nmpc_literal) slalom_task (mismatch) <= 5.35 s"]["met"] is True
    # session 18's name for today's defaults still reports
    assert verdicts["Table IV NMPC (nmpc_flight) slalom_task (mismatch) <= 5.35 s"]["met"] is False
    # any "nmpc_<option>" is the NMPC with an option, judged against the NMPC's row; another method is not
    assert verdicts["Table IV NMPC (nmpc_h2) slalom_task (mismatch) <= 5.35 s"]["met"] is True
    assert not [t for t in verdicts if "pregen_x" in t]


def test_table4_report_labels_rows_by_another_axis_without_a_method(tmp_path: Path) -> None:
    """configs/campaigns/mismatch_effects.yaml sweeps an ``effect`` axis: its rows say which effect was off."""
    camp = load_model(Campaign, {"name": "e", "study": "V-B", "scenario": "simple_task", "seeds": 1, "axes": [
        {"name": "task", "path": "scenario", "values": ["simple_task"]},
        {"name": "effect", "values": ["all", "no_wind"], "sets": [{}, {"fidelity.wind_gust_std_m_s": 0.0}]}]})
    for effect, ttg in (("all", 2.9), ("no_wind", 2.6)):
        _write_run(tmp_path, f"task=simple_task,effect={effect}", {"task": "simple_task", "effect": effect},
                   "mismatch", 0, ttg)
    write_campaign_report(camp, tmp_path)
    text = (tmp_path / "report.md").read_text()
    assert "| simple_task | effect=no_wind | mismatch | 1 | 1 | 0 | — | — | 2.60 |" in text, text


def test_agile_report_counts_missing_passes_as_failures(tmp_path: Path) -> None:
    camp = load_model(Campaign, {"name": "a", "study": "VI-A", "scenario": "agile_bar", "seeds": 1,
                                 "axes": [{"name": "task", "path": "scenario", "values": ["agile_bar"]}]})
    passes = [{"t_s": float(i), "success": True, "min_clearance_m": 0.1} for i in range(5)]   # one deadlocked
    _write_run(tmp_path, "task=agile_bar", {"task": "agile_bar"}, "mismatch", 0, None,
               ev={"workspace_exits": 0, "passes": passes})
    write_campaign_report(camp, tmp_path)
    (v,) = json.loads((tmp_path / "summary.json").read_text())["verdicts"]
    assert v["ours"] == "5/6 = 83%" and v["met"] is False


def test_extra_crossings_add_no_pass_and_a_contact_on_one_still_counts() -> None:
    ok = {"success": True}
    assert passes_succeeded([ok] * 8, asked=6) == 6                      # an overshoot crossed back: 6 of 6
    assert passes_succeeded([ok] * 7 + [{"success": False}], asked=6) == 5  # the contact on an extra crossing
    assert passes_succeeded([ok] * 3, asked=6) == 3                      # a deadlock: the rest failed
    assert passes_succeeded([{"success": False}] * 8, asked=6) == 0


def test_point_to_ellipsoid_distance_matches_a_sphere_and_an_axis_point() -> None:
    c, r = np.array([1.0, 2.0, 0.5]), 0.7
    p = c + np.array([[1.0, 0.0, 0.0], [0.3, -0.4, 1.2], [0.0, 0.0, 0.1]])
    d = point_ellipsoid_distance(p, c, np.full(3, r))
    assert d[:2] == pytest.approx(np.linalg.norm(p[:2] - c, axis=1) - r, abs=1e-9)
    assert d[2] < 0                                                       # inside
    axes = np.array([2.0, 0.5, 1.0])
    assert point_ellipsoid_distance(np.array([0.0, 1.5, 0.0]), np.zeros(3), axes)[0] == pytest.approx(1.0, abs=1e-9)


def test_derive_finds_passes_swing_and_the_closest_approach_to_a_walker() -> None:
    t = np.arange(0.0, 4.0, 0.02)
    x = np.where(t < 2.0, -1.0 + t, 3.0 - t)                   # crosses x = 0 twice
    traj = [{"t_s": float(ti), "pos_enu_m": [float(xi), 0.0, 1.5],
             "payload_pos_enu_m": [float(xi) + 0.77 * np.sin(0.2), 0.0, 1.5 - 0.77 * np.cos(0.2)],
             "u": [0.1, -0.2, 0.0], "obstacles": {"p": [float(xi), 1.5, 1.5]}} for ti, xi in zip(t, x, strict=True)]
    metrics = {"mission_start_s": 0.0, "mission_end_s": 3.98, "goal_enu_m": [1.0, 0.0, 1.5],
               "collision_events": [{"t_s": 2.9, "end_s": 3.0, "kind": "static", "min_clearance_m": -0.01}]}
    obstacles = [{"name": "p", "kind": "path", "size_m": [0.5, 0.5, 1.8]},
                 {"name": "bar", "kind": "static", "size_m": [0.04, 3.0, 0.04], "position_m": [0.0, 0.0, 0.93]}]
    ev = derive({"trajectory": traj}, metrics, obstacles, ((-3, -1.5, 0), (3, 1.5, 2.6)), pass_plane_x=0.0)
    assert ev["swing_max_deg"] == pytest.approx(np.degrees(0.2), abs=1e-6)
    assert ev["roll_max_deg"] == pytest.approx(np.degrees(0.2))
    assert [p["direction"] for p in ev["passes"]] == ["+x", "-x"]
    assert [p["success"] for p in ev["passes"]] == [True, False]        # the contact lies in the second pass
    # walker 1.5 m to the side; its S_o has semi-axis sqrt(3)/2 * 0.5 + 0.2 in y; the quad is at its height
    expected = 1.5 - (np.sqrt(3) / 2 * 0.5 + 0.2)
    assert ev["min_ellipsoid_distance_m"] == pytest.approx(expected, abs=2e-3)


def test_close_approaches_count_each_dip_below_the_thesis_separation_once() -> None:
    t = np.arange(0.0, 10.0, 0.01)
    d = np.full(t.shape, 1.0)
    d[(t >= 1.0) & (t < 1.5)] = 0.30            # one approach ...
    d[(t >= 1.55) & (t < 1.6)] = 0.34           # ... that wobbles back across the line 50 ms later: the same one
    d[(t >= 4.0) & (t < 4.02)] = 0.10           # a second, brief one
    d[(t >= 7.0) & (t < 7.5)] = 0.35            # at the line is not below it
    d[t >= 9.0] = 0.2                           # a third, to the end
    assert close_approaches(t, d) == 3
    assert close_approaches(t, d, merge_s=0.01) == 4   # without the merge the wobble is a fourth
    assert close_approaches(t, np.full(t.shape, np.inf)) == 0


def test_derive_counts_the_close_approaches_to_a_walker() -> None:
    t = np.arange(0.0, 6.0, 0.02)
    y = 1.5 - 0.6 * np.abs(np.sin(np.pi * t / 3.0))   # a walker closes twice, to 0.9 m centre to centre
    traj = [{"t_s": float(ti), "pos_enu_m": [0.0, 0.0, 1.5], "payload_pos_enu_m": [0.0, 0.0, 0.73],
             "u": [0.0, 0.0, 0.0], "obstacles": {"p": [0.0, float(yi), 1.5]}} for ti, yi in zip(t, y, strict=True)]
    metrics = {"mission_start_s": 0.0, "mission_end_s": float(t[-1]), "goal_enu_m": [1.0, 0.0, 1.5]}
    obstacles = [{"name": "p", "kind": "path", "size_m": [0.5, 0.5, 1.8]}]
    ev = derive({"trajectory": traj}, metrics, obstacles, ((-3, -1.5, 0), (3, 1.5, 2.6)))
    assert ev["min_ellipsoid_distance_m"] == pytest.approx(0.9 - (np.sqrt(3) / 2 * 0.5 + 0.2), abs=2e-3)  # 0.267
    assert ev["close_approaches"] == 2 and ev["close_threshold_m"] == 0.35


def test_a_run_without_a_truth_record_counts_as_collided_not_as_clean(tmp_path: Path) -> None:
    _write_run(tmp_path, "N=18", {"N": 18}, "nominal", 0, 3.0, collisions=None,  # type: ignore[arg-type]
               extra={"outcome": "aborted: the simulator wrote no truth record (bridge exit code -9)"})
    _write_run(tmp_path, "N=18", {"N": 18}, "nominal", 1, 3.0)
    (g,) = group_rows(load_rows(tmp_path), ["N"])
    assert [r["collisions"] for r in sorted(g.rows, key=lambda r: r["seed"])] == [None, 0]
    s = summarise(g)
    assert s["runs_with_collision"] == 1 and s["aborted"] == 1


def test_two_people_report_judges_the_worst_run_and_says_how_many_runs_kept_the_thesis_separation(
        tmp_path: Path) -> None:
    camp = load_model(Campaign, {"name": "tp", "study": "VI-B.2", "scenario": "two_people", "seeds": 4,
                                 "axes": [{"name": "planner", "values": ["thesis"],
                                           "sets": [{"planner.refuge.enabled": False}]}]})
    for seed, d in enumerate([0.50, 0.40, 0.20, 0.60]):   # one run nearer than the thesis' 0.35 m
        _write_run(tmp_path, "planner=thesis", {"planner": "thesis"}, "nominal", seed, None,
                   ev={"workspace_exits": 0, "min_ellipsoid_distance_m": d, "mission_s": 146.0,
                       "close_approaches": 3 if d < 0.35 else 0})
    for seed, d in enumerate([0.36, 0.44, 0.40, 0.70]):
        _write_run(tmp_path, "planner=thesis", {"planner": "thesis"}, "mismatch", seed, None,
                   ev={"workspace_exits": 0, "min_ellipsoid_distance_m": d, "mission_s": 146.0})  # derived before
    report = write_campaign_report(camp, tmp_path).read_text()
    verdicts = {v["target"].split(":")[0]: v for v in json.loads((tmp_path / "summary.json").read_text())["verdicts"]}
    nominal, mismatch = verdicts["planner=thesis, nominal"], verdicts["planner=thesis, mismatch"]
    assert nominal["met"] is False and nominal["ours"].startswith("0.20 m (3 of 4 runs >= 0.35 m)")
    assert mismatch["met"] is True and mismatch["ours"].startswith("0.36 m (4 of 4 runs >= 0.35 m)")
    # the table: least over the runs, the median run's least (0.45 of 0.20, 0.40, 0.50, 0.60), the runs that kept it
    # and how many times, over the runs, the separation fell below it (unknown for runs derived before the count)
    assert "| planner=thesis | nominal | 4 | 146.00 | 0.20 | 0.45 | 3/4 | 3 | 0.35 |" in report
    assert "| planner=thesis | mismatch | 4 | 146.00 | 0.36 | 0.42 | 4/4 | — | 0.35 |" in report
