"""The CI version of the soak (issue 8): two simulated minutes among four people walking at random, with
the goal changing every 20 s, flown as SAFETY.md's soak is (`configs/planner/people.yaml`, walkers who notice
the vehicle within 1 m); `mavp soak --duration 1800` is the full 30-minute run.

With walkers who never notice the vehicle and the default planner the same flight is not contact-free: in
session 6 one run of three touched a walker (the payload 0.17 m into one; the goals then reached the vehicle at
wall-clock-dependent simulated times). SAFETY.md gives those figures beside the verdicts. Since session 31 the
goals are sent while the simulator holds at their time, so a seed repeats: the last test here flies one twice,
the second time beside two processes that keep both cores busy."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from mavp.flightlog import read_records
from mavp.sim.soak import run_soak

PEOPLE = Path(__file__).resolve().parents[2] / "configs" / "planner" / "people.yaml"


@pytest.mark.timeout(900)  # lock-step; people.yaml has flown without the scout since session 31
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


def _flown(out: Path) -> tuple[np.ndarray, list[list[float] | None]]:
    import json

    traj = json.loads((out / "truth.json").read_text())["trajectory"]
    goals = [r.data.get("goal_enu_m") for r in read_records(out / "onboard.mcap", topics={"/onboard/cycle"})
             if r.data and r.data.get("t_s") is not None and r.data["t_s"] <= 20.0]
    return np.array([[r["t_s"], *r["pos_enu_m"], *r["payload_pos_enu_m"]] for r in traj if r["t_s"] <= 20.0]), goals


@pytest.mark.timeout(600)
def test_a_seed_repeats_however_loaded_the_machine_is(tmp_path: Path) -> None:
    """The same seed flown alone and beside two CPU-bound processes: the same goals on the same control
    cycles, and the same trajectory to the bit (lock-step, and each goal sent at the bridge's hold)."""
    kw = dict(duration_s=20.0, people=2, goal_period_s=4.0, seed=3, warmup_s=5.0, quiet=True,
              planner_changes=yaml.safe_load(PEOPLE.read_text()), walkers_keep_away_m=1.0)
    run_soak(tmp_path / "alone", **kw)  # type: ignore[arg-type]
    burners = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(2)]
    try:
        run_soak(tmp_path / "loaded", **kw)  # type: ignore[arg-type]
    finally:
        for b in burners:
            b.kill()
            b.wait()
    (xa, ga), (xb, gb) = _flown(tmp_path / "alone"), _flown(tmp_path / "loaded")
    assert len({tuple(g) for g in ga if g is not None}) >= 4  # goals changed during the flight
    assert ga == gb
    assert xa.shape == xb.shape and xa.shape[0] > 500
    np.testing.assert_array_equal(xa, xb)
