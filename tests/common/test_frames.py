"""NED/FRD <-> ENU/FLU conversions, both ways, and the model-tilt convention of the simulator."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mavp import frames
from sim_bridge.plant import body_to_enu_quaternion

angles = st.floats(-math.pi, math.pi, allow_nan=False)
tilts = st.floats(-0.6, 0.6, allow_nan=False)
vec = st.tuples(*[st.floats(-100, 100, allow_nan=False)] * 3)


def test_enu_east_north_up_map_to_ned_components():
    assert np.allclose(frames.enu_to_ned([1.0, 0.0, 0.0]), [0.0, 1.0, 0.0])   # east
    assert np.allclose(frames.enu_to_ned([0.0, 1.0, 0.0]), [1.0, 0.0, 0.0])   # north
    assert np.allclose(frames.enu_to_ned([0.0, 0.0, 1.0]), [0.0, 0.0, -1.0])  # up is minus down


@given(vec)
def test_position_and_velocity_conversions_round_trip(v):
    assert np.allclose(frames.ned_to_enu(frames.enu_to_ned(v)), v)
    assert np.allclose(frames.frd_to_flu(frames.flu_to_frd(v)), v)


@settings(max_examples=60)
@given(angles, tilts, tilts, vec)
def test_quaternion_conversion_rotates_the_same_physical_vector(yaw, pitch, roll, v_flu):
    q_ned = frames.quat_from_euler(roll, pitch, yaw)
    q_enu = frames.q_body_to_enu_from_ned(q_ned)
    # the same body vector, expressed in either convention, lands on the same world vector
    w_enu = frames.quat_to_rotmat(q_enu) @ np.asarray(v_flu)
    w_ned = frames.quat_to_rotmat(q_ned) @ frames.flu_to_frd(v_flu)
    assert np.allclose(w_enu, frames.ned_to_enu(w_ned), atol=1e-9)
    back = frames.q_body_to_ned_from_enu(q_enu)
    assert frames.quat_angle_between(back, q_ned) < 1e-9


@given(angles)
def test_yaw_north_is_enu_ninety_degrees_and_round_trips(yaw_ned):
    assert frames.yaw_ned_to_enu(0.0) == pytest.approx(math.pi / 2)
    assert frames.wrap_pi(frames.yaw_enu_to_ned(frames.yaw_ned_to_enu(yaw_ned)) - yaw_ned) == pytest.approx(
        0.0, abs=1e-9)


def test_nose_down_facing_east_is_positive_model_pitch():
    q = frames.quat_from_euler(0.0, math.radians(-10.0), math.radians(90.0))
    pitch_m, roll_m, yaw = frames.model_tilt_from_q_body_to_ned(q)
    assert math.degrees(pitch_m) == pytest.approx(10.0, abs=1e-9)   # accelerates ENU +x = east
    assert roll_m == pytest.approx(0.0, abs=1e-12)
    assert math.degrees(yaw) == pytest.approx(90.0)


def test_nose_down_facing_north_tilts_the_thrust_towards_north():
    q = frames.quat_from_euler(0.0, math.radians(-10.0), 0.0)
    pitch_m, roll_m, _ = frames.model_tilt_from_q_body_to_ned(q)
    d = frames.thrust_axis_enu_from_model_tilt(pitch_m, roll_m)
    assert d[1] > 0.17 and abs(d[0]) < 1e-12                  # leans to ENU +y = north
    assert math.degrees(roll_m) == pytest.approx(-10.0)       # model roll < 0 accelerates +y


def test_right_wing_down_facing_east_accelerates_south():
    q = frames.quat_from_euler(math.radians(10.0), 0.0, math.radians(90.0))
    pitch_m, roll_m, _ = frames.model_tilt_from_q_body_to_ned(q)
    assert math.degrees(roll_m) == pytest.approx(10.0)   # model roll > 0 accelerates -y = south
    assert pitch_m == pytest.approx(0.0, abs=1e-12)


@settings(max_examples=60)
@given(tilts, tilts, angles)
def test_model_tilt_round_trips_through_the_wire_attitude(pitch_m, roll_m, yaw_ned):
    q = frames.q_body_to_ned_from_model_tilt(pitch_m, roll_m, yaw_ned)
    p2, r2, _ = frames.model_tilt_from_q_body_to_ned(q)
    assert p2 == pytest.approx(pitch_m, abs=1e-9)
    assert r2 == pytest.approx(roll_m, abs=1e-9)


@settings(max_examples=40)
@given(tilts, tilts, angles)
def test_wire_attitude_agrees_with_the_plant_orientation(pitch_m, roll_m, yaw_enu):
    q_plant = body_to_enu_quaternion(roll_m, pitch_m, yaw_enu)
    q_frames = frames.q_body_to_enu_from_model_tilt(pitch_m, roll_m, yaw_enu)
    assert frames.quat_angle_between(q_plant, q_frames) < 1e-9


def test_thrust_axis_is_parallel_to_the_models_control_force():
    """eq 3: F_u = [m g tan(theta)/cos(phi), -m g tan(phi), m g] at hover thrust."""
    th, ph = math.radians(12.0), math.radians(-7.0)
    f = np.array([math.tan(th) / math.cos(ph), -math.tan(ph), 1.0])
    d = frames.thrust_axis_enu_from_model_tilt(th, ph)
    assert np.allclose(np.cross(d, f / np.linalg.norm(f)), 0.0, atol=1e-12)


def test_a_non_unit_quaternion_is_refused():
    with pytest.raises(frames.FrameError):
        frames.quat_check([1.0, 0.05, 0.0, 0.0])  # norm 1.00125
    with pytest.raises(frames.FrameError):
        frames.quat_check([math.nan, 0.0, 0.0, 0.0])
    assert np.allclose(frames.quat_check([1.0, 0.0005, 0.0, 0.0]), [1.0, 0.0005, 0.0, 0.0])


def test_geodetic_map_round_trips_and_has_the_earths_scale():
    lat0, lon0 = 51.99, 4.377
    lat, lon, alt = frames.enu_to_geodetic([100.0, 1000.0, 2.0], lat0, lon0, 10.0)
    assert (lat - lat0) * 111_250 == pytest.approx(1000.0, rel=2e-3)   # ~111.25 km per degree here
    assert alt == pytest.approx(12.0)
    assert np.allclose(frames.geodetic_to_enu(lat, lon, alt, lat0, lon0, 10.0), [100.0, 1000.0, 2.0])
