"""Fault injection on `mavp sim` (SAFETY.md): each fault scenario flown by the real three-process stack.

Each run is checked as `mavp faults` checks it (:func:`mavp.sim.faultrun.fly_and_check`): the scenario's
``expect:`` block (no collision, the workspace as stated, how the vehicle ends, the fault's events in the
onboard flight log) must be all green; the tests below add what a block cannot say.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from mavp.flightlog import read_records
from mavp.sim.expect import onboard_events
from mavp.sim.faultrun import FAULT_DIR, fault_scenarios, fly_and_check
from mavp.sim.run import SimRun
from onboard.planner.config import load_planner_config


def _fly(tmp_path: Path, name: str) -> tuple[dict, list[str], list[dict]]:
    ((_, sc),) = fault_scenarios([name])
    result = fly_and_check(name, sc, tmp_path)
    assert result["green"], [c for c in result["checks"] if not c["ok"]]
    run = tmp_path / name
    m = json.loads((run / "metrics.json").read_text())
    cycles = [r.data for log in sorted(run.glob("onboard*.mcap"))
              for r in read_records(log, topics={"/onboard/cycle"})]
    return m, onboard_events(run), cycles


def _has(texts: list[str], *words: str) -> bool:
    return any(all(w in t for w in words) for t in texts)


LEVEL = {"pitch_cmd_rad": 0.0, "roll_cmd_rad": 0.0, "climb_rate_cmd_m_s": 0.0}


def _hold_flies_the_plan_tail_then_level(cycles: list[dict]) -> None:
    """HOLD flies the rest of the last fresh plan (it was flying: the first HOLD setpoint is not level),
    and is level from one horizon after that plan on."""
    cfg = load_planner_config()
    horizon_s = cfg.horizon * cfg.dt_s
    for i, c in enumerate(cycles):
        if c["state"] != "hold" or (i > 0 and cycles[i - 1]["state"] == "hold"):
            continue
        planned = max(k for k in range(i) if cycles[k].get("plan") is not None)
        assert c["setpoint"] != LEVEL
        t_end = cycles[planned]["t_s"] + horizon_s
        for h in cycles[i:]:
            if h["state"] != "hold":
                break
            if h["t_s"] >= t_end - 1e-6:
                assert h["setpoint"] == LEVEL, h


def _landed(run: Path) -> bool:
    truth = json.loads((run / "truth.json").read_text())
    return truth["final"]["pos_enu_m"][2] < 0.05


def test_a_short_mocap_dropout_changes_nothing(tmp_path: Path) -> None:
    m, texts, _ = _fly(tmp_path, "mocap_dropout_0p1s")
    assert m["reached_goal"] and not _has(texts, "hold")


def test_a_half_second_mocap_dropout_holds_then_resumes(tmp_path: Path) -> None:
    m, texts, cycles = _fly(tmp_path, "mocap_dropout_0p5s")
    assert _has(texts, "->hold", "mocap stale") and _has(texts, "recovered from mocap stale")
    assert not _has(texts, "->land", "mocap")
    assert m["reached_goal"]
    _hold_flies_the_plan_tail_then_level(cycles)


@pytest.mark.parametrize("name", ["mocap_dropout_1s", "mocap_dropout_permanent", "ground_link_lost"])
def test_a_long_mocap_loss_holds_then_lands(tmp_path: Path, name: str) -> None:
    _, texts, _ = _fly(tmp_path, name)
    assert _has(texts, "->hold", "mocap stale") and _has(texts, "->land", "mocap stale")
    hold = next(i for i, t in enumerate(texts) if "->hold" in t)
    land = next(i for i, t in enumerate(texts) if "->land" in t)
    assert hold < land
    assert _landed(tmp_path / name)


def test_late_mocap_holds_while_late_and_the_flight_resumes(tmp_path: Path) -> None:
    m, texts, _ = _fly(tmp_path, "mocap_latency_spike")
    assert _has(texts, "->hold", "mocap stale") and _has(texts, "recovered")
    assert m["reached_goal"]


def test_in_real_time_frames_that_arrive_late_keep_the_vehicle_in_hold_until_they_are_on_time(tmp_path: Path) -> None:
    """Real time: a latency spike's frames arrive steadily, each 0.3 s late. The time since the last arrival
    is then short; the mocap age adds how late they arrive (onboard.safety.arrival_lag), so HOLD lasts as long
    as the spike (before session 28 it "recovered" 40 ms after entering, every frame still 0.3 s late).

    The spike is moved to 4.5 s, where the vehicle flies the plan however long a loaded machine took to take
    off (in real time the take-off's length varies), and the goal is held long enough to outlast it. On a
    machine too loaded for real time (the full suite beside a campaign) the lag can land the vehicle before
    the spike; the old age, blind to lag, would have flown on."""
    ((_, sc),) = fault_scenarios(["mocap_latency_spike"])
    data = sc.model_dump(mode="json", exclude_none=True)
    data["faults"][0]["at_s"] = 4.5
    data["end"]["hold_at_goal_s"] = 6.0
    sc = type(sc).model_validate(data)
    m = SimRun(sc, tmp_path / "rt", sc.seed, lockstep=False, quiet=True).run()
    spike = sc.faults[0]
    start, end = spike.at_s, spike.at_s + (spike.duration_s or 0.0)
    cycles = [r.data for r in read_records(tmp_path / "rt" / "onboard.mcap", topics={"/onboard/cycle"})]
    late = [c for c in cycles if c["t_s"] is not None and start + 0.3 <= c["t_s"] <= end - 0.05]
    assert late
    assert min(c["mocap_lag_s"] for c in late) >= 0.2      # the failsafe saw each frame's lateness ...
    states = {c["state"] for c in late}                      # ... and never flew on them as if fresh: HOLD (or,
    assert not {"nmpc", "hover", "return"} & states, states  # on a machine too loaded to keep up, already LAND)
    assert m["mocap_lag_ms"]["max"] >= 250.0


def test_a_lost_person_track_coasts_without_collision(tmp_path: Path) -> None:
    m, _, cycles = _fly(tmp_path, "track_lost")
    assert m["reached_goal"]
    assert m["min_clearance_m"]["quad"]["static"] > 0.0  # person1 stands still in this scenario
    # the planner kept the person while the track coasted
    assert all("person1" in c["plan"]["obstacles_used"] for c in cycles
               if c.get("plan") and 2.5 <= (c["t_s"] or 0) <= 3.0)
    assert all(isinstance(c["plan"]["message"], str) and c["plan"]["message"] for c in cycles if c.get("plan"))


def test_a_nan_mocap_frame_is_refused_and_counted(tmp_path: Path) -> None:
    m, _, _ = _fly(tmp_path, "mocap_nan")
    assert m["reached_goal"]
    health = [r.data for r in read_records(tmp_path / "mocap_nan" / "ground.mcap", topics={"/ground/health"})]
    assert max(h["malformed"] for h in health) >= 1


def test_low_battery_lands(tmp_path: Path) -> None:
    _, texts, _ = _fly(tmp_path, "low_battery")
    assert _has(texts, "->land", "battery low")
    assert _landed(tmp_path / "low_battery")


def test_planner_overrun_is_counted_and_reported_and_the_flight_goes_on(tmp_path: Path) -> None:
    m, texts, _ = _fly(tmp_path, "planner_overrun")
    assert _has(texts, "deadline missed")
    assert m["loop"]["deadline_misses"] >= 10 and m["reached_goal"]


def test_a_restarted_onboard_process_takes_over_and_holds_position(tmp_path: Path) -> None:
    _, texts, _ = _fly(tmp_path, "onboard_restart")
    assert _has(texts, "resumed control of an airborne vehicle")
    restarted = [r.data for r in read_records(tmp_path / "onboard_restart" / "onboard-restart1.mcap",
                                              topics={"/onboard/cycle"})]
    hovering = [c for c in restarted if c["state"] == "hover"]
    assert len(hovering) > 20 and all(c["setpoint"] is not None for c in hovering)
    truth = json.loads((tmp_path / "onboard_restart" / "truth.json").read_text())
    # the process was killed at t >= 3 s (when the conductor saw it: later on a loaded machine) and was down
    # 2 s: GUID_TIMEOUT (0.5 s) after the last setpoint came in, the autopilot held the vehicle level for the
    # rest of the outage (no runaway on the last setpoint)
    traj = [r for r in truth["trajectory"] if r["t_s"] >= 3.0]
    level = next(k for k, r in enumerate(traj) if not any(r["u"][:2]))
    last_new = max((k for k in range(1, level) if traj[k]["u"] != traj[k - 1]["u"]), default=0)
    assert traj[level]["t_s"] - traj[last_new]["t_s"] <= 0.5 + 0.06   # GUID_TIMEOUT, one 50 ms period slack
    held = [r for r in traj[level:] if r["t_s"] <= traj[level]["t_s"] + 1.3]
    assert len(held) > 50 and all(not any(r["u"][:2]) for r in held)


def test_a_pilot_mode_change_stops_the_setpoint_stream(tmp_path: Path) -> None:
    _, texts, cycles = _fly(tmp_path, "leave_guided")
    assert _has(texts, "->pilot", "LOITER")
    i = next(k for k, c in enumerate(cycles) if c["state"] == "pilot")
    assert len(cycles) - i > 10 and all(c["setpoint"] is None for c in cycles[i:])


def test_a_push_out_of_the_geofence_returns_inside_and_the_goal_is_flown(tmp_path: Path) -> None:
    m, texts, cycles = _fly(tmp_path, "geofence_push")
    assert m["workspace_breaches"] >= 1  # the push did carry it out
    assert _has(texts, "->return", "geofence breached") and _has(texts, "return->hover", "back inside the geofence")
    assert not _has(texts, "->land", "geofence") and not _has(texts, "->land", "not back inside")
    assert any(c["state"] == "return" for c in cycles)
    assert m["reached_goal"]


def test_every_fault_scenario_says_what_its_flight_must_show() -> None:
    scenarios = fault_scenarios()
    assert len(scenarios) == len(list(FAULT_DIR.glob("*.yaml"))) >= 13
    safety = (FAULT_DIR.parents[2] / "SAFETY.md").read_text()
    for name, sc in scenarios:
        assert sc.expect is not None and f"`{name}`" in safety  # each is a row of SAFETY.md


def test_the_fault_campaign_command_flies_checks_and_reports(tmp_path: Path) -> None:
    from mavp.cli import app

    res = CliRunner().invoke(app, ["faults", "--out", str(tmp_path), "--jobs", "1", "mocap_dropout_0p1s"])
    assert res.exit_code == 0, res.output
    doc = json.loads((tmp_path / "faults.json").read_text())
    assert doc["all_green"] and [f["name"] for f in doc["faults"]] == ["mocap_dropout_0p1s"]
    assert {c["name"] for c in doc["faults"][0]["checks"]} >= {"run", "collisions", "workspace breaches",
                                                               "reached goal", "no event"}
    assert "**1 of 1 green.**" in (tmp_path / "faults.md").read_text()
    bad = CliRunner().invoke(app, ["faults", "--out", str(tmp_path / "x"), "no_such_fault"])
    assert bad.exit_code != 0 and "unknown fault scenario" in str(bad.exception or bad.output)


def test_a_planner_that_raises_is_a_failing_planner_the_process_flies_on_holds_then_lands(tmp_path: Path) -> None:
    # before: an exception from the planner (a scout's rollout that diverged, in real time) ended the onboard
    # process in flight, leaving the autopilot on its last setpoint until GUID_TIMEOUT
    m, texts, cycles = _fly(tmp_path, "planner_error")
    assert m["exit_codes"]["onboard"] == 0 and m["planner"]["failures"] >= 5
    assert sum("planner raised" in t for t in texts) == 1     # one event for the run of them (0.25 s < 1 s)
    held = [c for c in cycles if c["state"] == "hold"]
    assert held and all(c["setpoint"] is not None for c in held)  # HOLD's setpoints were sent meanwhile
    assert _landed(tmp_path / "planner_error")
