"""Mocap to configuration (report eq 6-14..6-16) and the measurement covariance of q."""

from __future__ import annotations

import numpy as np
import pytest

from mavp.wire import MocapPose
from onboard import model
from onboard.estimation.measurement import (
    configuration_covariance,
    configuration_from_mocap,
    mocap_from_state,
    pitch_roll_from_quaternion,
    quaternion_from_pitch_roll,
    rotation_from_quaternion,
)
from onboard.model.params import default_vehicle


def test_configuration_round_trips_at_large_angles_with_a_tilted_offset_suspension_point() -> None:
    veh = default_vehicle().replace(suspension_offset_body_m=(0.02, -0.01, -0.04),
                                    payload_marker_offset_m=0.03)
    rng = np.random.default_rng(1)
    for _ in range(200):
        swing = rng.uniform([-1.4, -2.5], [1.4, 2.5])  # up to 80 deg and past 90 deg in phi
        pitch, roll = rng.uniform(-0.6, 0.6, 2)
        x = model.hover_state(tuple(rng.uniform(-3, 3, 3)), tuple(swing))
        veh_pose, pay_pose = mocap_from_state(1.0, 7, x, veh, pitch_rad=pitch, roll_rad=roll)
        m = configuration_from_mocap(veh_pose, pay_pose, veh)
        assert m.q is not None
        np.testing.assert_allclose(m.q, x[6:11], atol=1e-9)
        assert m.cable_length_m == pytest.approx(veh.cable_length_m, abs=1e-9)
        assert (m.pitch_rad, m.roll_rad) == pytest.approx((pitch, roll), abs=1e-12)


def test_ignoring_the_suspension_offset_would_bias_the_swing_at_large_tilt() -> None:
    veh = default_vehicle().replace(suspension_offset_body_m=(0.0, 0.0, -0.05))
    x = model.hover_state((0, 0, 1), (0.0, 0.0))
    veh_pose, pay_pose = mocap_from_state(0.0, 0, x, veh, pitch_rad=0.5, roll_rad=0.0)
    naive = configuration_from_mocap(veh_pose, pay_pose, default_vehicle())
    right = configuration_from_mocap(veh_pose, pay_pose, veh)
    assert right.swing_rad is not None and naive.swing_rad is not None
    assert abs(right.swing_rad[1]) < 1e-12 and abs(naive.swing_rad[1]) > 0.01


def test_measured_pitch_and_roll_point_the_thrust_axis_along_the_models_control_force() -> None:
    rng = np.random.default_rng(2)
    for _ in range(50):
        x = np.zeros(model.NX)
        x[0:4] = rng.normal(0, 0.2, 4)
        out = model.outputs(x, np.zeros(3))
        pitch, roll = float(out["pitch_rad"]), float(out["roll_rad"])
        q = quaternion_from_pitch_roll(pitch, roll)
        b3 = rotation_from_quaternion(q)[:, 2]
        f = np.asarray(out["force_enu_n"])
        np.testing.assert_allclose(b3 / b3[2], f / f[2], atol=1e-12)
        assert pitch_roll_from_quaternion(q) == pytest.approx((pitch, roll), abs=1e-12)


def test_configuration_covariance_matches_monte_carlo_marker_noise() -> None:
    veh = default_vehicle()
    x = model.hover_state((0, 0, 1), (0.6, -0.9))
    vp, pp = mocap_from_state(0.0, 0, x, veh)
    rng = np.random.default_rng(3)
    s = 3e-3
    qs = []
    for _ in range(4000):
        v = MocapPose("vehicle", 0.0, 0, tuple(np.add(vp.pos_enu_m, rng.normal(0, s, 3))), vp.q_wxyz_body_to_enu)
        p = MocapPose("payload", 0.0, 0, tuple(np.add(pp.pos_enu_m, rng.normal(0, s, 3))))
        qs.append(configuration_from_mocap(v, p, veh).q)
    emp = np.cov(np.array(qs).T)
    R = configuration_covariance(x[9:11], veh.cable_length_m, s)
    np.testing.assert_allclose(emp, R, atol=0.08 * np.max(np.abs(R)))
    assert R[4, 4] > 1.3 * R[3, 3]  # phi_l is seen over the shorter lever l cos(theta_l)
