"""The whole stack as real processes on loopback: ground (Zenoh hub), bridge (UDP MAVLink), onboard."""

from __future__ import annotations

import json
import os
import signal
from pathlib import Path

import numpy as np
import zenoh
from pymavlink import mavutil

from mavp.flightlog import read_records
from mavp.wire import GoalOrbit, GoalRequest, GoalRoute, encode, key, mocap_key
from onboard.model.layout import POS, VEL
from tests.stack._stack import BASE, events, running_stack, scenario, wait_for

MAV = mavutil.mavlink


def _cycles(path: Path) -> list[dict]:
    return [r.data for r in read_records(path, topics={"/onboard/cycle"}) if r.data is not None]


def test_the_stack_flies_refuses_bad_goals_and_input_and_yields_to_the_pilot(tmp_path: Path) -> None:
    import socket

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        gcs_port = s.getsockname()[1]
    gcs = mavutil.mavlink_connection(f"udpin:127.0.0.1:{gcs_port}", source_system=255)
    try:
        with running_stack(tmp_path, scenario(), extra_mavlink=(f"udpout:127.0.0.1:{gcs_port}",)) as (run, client):
            # the three processes find each other
            wait_for(lambda: {"onboard", "ground", "bridge"} <= client.peers, 60, "all three peers", run)
            # a goal outside the workspace is rejected with its reason
            reply = client.send_goal((9.0, 0.0, 1.0))
            assert not reply.accepted and "outside the workspace" in reply.reason
            # so is a moving goal whose ellipse leaves it anywhere (here at y = +-2.5 m; the room's is 1.5 m)
            reply = client.send_goal((0.5, 0.0, 1.2), orbit=GoalOrbit((0.0, 0.0), (0.5, 2.5), 1.2, 8.0))
            assert not reply.accepted and "moving goal" in reply.reason and "outside the workspace" in reply.reason
            # and a route with a waypoint outside it, named by its number
            reply = client.send_goal((0.5, 0.0, 1.2), route=GoalRoute(((0.5, 0.0, 1.2), (0.5, 2.5, 1.2))))
            assert not reply.accepted and "route waypoint 2" in reply.reason and "outside the workspace" in reply.reason
            # malformed wire messages are counted and ignored
            session = client.session
            session.put(mocap_key(run.vehicle_ns, "vehicle"), b"\x00garbage")
            bad = list(session.get(key(run.vehicle_ns, "goal"), payload=b"\x93\x01\x02", timeout=5.0))
            assert bad and bad[0].ok is not None
            t0 = run.take_off(client)
            wait_for(lambda: client.status is not None and client.status.wire_malformed >= 2, 20,
                     "the malformed messages to be counted", run)
            reply = client.send_goal((1.0, 0.0, 1.2))
            assert reply.accepted, reply.reason
            wait_for(lambda: client.state.flight_state == "nmpc", 20, "NMPC flight", run)
            wait_for(lambda: client.state.stamp_s > t0 + 1.0, 30, "one second of flight", run)
            # a pilot's mode change (a second ground station on the autopilot) stops the setpoint stream
            gcs.wait_heartbeat(timeout=10)
            gcs.mav.command_long_send(1, 1, MAV.MAV_CMD_DO_SET_MODE, 0, MAV.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                                      5, 0, 0, 0, 0, 0)  # LOITER
            wait_for(lambda: client.state.flight_state == "pilot", 20, "the onboard side to yield", run)
            t_pilot = client.state.stamp_s
            wait_for(lambda: client.state.stamp_s > t_pilot + 1.0, 30, "a second under pilot control", run)
    finally:
        gcs.close()
    cycles = _cycles(tmp_path / "onboard.mcap")
    flying = [c for c in cycles if c["state"] == "nmpc"]
    assert flying and all(c["setpoint"] is not None for c in flying)
    # the task starts from rest at the take-off height (1.0 m), not from the take-off's climb at 0.85 m
    x = np.asarray(flying[0]["estimate"]["x"])
    assert abs(x[POS][2] - 1.0) < 0.1 and np.linalg.norm(x[VEL]) < 0.1
    first_pilot = next(i for i, c in enumerate(cycles) if c["state"] == "pilot")
    after = cycles[first_pilot:]
    assert len(after) > 10 and all(c["setpoint"] is None for c in after)


def test_without_attitude_from_the_autopilot_no_setpoint_goes_out_until_it_streams(tmp_path: Path) -> None:
    """An autopilot that streams no ATTITUDE (SR0_EXTRA1 = 0 on the onboard link) gives no heading to hold:
    the onboard side sends no setpoint and says why, once; when a ground station turns the stream on, it flies."""
    import socket

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        gcs_port = s.getsockname()[1]
    gcs = mavutil.mavlink_connection(f"udpin:127.0.0.1:{gcs_port}", source_system=255)
    sc = scenario(autopilot_params={"SR0_EXTRA1": 0})
    try:
        with running_stack(tmp_path, sc, extra_mavlink=(f"udpout:127.0.0.1:{gcs_port}",)) as (run, client):
            run.take_off(client)
            assert client.send_goal((0.5, 0.0, 1.0)).accepted
            wait_for(lambda: any("no ATTITUDE" in e for e in events(client)), 30, "the no-heading event", run)
            wait_for(lambda: client.state.flight_state == "nmpc", 20, "the planner's take-over", run)
            t_quiet = client.state.stamp_s
            wait_for(lambda: client.state.stamp_s > t_quiet + 1.0, 30, "a second without ATTITUDE", run)
            assert np.linalg.norm(np.asarray(client.state.pos_enu_m)[:2] - BASE["start_enu_m"][:2]) < 0.1
            gcs.wait_heartbeat(timeout=10)
            gcs.mav.param_set_send(1, 1, b"SR0_EXTRA1", 20, MAV.MAV_PARAM_TYPE_INT16)
            wait_for(lambda: np.linalg.norm(np.asarray(client.state.pos_enu_m) - (0.5, 0.0, 1.0)) < 0.2, 60,
                     "the flight to the goal once ATTITUDE streams", run)
    finally:
        gcs.close()
    cycles = _cycles(tmp_path / "onboard.mcap")
    planned = [c for c in cycles if c["state"] == "nmpc"]
    quiet = [c for c in planned if c["autopilot_attitude_ned_rad"] is None]  # before the first ATTITUDE
    assert len(quiet) >= 5 and all(c["setpoint"] is not None and not c["setpoint_sent"] for c in quiet)
    flown = [c for c in planned if c["autopilot_attitude_ned_rad"] is not None]
    # the cycle in which the first ATTITUDE came (after its send decision, before its record) sent nothing
    assert len(flown) > 10 and all(c["setpoint_sent"] for c in flown[1:])
    logged = [r.data["text"] for r in read_records(tmp_path / "onboard.mcap", topics={"/events"})]
    assert sum("no ATTITUDE" in e for e in logged) == 1  # the onboard log keeps every event (the client the last few)


def test_stopping_mocap_holds_level_then_lands_in_the_simulated_vehicle(tmp_path: Path) -> None:
    # mocap goes dark 3 s after the start and stays dark (the simulated mocap system's outage)
    sc = scenario(fidelity={"mocap": {"outages_s": [[5.0, 1.0e6]]}})
    with running_stack(tmp_path, sc) as (run, client):
        run.take_off(client)
        wait_for(lambda: any("mocap stale" in e and "hold" in e for e in events(client)), 60, "HOLD", run)
        wait_for(lambda: any("mocap stale" in e and "land" in e for e in events(client)), 60, "LAND", run)
        # the autopilot lands the vehicle itself (the onboard side only asked for LAND and fell silent)
        wait_for(lambda: any("touched down" in e for e in events(client)), 60, "touch-down", run)
        wait_for(lambda: not client.state.armed, 30, "the autopilot's disarm after touch-down", run)
    truth = json.loads((tmp_path / "truth.json").read_text())
    assert truth["final"]["pos_enu_m"][2] < 0.05 and not truth["final"]["armed"]
    assert truth["clearance"]["collision_count"] == 0
    cycles = _cycles(tmp_path / "onboard.mcap")
    holds = [c for c in cycles if c["state"] == "hold"]
    # HOLD flies the rest of the last plan (at most its 0.9 s horizon), then holds level
    t_plan = max(c["t_s"] for c in cycles if c.get("plan") is not None and c["t_s"] <= holds[0]["t_s"])
    level = {"pitch_cmd_rad": 0.0, "roll_cmd_rad": 0.0, "climb_rate_cmd_m_s": 0.0}
    assert holds and all(c["setpoint"] == level for c in holds if c["t_s"] >= t_plan + 0.9 - 1e-6)
    i_hold = next(i for i, c in enumerate(cycles) if c["state"] == "hold")
    i_land = next(i for i, c in enumerate(cycles) if c["state"] == "land")
    assert i_hold < i_land
    dt_hold = cycles[i_land]["t_s"] - cycles[i_hold]["t_s"]
    assert 0.6 <= dt_hold <= 1.0  # stale > 0.2 s -> hold, > 1.0 s -> land


def test_losing_the_ground_station_finishes_the_goal_then_hovers_and_a_killed_onboard_leaves_its_log(
        tmp_path: Path) -> None:
    # mocap straight from the simulator, so killing the ground station loses only the ground link
    with running_stack(tmp_path, scenario(), mocap_via_ground=False) as (run, client):
        run.take_off(client)
        assert client.send_goal((1.0, 0.3, 1.2)).accepted
        wait_for(lambda: client.state.flight_state == "nmpc", 20, "NMPC flight", run)
        ground = run.procs.pop("ground").popen  # killed on purpose: no longer watched
        ground.send_signal(signal.SIGKILL)
        ground.wait(10)
        wait_for(lambda: any("ground link lost" in e for e in events(client)), 30, "link loss seen", run)
        wait_for(lambda: client.state.flight_state == "hover", 60, "hover after the goal", run)
        s = client.state
        assert abs(s.pos_enu_m[0] - 1.0) < 0.25 and abs(s.pos_enu_m[1] - 0.3) < 0.25
        onboard = run.procs.pop("onboard").popen
        os.kill(onboard.pid, signal.SIGKILL)
        onboard.wait(10)
    cycles = _cycles(tmp_path / "onboard.mcap")
    assert len(cycles) > 50
    states = [c["state"] for c in cycles]
    assert "nmpc" in states and "hover" in states
    ts = [c["t_s"] for c in cycles if c["t_s"] is not None]
    assert ts == sorted(ts)  # a consistent prefix of the flight, up to the last complete chunk


def test_a_goal_request_with_nan_does_not_decode_and_is_refused(tmp_path: Path) -> None:
    payload = encode(GoalRequest(stamp_s=0.0, goal_id=1, pos_enu_m=(float("nan"), 0.0, 1.0)))
    from mavp.wire import WireError, decode

    try:
        decode(payload)
    except WireError as exc:
        assert "non-finite" in str(exc)
    else:  # pragma: no cover
        raise AssertionError("a NaN goal decoded")
    assert zenoh is not None
