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
from onboard.safety.fsm import FailsafeConfig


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


def test_a_moving_goal_moves_on_simulated_time_from_the_planners_take_over(tmp_path: Path) -> None:
    # thesis VI-B.2's ellipse, period 8 s: streamed by the ground station on its wall clock it moved at
    # whatever speed the lock-step run had (session 7: 1.02-1.25 x real time, a lap of 8.2-10 s simulated)
    data = load_scenario("two_people").model_dump(mode="json", exclude_none=True)
    data.update(duration_s=13.0)
    m = run_scenario(Scenario.model_validate(data), tmp_path / "orbit", quiet=True)
    assert m["collisions"] == 0
    cycles = [r.data for r in read_records(tmp_path / "orbit" / "onboard.mcap", topics={"/onboard/cycle"})
              if r.data["t_s"] > 0]
    first_nmpc = next(c["t_s"] for c in cycles if c["state"] == "nmpc")
    # the planner takes over once the hover has settled (at most the settle timeout after the take-off): the
    # vehicle hovers at the goal's start point, and a goal that has not moved yet does not count as reached
    # (it did: the task then waited for the vehicle to drift 0.2 m off, and began 3.75-43.5 s into the flight)
    first_hover = next(c["t_s"] for c in cycles if c["state"] == "hover")
    assert first_nmpc <= first_hover + FailsafeConfig().takeoff_settle_timeout_s + 0.1
    before = [c for c in cycles if c["t_s"] <= first_nmpc and c["goal_enu_m"] is not None]
    assert before and all(c["goal_enu_m"] == [1.6, 0.0, 1.4] for c in before)   # waits at its start
    moving = [c for c in cycles if c["t_s"] > first_nmpc]
    assert moving[-1]["t_s"] - first_nmpc > 6.0
    t0 = moving[0]["t_s"]
    for c in moving:
        phi = 2.0 * math.pi * (c["t_s"] - t0) / 8.0
        assert math.dist(c["goal_enu_m"], (1.6 * math.cos(phi), 0.4 * math.sin(phi), 1.4)) < 1e-9, c["t_s"]


def test_the_goal_is_in_before_the_take_off_even_when_the_ground_stations_resend_comes_late(tmp_path: Path) -> None:
    # the ground station's first send finds no onboard process yet; its re-send follows on the wall clock.
    # Under load that fell after the hover, and the mission began whenever it came (a head-on goal was then
    # refused: the person had walked on). Here the re-send comes 8 s late, long after a take-off's ~1 s.
    data = load_scenario("simple_task").model_dump(mode="json", exclude_none=True)
    data.update(duration_s=7.0, end={"hold_at_goal_s": 0.5, "land": False})
    data["goal"] = {**data["goal"], "resend_s": 8.0}
    m = run_scenario(Scenario.model_validate(data), tmp_path / "late", quiet=True)
    events = [r.data["text"] for r in read_records(tmp_path / "late" / "onboard.mcap", topics={"/events"})]
    accepted = next(i for i, e in enumerate(events) if "accepted" in e and e.startswith("goal"))
    arming = next(i for i, e in enumerate(events) if e.startswith("idle->arming"))
    assert accepted < arming, events
    assert m["reached_goal"] and m["collisions"] == 0


def _fly_route(out: Path) -> tuple[dict[str, Any], list[str], dict[str, Any]]:
    data = load_scenario("simple_task").model_dump(mode="json", exclude_none=True)
    data.update(duration_s=14.0, obstacles=[], end={"hold_at_goal_s": 0.5, "land": False},
                goal={"kind": "waypoints", "waypoints_m": [[-0.5, 0.0, 1.0], [0.5, 0.5, 1.2], [1.5, 0.0, 1.0]],
                      "tolerance_m": 0.2})
    m = run_scenario(Scenario.model_validate(data), out, quiet=True)
    events = [r.data["text"] for r in read_records(out / "onboard.mcap", topics={"/events"})]
    return m, events, json.loads((out / "truth.json").read_text())


def test_a_waypoint_route_is_flown_onboard_leg_by_leg_and_repeats(tmp_path: Path) -> None:
    # the legs switch on the vehicle's own clock (GoalRoute): switched by the ground station as it saw the
    # vehicle's state arrive, each switch waited on the link, and a lock-step run did not repeat
    m1, events, truth1 = _fly_route(tmp_path / "first")
    legs = [e for e in events if e.startswith("route leg")]
    assert legs == ["route leg 2/3: (0.5, 0.5, 1.2)", "route leg 3/3: (1.5, 0.0, 1.0)"], events
    assert any("a route of 3 waypoints, the first (-0.5, 0.0, 1.0)" in e for e in events)
    assert m1["reached_goal"] and m1["collisions"] == 0
    m2, _, truth2 = _fly_route(tmp_path / "second")
    n = min(len(truth1["trajectory"]), len(truth2["trajectory"]))
    assert truth1["trajectory"][:n] == truth2["trajectory"][:n]
    assert m1["time_to_goal_s"] == m2["time_to_goal_s"]
