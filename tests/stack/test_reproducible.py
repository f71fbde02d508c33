"""Lock-step runs of the three-process stack repeat exactly, on the mismatched plant too.

A seed must name one flight: campaigns compare methods and plants across seeds, and a flight that cannot
be flown again cannot be debugged. Two faults made the same seed fly differently (3.22 s vs 3.48 s to the
goal on the simple task): a lock-step cycle could start before the payload of its newest mocap frame had
arrived (the handshake counted any body; the vehicle went out first), and a frame the new setpoint let the
simulator produce could be fused before that setpoint was in the estimator's command record.

Also checked here: the onboard process holds the heading the vehicle had at start. It read the heading
before any ATTITUDE had come, held 0 (north) and yawed every flight 90 degrees after the take-off.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from mavp.eval.realism import apply_variant
from mavp.flightlog import read_records
from mavp.sim.run import run_scenario
from mavp.sim.scenario import Scenario, load_scenario


def _fly(out: Path) -> tuple[dict[str, Any], dict[str, Any]]:
    data = load_scenario("simple_task").model_dump(mode="json", exclude_none=True)
    data.update(duration_s=7.0, end={"hold_at_goal_s": 0.5, "land": False})
    sc = apply_variant(Scenario.model_validate(data), "mismatch", seed=1)
    m = run_scenario(sc, out, quiet=True)
    return m, json.loads((out / "truth.json").read_text())


def test_the_same_seed_flies_the_same_on_the_mismatched_plant_and_the_heading_is_held(tmp_path: Path) -> None:
    m1, truth1 = _fly(tmp_path / "first")
    m2, truth2 = _fly(tmp_path / "second")
    traj1, traj2 = truth1["trajectory"], truth2["trajectory"]
    assert m1["reached_goal"] and m1["collisions"] == 0
    # every truth sample, bit for bit, as far as both runs went (the runner stops the processes on the
    # wall clock once the hold at the goal is done, so one run may record a sample or two more)
    n = min(len(traj1), len(traj2))
    assert traj1[n - 1]["t_s"] > truth1["mission_start_s"] + m1["time_to_goal_s"]  # past the arrival
    assert traj1[:n] == traj2[:n]
    assert m1["time_to_goal_s"] == m2["time_to_goal_s"]
    yaws = [r.data["autopilot_attitude_ned_rad"][2] for r in
            read_records(tmp_path / "first" / "onboard.mcap", topics={"/onboard/cycle"})
            if r.data["state"] in ("hover", "nmpc")]
    assert len(yaws) > 50
    # the start heading (the bridge's 90 deg), to within what the Euler yaw of a 14-degree tilt wanders
    # (measured 6.4 deg at most; the old code held 0 deg, 90 deg off)
    assert max(abs(y - math.pi / 2) for y in yaws) < math.radians(10.0)
