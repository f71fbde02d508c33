"""Fault injection on `mavp sim` (SAFETY.md): each fault scenario flown by the real three-process stack.

Each run asserts: no collision, no workspace breach, the vehicle ends as SAFETY.md says, and the fault's
event is in the onboard flight log.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from mavp.flightlog import read_records
from mavp.sim.run import run_scenario
from mavp.sim.scenario import SCENARIO_DIR, load_scenario

FAULTS = SCENARIO_DIR / "faults"


def _fly(tmp_path: Path, name: str, pushed_out: bool = False) -> tuple[dict, list[str], list[dict]]:
    m = run_scenario(load_scenario(FAULTS / f"{name}.yaml"), tmp_path, quiet=True)
    texts: list[str] = []
    cycles: list[dict] = []
    for log in sorted(tmp_path.glob("onboard*.mcap")):
        for r in read_records(log, topics={"/events", "/onboard/cycle"}):
            if r.topic == "/events":
                texts.append(r.data["text"])
            else:
                cycles.append(r.data)
    assert m["collisions"] == 0, m["collision_events"]
    assert m["workspace_breaches"] == 0 or pushed_out  # the push fault's breach is the fault itself
    assert not str(m["outcome"]).startswith("aborted"), m["outcome"]
    return m, texts, cycles


def _has(texts: list[str], *words: str) -> bool:
    return any(all(w in t for w in words) for t in texts)


def _landed(tmp_path: Path) -> bool:
    truth = json.loads((tmp_path / "truth.json").read_text())
    return truth["final"]["pos_enu_m"][2] < 0.05


def test_a_short_mocap_dropout_changes_nothing(tmp_path: Path) -> None:
    m, texts, _ = _fly(tmp_path, "mocap_dropout_0p1s")
    assert m["reached_goal"] and not _has(texts, "hold")


def test_a_half_second_mocap_dropout_holds_level_then_resumes(tmp_path: Path) -> None:
    m, texts, cycles = _fly(tmp_path, "mocap_dropout_0p5s")
    assert _has(texts, "->hold", "mocap stale") and _has(texts, "recovered from mocap stale")
    assert not _has(texts, "->land", "mocap")
    assert m["reached_goal"]
    assert all(c["setpoint"] == {"pitch_cmd_rad": 0.0, "roll_cmd_rad": 0.0, "climb_rate_cmd_m_s": 0.0}
               for c in cycles if c["state"] == "hold")


@pytest.mark.parametrize("name", ["mocap_dropout_1s", "mocap_dropout_permanent", "ground_link_lost"])
def test_a_long_mocap_loss_holds_then_lands(tmp_path: Path, name: str) -> None:
    _, texts, _ = _fly(tmp_path, name)
    assert _has(texts, "->hold", "mocap stale") and _has(texts, "->land", "mocap stale")
    hold = next(i for i, t in enumerate(texts) if "->hold" in t)
    land = next(i for i, t in enumerate(texts) if "->land" in t)
    assert hold < land
    assert _landed(tmp_path)


def test_late_mocap_holds_while_late_and_the_flight_resumes(tmp_path: Path) -> None:
    m, texts, _ = _fly(tmp_path, "mocap_latency_spike")
    assert _has(texts, "->hold", "mocap stale") and _has(texts, "recovered")
    assert m["reached_goal"]


def test_a_lost_person_track_coasts_without_collision(tmp_path: Path) -> None:
    m, _, cycles = _fly(tmp_path, "track_lost")
    assert m["reached_goal"]
    assert m["min_clearance_m"]["quad"]["static"] > 0.0  # person1 stands still in this scenario
    # the planner kept the person while the track coasted
    assert all("person1" in c["plan"]["obstacles_used"] for c in cycles
               if c.get("plan") and 2.5 <= (c["t_s"] or 0) <= 3.0)


def test_a_nan_mocap_frame_is_refused_and_counted(tmp_path: Path) -> None:
    m, _, _ = _fly(tmp_path, "mocap_nan")
    assert m["reached_goal"]
    health = [r.data for r in read_records(tmp_path / "ground.mcap", topics={"/ground/health"})]
    assert max(h["malformed"] for h in health) >= 1


def test_low_battery_lands(tmp_path: Path) -> None:
    _, texts, _ = _fly(tmp_path, "low_battery")
    assert _has(texts, "->land", "battery low")
    assert _landed(tmp_path)


def test_planner_overrun_is_counted_and_reported_and_the_flight_goes_on(tmp_path: Path) -> None:
    m, texts, _ = _fly(tmp_path, "planner_overrun")
    assert _has(texts, "deadline missed")
    assert m["loop"]["deadline_misses"] >= 10 and m["reached_goal"]


def test_a_restarted_onboard_process_takes_over_and_holds_position(tmp_path: Path) -> None:
    _, texts, _ = _fly(tmp_path, "onboard_restart")
    assert _has(texts, "resumed control of an airborne vehicle")
    restarted = [r.data for r in read_records(tmp_path / "onboard-restart1.mcap", topics={"/onboard/cycle"})]
    hovering = [c for c in restarted if c["state"] == "hover"]
    assert len(hovering) > 20 and all(c["setpoint"] is not None for c in hovering)
    truth = json.loads((tmp_path / "truth.json").read_text())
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
    m, texts, cycles = _fly(tmp_path, "geofence_push", pushed_out=True)
    assert m["workspace_breaches"] >= 1  # the push did carry it out
    assert _has(texts, "->return", "geofence breached") and _has(texts, "return->hover", "back inside the geofence")
    assert not _has(texts, "->land", "geofence") and not _has(texts, "->land", "not back inside")
    assert any(c["state"] == "return" for c in cycles)
    assert m["reached_goal"]
