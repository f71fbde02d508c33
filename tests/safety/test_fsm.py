"""The onboard flight state machine: the thesis' sequence and each failsafe's trigger and action."""

from __future__ import annotations

import math
from dataclasses import replace

from onboard.safety.fsm import (
    Command,
    FailsafeConfig,
    FlightState,
    FlightStateMachine,
    Inputs,
    Request,
    SetpointSource,
)

BASE = Inputs(t_s=0.0, autopilot_mode="GUIDED", armed=False, landed=True, altitude_m=0.0, mocap_age_s=0.01,
              planner_failures=0, ground_link_age_s=0.05, goal_reached=False, has_goal=False)


def _fly_to_hover(fsm: FlightStateMachine, speed_m_s: float = 0.0) -> float:
    d = fsm.update(replace(BASE, command=Command.TAKEOFF))
    assert d.state is FlightState.ARMING and d.request is Request.ARM
    d = fsm.update(replace(BASE, t_s=0.1, armed=True))
    assert d.state is FlightState.TAKEOFF and d.request is Request.TAKEOFF
    d = fsm.update(replace(BASE, t_s=2.0, armed=True, landed=False, altitude_m=1.02, speed_m_s=speed_m_s))
    assert d.state is FlightState.HOVER and d.setpoint is SetpointSource.POSITION_HOLD
    return 2.0


def test_the_thesis_sequence_idle_armed_takeoff_hover_nmpc_land() -> None:
    fsm = FlightStateMachine()
    t = _fly_to_hover(fsm)
    air = replace(BASE, armed=True, landed=False, altitude_m=1.0)
    d = fsm.update(replace(air, t_s=t + 0.05, has_goal=True))
    assert d.state is FlightState.NMPC and d.setpoint is SetpointSource.PLANNER
    d = fsm.update(replace(air, t_s=t + 0.1, has_goal=True, command=Command.LAND))
    assert d.state is FlightState.LAND and d.request is Request.LAND and d.setpoint is SetpointSource.NONE
    d = fsm.update(replace(air, t_s=t + 3.0, autopilot_mode="LAND", landed=True, armed=False))
    assert d.state is FlightState.LANDED


def test_after_take_off_a_goal_waits_until_the_vehicle_has_settled() -> None:
    fsm = FlightStateMachine()
    t = _fly_to_hover(fsm, speed_m_s=0.8)  # take-off is complete within 0.15 m of its height, still climbing
    climbing = replace(BASE, armed=True, landed=False, altitude_m=1.0, has_goal=True, speed_m_s=0.6)
    d = fsm.update(replace(climbing, t_s=t + 0.05))
    assert d.state is FlightState.HOVER and d.setpoint is SetpointSource.POSITION_HOLD  # still climbing
    d = fsm.update(replace(climbing, t_s=t + 0.5, speed_m_s=0.05))
    assert d.state is FlightState.NMPC  # at rest: the task starts
    # the wait is bounded: a vehicle that never settles flies its goal after takeoff_settle_timeout_s
    fsm = FlightStateMachine(FailsafeConfig(takeoff_settle_timeout_s=1.0))
    t = _fly_to_hover(fsm, speed_m_s=0.8)
    assert fsm.update(replace(climbing, t_s=t + 0.9)).state is FlightState.HOVER
    assert fsm.update(replace(climbing, t_s=t + 1.0)).state is FlightState.NMPC
    # only the first goal after take-off waits: a later hover (the goal reached) flies the next one at once
    d = fsm.update(replace(climbing, t_s=t + 2.0, goal_reached=True))
    assert d.state is FlightState.NMPC
    assert fsm.update(replace(climbing, t_s=t + 2.1, has_goal=False)).state is FlightState.HOVER
    assert fsm.update(replace(climbing, t_s=t + 2.2)).state is FlightState.NMPC


def test_after_take_off_a_goal_waits_until_the_vehicle_is_back_over_its_take_off_point() -> None:
    """The wind drifts the autopilot's climb: at rest but 14 cm downwind, the task would start 14 cm long
    (takeoff_settle_distance_m, 5 cm by default; null: speed alone ends the wait)."""
    drifted = replace(BASE, armed=True, landed=False, altitude_m=1.0, has_goal=True, speed_m_s=0.02)
    fsm = FlightStateMachine(FailsafeConfig(takeoff_settle_distance_m=None))  # at rest is enough
    t = _fly_to_hover(fsm, speed_m_s=0.8)  # still climbing at the hand-over
    assert fsm.update(replace(drifted, t_s=t + 0.05, hold_distance_m=0.14)).state is FlightState.NMPC
    assert FailsafeConfig().takeoff_settle_distance_m == 0.05
    fsm = FlightStateMachine()
    t = _fly_to_hover(fsm, speed_m_s=0.8)
    assert fsm.update(replace(drifted, t_s=t + 0.05, hold_distance_m=0.14)).state is FlightState.HOVER
    assert fsm.update(replace(drifted, t_s=t + 1.0, hold_distance_m=0.06)).state is FlightState.HOVER
    assert fsm.update(replace(drifted, t_s=t + 1.5, hold_distance_m=0.04)).state is FlightState.NMPC
    # a hover that cannot get there (a strong wind against a weak position hold) still ends at the timeout
    fsm = FlightStateMachine(FailsafeConfig(takeoff_settle_distance_m=0.05, takeoff_settle_timeout_s=1.0))
    t = _fly_to_hover(fsm, speed_m_s=0.8)
    assert fsm.update(replace(drifted, t_s=t + 0.9, hold_distance_m=0.14)).state is FlightState.HOVER
    assert fsm.update(replace(drifted, t_s=t + 1.0, hold_distance_m=0.14)).state is FlightState.NMPC


def test_stale_mocap_holds_level_then_lands() -> None:
    fsm = FlightStateMachine()
    t = _fly_to_hover(fsm)
    air = replace(BASE, armed=True, landed=False, altitude_m=1.0, has_goal=True)
    assert fsm.update(replace(air, t_s=t + 0.05)).state is FlightState.NMPC
    d = fsm.update(replace(air, t_s=t + 0.3, mocap_age_s=0.25))
    assert d.state is FlightState.HOLD and d.setpoint is SetpointSource.LEVEL_HOLD
    d = fsm.update(replace(air, t_s=t + 1.2, mocap_age_s=1.05))
    assert d.state is FlightState.LAND and d.setpoint is SetpointSource.NONE
    assert any("mocap stale" in e for _, e in fsm.events_log)


def test_mocap_returning_within_a_second_resumes_the_goal() -> None:
    fsm = FlightStateMachine()
    t = _fly_to_hover(fsm)
    air = replace(BASE, armed=True, landed=False, altitude_m=1.0, has_goal=True)
    fsm.update(replace(air, t_s=t + 0.05))
    assert fsm.update(replace(air, t_s=t + 0.3, mocap_age_s=0.5)).state is FlightState.HOLD
    d = fsm.update(replace(air, t_s=t + 0.4, mocap_age_s=0.01))
    assert d.state is FlightState.NMPC and d.setpoint is SetpointSource.PLANNER


def test_repeated_planner_failures_hold_then_land() -> None:
    cfg = FailsafeConfig(planner_fail_hold_count=3, planner_fail_land_after_s=1.0)
    fsm = FlightStateMachine(cfg)
    t = _fly_to_hover(fsm)
    air = replace(BASE, armed=True, landed=False, altitude_m=1.0, has_goal=True)
    fsm.update(replace(air, t_s=t + 0.05))
    assert fsm.update(replace(air, t_s=t + 0.1, planner_failures=2)).state is FlightState.NMPC
    assert fsm.update(replace(air, t_s=t + 0.15, planner_failures=3)).state is FlightState.HOLD
    assert fsm.update(replace(air, t_s=t + 0.9, planner_failures=18)).state is FlightState.HOLD
    assert fsm.update(replace(air, t_s=t + 1.2, planner_failures=20)).state is FlightState.LAND


def test_a_pilot_mode_change_stops_the_setpoint_stream_at_once() -> None:
    fsm = FlightStateMachine()
    t = _fly_to_hover(fsm)
    air = replace(BASE, armed=True, landed=False, altitude_m=1.0, has_goal=True)
    fsm.update(replace(air, t_s=t + 0.05))
    d = fsm.update(replace(air, t_s=t + 0.1, autopilot_mode="LOITER"))
    assert d.state is FlightState.PILOT and d.setpoint is SetpointSource.NONE and d.request is Request.NONE
    # even when our own failsafes would fire, the pilot keeps control
    d = fsm.update(replace(air, t_s=t + 2.0, autopilot_mode="LOITER", mocap_age_s=math.inf))
    assert d.state is FlightState.PILOT and d.request is Request.NONE


def test_ground_link_loss_finishes_the_goal_then_hovers_by_default() -> None:
    fsm = FlightStateMachine()
    t = _fly_to_hover(fsm)
    air = replace(BASE, armed=True, landed=False, altitude_m=1.0, has_goal=True)
    fsm.update(replace(air, t_s=t + 0.05))
    d = fsm.update(replace(air, t_s=t + 2.0, ground_link_age_s=1.5))
    assert d.state is FlightState.NMPC and "ground link lost" in d.events
    d = fsm.update(replace(air, t_s=t + 4.0, ground_link_age_s=3.5, goal_reached=True, has_goal=False))
    assert d.state is FlightState.HOVER and d.setpoint is SetpointSource.POSITION_HOLD


def test_ground_link_loss_lands_when_configured_to() -> None:
    fsm = FlightStateMachine(FailsafeConfig(on_link_loss="land"))
    t = _fly_to_hover(fsm)
    air = replace(BASE, armed=True, landed=False, altitude_m=1.0, has_goal=True)
    d = fsm.update(replace(air, t_s=t + 2.0, ground_link_age_s=1.5))
    assert d.state is FlightState.LAND


def test_a_far_geofence_breach_and_low_battery_land() -> None:
    for change in ({"outside_workspace_m": 0.61}, {"battery_low": True}):
        fsm = FlightStateMachine()
        t = _fly_to_hover(fsm)
        air = replace(BASE, armed=True, landed=False, altitude_m=1.0)
        assert fsm.update(replace(air, t_s=t + 0.1, **change)).state is FlightState.LAND


def test_a_geofence_breach_returns_inside_then_carries_on_with_the_goal() -> None:
    fsm = FlightStateMachine()
    t = _fly_to_hover(fsm)
    air = replace(BASE, armed=True, landed=False, altitude_m=1.0, has_goal=True)
    assert fsm.update(replace(air, t_s=t + 0.05)).state is FlightState.NMPC
    assert fsm.update(replace(air, t_s=t + 0.1, outside_workspace_m=0.2)).state is FlightState.NMPC  # < margin
    d = fsm.update(replace(air, t_s=t + 0.15, outside_workspace_m=0.35))
    assert d.state is FlightState.RETURN and d.setpoint is SetpointSource.POSITION_HOLD
    assert any("geofence breached by 0.35 m" in e for e in d.events)
    d = fsm.update(replace(air, t_s=t + 1.0, outside_workspace_m=0.1))  # on its way back: still returning
    assert d.state is FlightState.RETURN and d.setpoint is SetpointSource.POSITION_HOLD
    d = fsm.update(replace(air, t_s=t + 1.5, outside_workspace_m=0.0))
    assert d.state is FlightState.NMPC and d.setpoint is SetpointSource.PLANNER  # the goal again, at once
    assert d.events == ("return->hover: back inside the geofence", "hover->nmpc: goal set")


def test_a_geofence_return_that_takes_too_long_or_goes_too_far_lands() -> None:
    for late, excess in ((5.2, 0.4), (1.0, 0.65)):
        fsm = FlightStateMachine()
        t = _fly_to_hover(fsm)
        air = replace(BASE, armed=True, landed=False, altitude_m=1.0, has_goal=True)
        assert fsm.update(replace(air, t_s=t + 0.1, outside_workspace_m=0.4)).state is FlightState.RETURN
        assert fsm.update(replace(air, t_s=t + 0.1 + late - 0.5, outside_workspace_m=0.4)).state \
            is FlightState.RETURN
        d = fsm.update(replace(air, t_s=t + 0.1 + late, outside_workspace_m=excess))
        assert d.state is FlightState.LAND, (late, excess)


def test_geofence_action_land_lands_at_the_first_breach() -> None:
    fsm = FlightStateMachine(FailsafeConfig(geofence_action="land"))
    t = _fly_to_hover(fsm)
    air = replace(BASE, armed=True, landed=False, altitude_m=1.0)
    assert fsm.update(replace(air, t_s=t + 0.1, outside_workspace_m=0.31)).state is FlightState.LAND


def test_operator_hold_stops_the_goal_until_resumed() -> None:
    fsm = FlightStateMachine()
    t = _fly_to_hover(fsm)
    air = replace(BASE, armed=True, landed=False, altitude_m=1.0, has_goal=True)
    fsm.update(replace(air, t_s=t + 0.05))
    assert fsm.update(replace(air, t_s=t + 0.1, command=Command.HOLD)).state is FlightState.HOVER
    assert fsm.update(replace(air, t_s=t + 0.2)).state is FlightState.HOVER
    assert fsm.update(replace(air, t_s=t + 0.3, command=Command.RESUME)).state is FlightState.NMPC


def test_a_restarted_onboard_process_takes_over_an_airborne_vehicle_and_holds_position() -> None:
    fsm = FlightStateMachine()
    d = fsm.update(replace(BASE, t_s=30.0, armed=True, landed=False, altitude_m=1.2))
    assert d.state is FlightState.HOVER and d.setpoint is SetpointSource.POSITION_HOLD
    # but not a vehicle on the ground, nor one a pilot is flying
    for change in ({"landed": True, "altitude_m": 0.0}, {"autopilot_mode": "LOITER"}):
        fsm = FlightStateMachine()
        inputs = {"t_s": 30.0, "armed": True, "landed": False, "altitude_m": 1.2, **change}
        d = fsm.update(replace(BASE, **inputs))
        assert d.state is FlightState.IDLE and d.setpoint is SetpointSource.NONE


def test_outside_the_geofence_stale_mocap_a_failing_planner_and_an_operator_land_still_land() -> None:
    for change, by in (({"mocap_age_s": 1.5}, "mocap stale"), ({"command": Command.LAND}, "operator land")):
        fsm = FlightStateMachine()
        t = _fly_to_hover(fsm)
        air = replace(BASE, armed=True, landed=False, altitude_m=1.0, has_goal=True, outside_workspace_m=0.4)
        d = fsm.update(replace(air, t_s=t + 0.1, **change))
        assert d.state is FlightState.LAND and by in " ".join(d.events), change
    fsm = FlightStateMachine()
    t = _fly_to_hover(fsm)
    air = replace(BASE, armed=True, landed=False, altitude_m=1.0, has_goal=True, outside_workspace_m=0.4)
    assert fsm.update(replace(air, t_s=t + 0.1)).state is FlightState.RETURN
    states = [fsm.update(replace(air, t_s=t + 0.15 + 0.05 * k, planner_failures=10)).state for k in range(60)]
    assert FlightState.HOLD in states and states[-1] is FlightState.LAND  # held level, then landed, no flapping
    assert FlightState.RETURN not in states[states.index(FlightState.HOLD):]


def test_an_operator_hold_lets_a_return_finish_and_then_holds_there() -> None:
    fsm = FlightStateMachine()
    t = _fly_to_hover(fsm)
    air = replace(BASE, armed=True, landed=False, altitude_m=1.0, has_goal=True)
    assert fsm.update(replace(air, t_s=t + 0.1, outside_workspace_m=0.4)).state is FlightState.RETURN
    d = fsm.update(replace(air, t_s=t + 0.2, outside_workspace_m=0.35, command=Command.HOLD))
    assert d.state is FlightState.RETURN
    d = fsm.update(replace(air, t_s=t + 1.0, outside_workspace_m=0.0))
    assert d.state is FlightState.HOVER  # inside: the operator's hold, not the goal
    assert fsm.update(replace(air, t_s=t + 1.1)).state is FlightState.HOVER


def test_the_return_clock_is_not_reset_by_leaving_and_reentering_return() -> None:
    fsm = FlightStateMachine()
    t = _fly_to_hover(fsm)
    air = replace(BASE, armed=True, landed=False, altitude_m=1.0, has_goal=True, outside_workspace_m=0.4)
    assert fsm.update(replace(air, t_s=t + 0.1)).state is FlightState.RETURN
    fsm.update(replace(air, t_s=t + 2.0, mocap_age_s=0.5))        # HOLD on stale mocap, still outside
    assert fsm.update(replace(air, t_s=t + 2.1)).state is FlightState.NMPC    # recovered, the goal ...
    assert fsm.update(replace(air, t_s=t + 2.15)).state is FlightState.RETURN  # ... and returning again
    assert fsm.update(replace(air, t_s=t + 5.2)).state is FlightState.LAND     # 5 s since the first breach


def test_a_take_off_outside_the_geofence_lands() -> None:
    fsm = FlightStateMachine()
    fsm.update(replace(BASE, command=Command.TAKEOFF))
    fsm.update(replace(BASE, t_s=0.1, armed=True))
    d = fsm.update(replace(BASE, t_s=0.5, armed=True, landed=False, altitude_m=0.5, outside_workspace_m=0.4))
    assert d.state is FlightState.LAND
