"""The ArduCopter-like autopilot flying the simulated plant: modes, arming, take-off, hold, land, GUIDED
attitude setpoints moving the vehicle where MAVLink semantics say."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from mavp import frames
from onboard.model import default_vehicle, hover_state
from sim_bridge.autopilot import Autopilot, CopterMode, GuidedSub, LandedState, MavResult, Truth
from sim_bridge.params import ParamServer
from sim_bridge.plant import Plant

DT = 0.01


class Sim:
    def __init__(self, z0: float = 0.0, params: dict[str, float] | None = None) -> None:
        self.plant = Plant(default_vehicle(), x0=hover_state(position_m=(0.0, 0.0, z0)))
        self.ap = Autopilot(ParamServer(params))
        self.ap.update(self.truth(), DT)

    def truth(self) -> Truth:
        p = self.plant
        return Truth(p.t_s, p.pos_enu_m, p.vel_enu_m_s, p.on_ground)

    def run(self, seconds: float, each: Callable[[float], Any] | None = None) -> list[np.ndarray]:
        out = []
        for _ in range(round(seconds / DT)):
            if each is not None:
                each(self.plant.t_s)
            u = self.ap.update(self.truth(), DT)
            self.plant.motors_on = self.ap.armed
            self.plant.step(u, DT)
            out.append(self.plant.pos_enu_m)
        return out

    def airborne_guided_nogps(self) -> None:
        assert self.ap.set_mode(CopterMode.GUIDED_NOGPS).ok
        assert self.ap.arm().ok


def test_take_off_hold_and_land_end_disarmed_on_the_floor():
    s = Sim()
    assert s.ap.set_mode(CopterMode.GUIDED).ok and s.ap.arm().ok
    assert s.ap.takeoff(1.0).ok
    climb = s.run(6.0)
    z = np.array([p[2] for p in climb])
    assert z.max() < 1.15                              # modest overshoot
    assert abs(z[-100:].mean() - 1.0) < 0.02           # holds 1 m
    assert s.ap.landed_state == LandedState.IN_AIR
    assert s.ap.land().ok
    s.run(5.0)
    assert s.plant.on_ground and not s.ap.armed
    assert any("disarm" in t.lower() for _, t in s.ap.statustexts)


@pytest.mark.parametrize("idle_s", [1.0, 2.5])
def test_a_take_off_after_idling_on_the_floor_climbs_as_one_right_after_arming(idle_s: float) -> None:
    # armed on the floor, the autopilot holds the climb command at -LAND_SPEED; the climb loop must not wind up
    # against the floor (as ArduCopter relaxes its controllers while landed), or the later take-off overshoots
    # (it rose to 1.28 m after 2.5 s of idle, against 1.08 m right after arming: a MAVSDK client's timing)
    peaks = []
    for wait in (0.0, idle_s):
        s = Sim()
        assert s.ap.set_mode(CopterMode.GUIDED).ok and s.ap.arm().ok
        s.run(wait)
        assert s.plant.on_ground
        assert s.ap.takeoff(1.0).ok
        peaks.append(max(p[2] for p in s.run(6.0)))
    assert peaks[1] == pytest.approx(peaks[0], abs=0.01)
    assert peaks[1] < 1.15


def test_landing_descends_at_land_speed():
    s = Sim()
    s.ap.set_mode(CopterMode.GUIDED)
    s.ap.arm()
    s.ap.takeoff(1.5)
    s.run(6.0)
    s.ap.land()
    s.run(1.5)
    assert s.plant.vel_enu_m_s[2] == pytest.approx(-0.5, abs=0.05)   # LAND_SPEED 50 cm/s


def test_arming_is_refused_in_land_and_disarm_refused_in_flight():
    s = Sim()
    s.ap.set_mode(CopterMode.LAND)
    out = s.ap.arm()
    assert out.result == MavResult.FAILED and "armable" in out.text
    assert s.ap.arm(force=True).ok                     # the force magic skips the check
    s2 = Sim()
    s2.ap.set_mode(CopterMode.GUIDED)
    s2.ap.arm()
    s2.ap.takeoff(1.0)
    s2.run(3.0)
    assert s2.ap.disarm().result == MavResult.FAILED and s2.ap.armed
    assert s2.ap.takeoff(2.0).result == MavResult.FAILED  # already flying


def test_takeoff_needs_guided_and_armed():
    s = Sim()
    assert s.ap.takeoff(1.0).result == MavResult.FAILED   # STABILIZE
    s.ap.set_mode(CopterMode.GUIDED)
    assert s.ap.takeoff(1.0).result == MavResult.FAILED   # disarmed
    assert s.ap.set_mode(77).result == MavResult.FAILED


def test_idle_on_the_ground_auto_disarms_after_disarm_delay():
    s = Sim(params={"DISARM_DELAY": 2})
    s.ap.set_mode(CopterMode.GUIDED)
    s.ap.arm()
    s.run(1.5)
    assert s.ap.armed
    s.run(1.0)
    assert not s.ap.armed


@pytest.mark.parametrize(("yaw_ned_deg", "q_euler_deg", "direction_enu"), [
    (0.0, (0.0, -10.0), (0.0, 1.0)),     # facing north, nose down -> north
    (90.0, (0.0, -10.0), (1.0, 0.0)),    # facing east, nose down -> east
    (0.0, (10.0, 0.0), (1.0, 0.0)),      # facing north, right wing down -> east
    (90.0, (10.0, 0.0), (0.0, -1.0)),    # facing east, right wing down -> south
    (180.0, (0.0, 10.0), (0.0, 1.0)),    # facing south, nose up -> north
])
def test_a_commanded_tilt_moves_the_vehicle_the_way_mavlink_says(yaw_ned_deg, q_euler_deg, direction_enu):
    s = Sim(z0=1.0)
    s.airborne_guided_nogps()
    roll, pitch = (math.radians(a) for a in q_euler_deg)
    q = frames.quat_from_euler(roll, pitch, math.radians(yaw_ned_deg))
    s.run(3.0, lambda t: s.ap.set_attitude_target(t, 7, q, 0.0, 0.5))
    v = s.plant.vel_enu_m_s
    speed_along = float(np.dot(v[:2], direction_enu))
    assert speed_along > 1.0                                        # terminal ~2.9 m/s at 10 deg
    assert abs(v[0] * direction_enu[1] - v[1] * direction_enu[0]) < 0.05 * speed_along
    assert abs(s.plant.pos_enu_m[2] - 1.0) < 0.05                   # thrust 0.5 holds altitude
    assert frames.wrap_pi(s.ap.yaw_ned_rad - math.radians(yaw_ned_deg)) == pytest.approx(0.0, abs=1e-6)


@pytest.mark.parametrize(("thrust", "climb_m_s"), [(1.0, 2.5), (0.75, 1.25), (0.25, -0.75), (0.0, -1.5)])
def test_thrust_is_a_climb_rate_scaled_by_wpnav_speeds(thrust, climb_m_s):
    s = Sim(z0=1.5 if thrust < 0.5 else 0.3)
    s.airborne_guided_nogps()
    q = frames.quat_from_euler(0.0, 0.0, math.pi / 2)
    s.run(0.8, lambda t: s.ap.set_attitude_target(t, 7, q, 0.0, thrust))
    assert s.plant.vel_enu_m_s[2] == pytest.approx(climb_m_s, abs=0.12 * abs(climb_m_s) + 0.03)


def test_raw_thrust_option_accelerates_above_hover_and_holds_at_hover():
    s = Sim(z0=1.0, params={"GUID_OPTIONS": 8, "MOT_THST_HOVER": 0.4})
    s.airborne_guided_nogps()
    q = frames.quat_from_euler(0.0, 0.0, math.pi / 2)
    s.run(1.0, lambda t: s.ap.set_attitude_target(t, 7, q, 0.0, 0.4))
    assert abs(s.plant.vel_enu_m_s[2]) < 0.02
    s.run(0.3, lambda t: s.ap.set_attitude_target(t, 7, q, 0.0, 0.44))   # a_z = g * 0.1
    v1 = s.plant.vel_enu_m_s[2]
    s.run(0.3, lambda t: s.ap.set_attitude_target(t, 7, q, 0.0, 0.44))
    assert s.plant.vel_enu_m_s[2] > v1 > 0.05                             # still speeding up


def test_guid_timeout_levels_and_holds_altitude_without_changing_mode_then_resumes():
    s = Sim(z0=1.0, params={"GUID_TIMEOUT": 1.0})
    s.airborne_guided_nogps()
    q = frames.quat_from_euler(0.0, math.radians(-10.0), math.pi / 2)
    s.run(0.5, lambda t: s.ap.set_attitude_target(t, 7, q, 0.0, 0.7))
    assert s.ap.u[0] > 0.1 and s.ap.u[2] > 0.3
    s.run(0.9)                                  # still inside the timeout: the last setpoint holds
    assert s.ap.u[0] > 0.1
    s.run(0.3)
    assert np.allclose(s.ap.u, 0.0) and s.ap.mode == CopterMode.GUIDED_NOGPS
    assert any("timeout" in t for _, t in s.ap.statustexts)
    s.run(2.0)
    assert abs(s.plant.vel_enu_m_s[2]) < 0.05   # zero climb held
    s.run(0.2, lambda t: s.ap.set_attitude_target(t, 7, q, 0.0, 0.5))
    assert s.ap.u[0] > 0.1                       # resumed


def test_tilt_is_clamped_to_angle_max():
    s = Sim(z0=1.0, params={"ANGLE_MAX": 1500})
    s.airborne_guided_nogps()
    q = frames.quat_from_euler(0.0, math.radians(-40.0), math.pi / 2)
    s.run(0.1, lambda t: s.ap.set_attitude_target(t, 7, q, 0.0, 0.5))
    assert s.ap.u[0] == pytest.approx(math.radians(15.0))


@pytest.mark.parametrize(("mask", "q", "thrust", "why"), [
    (7, [1.0, 0.05, 0.0, 0.0], 0.5, "not unit"),
    (7, [math.nan, 0.0, 0.0, 1.0], 0.5, "not unit"),
    (7, [1.0, 0.0, 0.0, 0.0], math.inf, "thrust"),
    (7 | 64, [1.0, 0.0, 0.0, 0.0], 0.5, "thrust ignored"),
    (128, [1.0, 0.0, 0.0, 0.0], 0.5, "rate-only"),
])
def test_malformed_attitude_targets_are_refused_with_a_reason(mask, q, thrust, why):
    s = Sim(z0=1.0)
    s.airborne_guided_nogps()
    good = frames.quat_from_euler(0.0, math.radians(-10.0), math.pi / 2)
    s.ap.set_attitude_target(0.0, 7, good, 0.0, 0.5)
    out = s.ap.set_attitude_target(0.01, mask, np.array(q), 0.0, thrust)
    assert out.result == MavResult.DENIED and why in out.text
    s.run(0.5)
    assert np.all(np.isfinite(s.plant.x))
    if mask & 128 == 0:
        assert np.allclose(s.ap.u[:2], 0.0)      # fell back to level hold (ArduCopter re-inits the mode)


def test_attitude_targets_are_ignored_outside_guided():
    s = Sim(z0=1.0)
    s.ap.set_mode(CopterMode.ALT_HOLD)
    s.ap.arm()
    q = frames.quat_from_euler(0.0, math.radians(-10.0), math.pi / 2)
    assert s.ap.set_attitude_target(0.0, 7, q, 0.0, 1.0).result == MavResult.DENIED
    s.run(0.5)
    assert np.allclose(s.ap.u, 0.0)


def test_yaw_rate_field_turns_the_heading_when_not_ignored():
    s = Sim(z0=1.0)
    s.airborne_guided_nogps()
    q = frames.quat_from_euler(0.0, 0.0, 0.0)
    y0 = s.ap.yaw_ned_rad
    s.run(0.5, lambda t: s.ap.set_attitude_target(t, 3, q, math.radians(40.0), 0.5))   # mask 3: use yaw rate
    assert frames.wrap_pi(s.ap.yaw_ned_rad - y0) == pytest.approx(math.radians(20.0), abs=math.radians(1.0))


def test_guided_position_target_flies_there():
    s = Sim()
    s.ap.set_mode(CopterMode.GUIDED)
    s.ap.arm()
    s.ap.takeoff(1.0)
    s.run(3.0)
    assert s.ap.set_position_target_enu(np.array([1.0, -0.5, 1.2]), None).ok
    assert s.ap.guided_submode == GuidedSub.POSITION
    s.run(8.0)
    assert np.allclose(s.plant.pos_enu_m, [1.0, -0.5, 1.2], atol=0.05)
