"""Goals and commands over the wire against a stand-in onboard queryable; the goal programs' geometry."""

from __future__ import annotations

import math
import threading
import time

import numpy as np
import pytest

from groundstation.client import GroundClient, InvalidGoalError, NoAnswerError
from groundstation.config import GroundConfig
from groundstation.goals import EllipseProgram, GoalIntent, GoalRunner, RouteProgram, WaypointProgram, make_program
from groundstation.ground import GroundStation
from mavp.flightlog import FlightLog, read_records
from mavp.wire import GoalOrbit, GoalRequest, GoalRoute, Reply, VehicleState, key

from ._helpers import VEHICLE, StandInOnboard, wait_for


def inside_workspace(req: object) -> tuple[bool, str]:
    if isinstance(req, GoalRequest) and req.pos_enu_m[2] > 2.6:
        return False, "goal outside the workspace (z > 2.6 m)"
    return True, ""


def test_a_goal_gets_the_onboard_reply_accepted_or_rejected_with_its_reason(hub, ground_session):
    onboard = StandInOnboard(hub, decide=inside_workspace)
    client = GroundClient(ground_session, VEHICLE, timeout_s=5.0)
    ok = client.send_goal((1.0, -0.5, 1.2))
    assert ok.accepted and ok.reason == ""
    bad = client.send_goal((1.0, 0.0, 3.0))
    assert not bad.accepted and "outside the workspace" in bad.reason
    assert [g.pos_enu_m for g in onboard.goals][-2:] == [(1.0, -0.5, 1.2), (1.0, 0.0, 3.0)]
    assert onboard.goals[-1].goal_id > onboard.goals[-2].goal_id   # a new goal, a larger id
    onboard.close()


def test_a_goal_that_nobody_answers_times_out_and_says_so(ground_session):
    client = GroundClient(ground_session, VEHICLE, timeout_s=0.5)
    with pytest.raises(NoAnswerError, match="no onboard process answered mavp/testv/goal"):
        client.send_goal((0.0, 0.0, 1.0))


def test_an_onboard_that_is_reached_but_never_replies_times_out(hub, ground_session):
    gate = threading.Event()
    seen = []

    def never(query: object) -> None:
        seen.append(query)
        gate.wait(3.0)   # hold the query past the client's timeout, then drop it
    q = hub.declare_queryable(key(VEHICLE, "goal"), never)
    client = GroundClient(ground_session, VEHICLE, timeout_s=1.0)
    with pytest.raises(NoAnswerError, match="did not reply"):
        client.send_goal((0.0, 0.0, 1.0))
    gate.set()
    assert seen
    q.undeclare()


def test_a_goal_with_nan_is_refused_before_it_is_sent(hub, ground_session):
    onboard = StandInOnboard(hub)
    client = GroundClient(ground_session, VEHICLE, timeout_s=2.0)
    for bad in [(math.nan, 0.0, 1.0), (0.0, math.inf, 1.0), (1.0, 2.0)]:
        with pytest.raises(InvalidGoalError):
            client.send_goal(bad)
    assert client.send_goal((0.0, 0.0, 1.0)).accepted
    assert len(onboard.goals) == 1
    onboard.close()


def test_commands_reach_the_cmd_queryable_and_unknown_ones_are_refused(hub, ground_session):
    onboard = StandInOnboard(hub, decide=lambda r: (getattr(r, "command", "") != "land", "not flying"))
    client = GroundClient(ground_session, VEHICLE, timeout_s=5.0)
    assert client.send_command("arm").accepted
    assert client.send_command("takeoff").accepted
    land = client.send_command("land")
    assert not land.accepted and land.reason == "not flying"
    assert [c.command for c in onboard.commands] == ["arm", "takeoff", "land"]
    with pytest.raises(ValueError, match="unknown command"):
        client.send_command("flip")
    onboard.close()


def test_the_ellipse_goal_lies_on_the_thesis_ellipse_goes_anticlockwise_with_period_8_s():
    e = EllipseProgram()   # thesis VI-B.2 defaults
    ts = np.linspace(0.0, 8.0, 81)
    pts = np.array([e.position(t) for t in ts])
    assert np.allclose((pts[:, 0] / 1.6) ** 2 + (pts[:, 1] / 0.4) ** 2, 1.0)
    assert np.allclose(pts[:, 2], 1.4)
    assert np.allclose(pts[0], pts[-1])                                  # period 8 s
    assert np.allclose(e.position(2.0), (0.0, 0.4, 1.4), atol=1e-12)    # a quarter turn: +y side first
    cross = pts[:-1, 0] * pts[1:, 1] - pts[:-1, 1] * pts[1:, 0]
    assert np.all(cross > 0)                                             # anticlockwise seen from above
    cw = EllipseProgram(anticlockwise=False)
    assert np.allclose(cw.position(2.0), (0.0, -0.4, 1.4), atol=1e-12)
    assert e.period_s == pytest.approx(0.1)                             # re-sent at 10 Hz


def test_the_moving_goal_is_sent_as_its_orbit_with_one_goal_id(hub, ground_session):
    # the ellipse goes out whole (GoalOrbit) and the onboard process moves the goal on its own clock: sampled
    # here it moved on the ground station's wall clock, at another speed than a lock-step simulation's
    onboard = StandInOnboard(hub)
    client = GroundClient(ground_session, VEHICLE, timeout_s=2.0)
    assert client.send_command("arm").accepted   # routes are up
    runner = GoalRunner(EllipseProgram(period_s=6.0), client)
    runner.start()
    assert wait_for(lambda: len(onboard.goals) >= 3)
    runner.stop()
    goals = list(onboard.goals)
    assert len({g.goal_id for g in goals}) == 1
    assert all(g.orbit == GoalOrbit((0.0, 0.0), (1.6, 0.4), 1.4, 6.0, True, 0.0) for g in goals)
    assert all(g.pos_enu_m == (1.6, 0.0, 1.4) for g in goals)           # its start, orbit.position(0)
    with pytest.raises(InvalidGoalError, match="period_s"):
        client.send_goal((1.6, 0.0, 1.4), orbit=GoalOrbit((0.0, 0.0), (1.6, 0.4), 1.4, 0.0))
    onboard.close()


def state_at(pos: tuple[float, float, float]) -> VehicleState:
    return VehicleState(time.time(), "flying", "GUIDED", True, pos, (0.0, 0.0, 0.0), pos, (0.0, 0.0), True)


def test_waypoints_advance_only_once_accepted_and_the_vehicle_is_within_tolerance():
    wps = ((0.0, 0.0, 1.0), (2.0, 0.0, 1.0))
    prog = WaypointProgram(wps, tolerance_m=0.2, resend_s=1.0)
    first = prog.step(0.0, None)
    assert first == GoalIntent(0, wps[0])
    assert prog.step(0.1, state_at(wps[0])) is None             # not accepted yet, not re-sent yet
    prog.on_reply(first, Reply(0.0, True))
    assert prog.step(0.2, state_at((0.0, 0.3, 1.0))) is None    # 0.3 m away: not there
    second = prog.step(0.3, state_at((0.0, 0.15, 1.0)))         # within 0.2 m: next waypoint
    assert second == GoalIntent(1, wps[1])
    prog.on_reply(second, Reply(0.0, True))
    assert prog.step(0.4, state_at((2.0, 0.0, 1.1))) is None
    assert prog.done


def test_with_onboard_false_the_ground_station_sends_each_waypoint_as_the_vehicle_state_reaches_it(
        hub, ground_session, tmp_path):
    cfg = GroundConfig.model_validate({
        "vehicle": VEHICLE, "log_path": None, "mocap": {"kind": "sim"},
        "goal": {"kind": "waypoints", "waypoints_m": [[0, 0, 1], [1, 0, 1], [1, 1, 1]], "tolerance_m": 0.1,
                 "onboard": False}})
    onboard = StandInOnboard(hub)
    stop = threading.Event()
    log = FlightLog(tmp_path / "ground.mcap", "ground")
    with GroundStation(cfg, ground_session, log=log) as station:
        th = threading.Thread(target=station.run, kwargs={"stop": stop}, daemon=True)
        th.start()
        for i, wp in enumerate([(0.0, 0.0, 1.0), (1.0, 0.0, 1.0), (1.0, 1.0, 1.0)]):
            def legs() -> int:
                return len({g.goal_id for g in onboard.goals})

            def arrive(wp: tuple[float, float, float] = wp) -> bool:
                onboard.publish_state(wp)
                state = station.client.state
                return state is not None and state.pos_enu_m == wp
            assert wait_for(lambda i=i: legs() >= i + 1)  # type: ignore[misc]
            assert onboard.goals[-1].pos_enu_m == wp
            time.sleep(0.1)
            assert legs() == i + 1     # no advance before arrival
            assert wait_for(arrive)
        assert wait_for(lambda: station.runner is not None and station.runner.program.done)
        ids = [g.goal_id for g in onboard.goals]
        assert ids == sorted(ids)
        stop.set()
        th.join(timeout=5)
    log.close()
    onboard.close()
    sent = [r.data for r in read_records(tmp_path / "ground.mcap", {"/ground/goal"})
            if r.data and r.data["accepted"] is not None]   # (a send before the route existed has no reply)
    assert [d["pos_enu_m"] for d in sent] == [[0, 0, 1], [1, 0, 1], [1, 1, 1]]
    assert all(d["accepted"] for d in sent) and [d["goal_id"] for d in sent] == ids


def test_a_waypoint_list_goes_out_once_as_a_route_the_onboard_process_flies_itself(hub, ground_session):
    # the default: one GoalRoute, answered once; the legs are switched onboard (on the vehicle's own clock)
    prog = make_program(GroundConfig.model_validate({
        "vehicle": VEHICLE, "goal": {"kind": "waypoints", "waypoints_m": [[0, 0, 1], [1, 0, 1]],
                                     "tolerance_m": 0.1, "loop": True}}).goal)
    assert isinstance(prog, RouteProgram)
    onboard = StandInOnboard(hub)
    client = GroundClient(ground_session, VEHICLE, timeout_s=2.0)
    assert client.send_command("arm").accepted   # routes are up
    runner = GoalRunner(prog, client)
    runner.start()
    assert wait_for(lambda: prog.done)
    time.sleep(0.3)
    runner.stop()
    assert len(onboard.goals) == 1
    g = onboard.goals[0]
    assert g.route == GoalRoute(((0.0, 0.0, 1.0), (1.0, 0.0, 1.0)), 0.1, True) and g.pos_enu_m == (0.0, 0.0, 1.0)
    with pytest.raises(InvalidGoalError, match="tolerance_m"):
        client.send_goal((0.0, 0.0, 1.0), route=GoalRoute(((0.0, 0.0, 1.0),), tolerance_m=0.0))
    with pytest.raises(ValueError, match="no waypoints"):
        RouteProgram(())
    onboard.close()
