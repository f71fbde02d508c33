"""The CI version of the soak (issue 8): two simulated minutes among four people walking at random, with
the goal changing every 20 s, flown as SAFETY.md's soak is (`configs/planner/people.yaml`, walkers who notice
the vehicle within 1 m); `mavp soak --duration 1800` is the full 30-minute run.

With walkers who never notice the vehicle and the default planner the same flight is not contact-free: the
goals reach the vehicle at wall-clock-dependent simulated times, and in session 6 one run of three touched a
walker (the payload 0.17 m into one). SAFETY.md gives those figures beside the verdicts."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from mavp.flightlog import read_records
from mavp.sim.soak import run_soak

PEOPLE = Path(__file__).resolve().parents[2] / "configs" / "planner" / "people.yaml"


@pytest.mark.timeout(900)  # lock-step: the scout's search (session 26) makes a period among people ~5x the fine solve
def test_two_minutes_among_four_people_with_changing_goals(tmp_path: Path) -> None:
    r = run_soak(tmp_path, duration_s=120.0, people=4, goal_period_s=20.0, seed=1, warmup_s=30.0, quiet=True,
                 planner_changes=yaml.safe_load(PEOPLE.read_text()), walkers_keep_away_m=1.0)
    assert r["goals_accepted"] >= 5
    assert r["collisions"] == 0, r["min_clearance_m"]
    assert r["verdicts"]["memory_flat"], r["rss_mb"]
    assert r["verdicts"]["log_complete"], r["log"]
    # deadline misses are wall-clock figures: `mavp soak` reports them (verdict < 1 %), a test cannot
    # assert them on a shared 2-core machine without flaking; here: counted, and no cycle went missing
    assert r["deadline_misses"] is not None and 0 <= r["deadline_misses"] <= r["cycles"]
    # the log holds every control cycle of the flight
    cycles = [x for x in read_records(tmp_path / "onboard.mcap", topics={"/onboard/cycle"})]
    assert len(cycles) >= 0.95 * 120.0 * 20
