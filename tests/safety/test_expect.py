"""The fault campaign's checker (mavp.sim.expect) on synthetic runs: each item fails when its flight says
otherwise, and the report marks the fault red."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from mavp.flightlog import FlightLog
from mavp.schema import ConfigError
from mavp.sim.expect import Expectation, check
from mavp.sim.faultrun import fault_scenarios, write_report

EVENTS = ["onboard up", "nmpc->hold: mocap stale (0.25 s)", "hold->land: mocap stale (1.00 s)"]


def _run(tmp_path: Path, z_final: float = 0.01, events: list[str] = EVENTS) -> Path:
    (tmp_path / "truth.json").write_text(json.dumps({"final": {"pos_enu_m": [0.0, 0.0, z_final]}}))
    with FlightLog(tmp_path / "onboard.mcap", "onboard") as log:
        for i, text in enumerate(events):
            log.record("/events", {"t_s": float(i), "source": "onboard", "text": text})
    return tmp_path


METRICS = {"outcome": "completed", "collisions": 0, "workspace_breaches": 0, "reached_goal": False,
           "loop": {"deadline_misses": 3}}


def _failed(exp: Expectation, run: Path, metrics: dict = METRICS) -> list[str]:
    return [c.name for c in check(exp, run, metrics) if not c.ok]


def test_a_flight_that_shows_what_was_expected_is_green(tmp_path: Path) -> None:
    exp = Expectation(ends="landed", reached_goal=False, events=(("->hold", "mocap stale"), ("->land", "mocap")),
                      in_order=True, no_events=(("->land", "battery"),), deadline_misses_at_least=3)
    assert _failed(exp, _run(tmp_path)) == []


@pytest.mark.parametrize(("exp", "metrics", "z", "failed"), [
    (Expectation(ends="landed"), METRICS, 1.0, ["ends"]),                                # still flying
    (Expectation(ends="flying"), METRICS, 0.01, ["ends"]),
    (Expectation(reached_goal=True), METRICS, 0.01, ["reached goal"]),
    (Expectation(events=(("->land", "battery low"),)), METRICS, 0.01, ["event"]),       # no such event
    (Expectation(events=(("->land",), ("->hold",)), in_order=True), METRICS, 0.01, ["event order"]),
    (Expectation(no_events=(("->hold",),)), METRICS, 0.01, ["no event"]),
    (Expectation(deadline_misses_at_least=10), METRICS, 0.01, ["deadline misses"]),
    (Expectation(), {**METRICS, "collisions": 1}, 0.01, ["collisions"]),
    (Expectation(), {**METRICS, "collisions": None}, 0.01, ["collisions"]),              # no truth: not clean
    (Expectation(), {**METRICS, "workspace_breaches": 2}, 0.01, ["workspace breaches"]),
    (Expectation(workspace_breach=True), METRICS, 0.01, ["workspace breaches"]),         # the push must carry it out
    (Expectation(), {**METRICS, "outcome": "aborted: onboard exited"}, 0.01, ["run"]),
])
def test_each_item_fails_when_the_flight_says_otherwise(tmp_path: Path, exp: Expectation, metrics: dict,
                                                        z: float, failed: list[str]) -> None:
    assert _failed(exp, _run(tmp_path, z_final=z), metrics) == failed


def test_the_report_marks_a_failed_fault_red_and_names_the_check(tmp_path: Path) -> None:
    run = _run(tmp_path)
    checks = check(Expectation(ends="flying"), run, METRICS)
    from dataclasses import asdict

    doc = write_report([{"name": "mocap_dropout_1s", "description": "d", "kinds": ["mocap_dropout"],
                         "green": all(c.ok for c in checks), "checks": [asdict(c) for c in checks], "wall_s": 1.0}],
                       tmp_path)
    assert doc["all_green"] is False
    md = (tmp_path / "faults.md").read_text()
    assert "**0 of 1 green.**" in md and "**red**" in md and "ends: wanted flying, saw landed" in md


def test_unknown_fault_names_and_misspelt_expectation_keys_are_refused() -> None:
    with pytest.raises(ConfigError, match="unknown fault scenario"):
        fault_scenarios(["mocap_dropout_2s"])
    assert Expectation.model_fields["workspace_breach"].default is False  # by default none is allowed
    with pytest.raises(ValueError, match="did you mean 'ends'"):
        Expectation.model_validate({"end": "landed"})  # a misspelt key
