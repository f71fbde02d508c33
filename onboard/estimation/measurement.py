"""Mocap to model: the configuration q and the vehicle's pitch and roll from two mocap poses.

Geometry (report Section 6-4-2, eq 6-13/6-14; Section 6-4-3, eq 6-15/6-16; vehicle file fields
``suspension_offset_body_m`` and ``payload_marker_offset_m``):

* The model's quadrotor position p_q is the cable's suspension point (the model attaches the pendulum
  at p_q, article eq 8-10). It is the tracked body origin plus the body-frame offset rotated into ENU:
  ``p_q = p_body + R(q_wxyz) r_off`` (eq 6-14). Rotating the offset by the *measured* attitude keeps the
  reconstruction right at large tilt; the offset is a few centimetres, far below the collision radius.
* The payload marker sits on the cable line, ``payload_marker_offset_m`` beyond the point mass (away from
  the suspension point; negative: between them). The swing angles depend only on the direction of
  ``p_marker - p_q``, so the offset changes the measured cable length (the slack check, eq 6-13), never
  the angles.
* Swing angles: the inverse of eq 10 with ``atan2`` (:func:`onboard.model.kinematics.swing_from_positions`),
  valid past 90 degrees (eq 6-15 as printed uses ``atan``).

Attitude: the model's control force (eq 3) is F_u ~ [tan(theta)/cos(phi), -tan(phi), 1], i.e. the
thrust axis b3 = R_x(phi) R_y(theta) e3 = [sin(theta), -sin(phi) cos(theta), cos(phi) cos(theta)] at
yaw 0 (FLU body, ENU world). Pitch and roll are read from the measured thrust axis b3 = R(q) e3:

    theta = atan2(b3_x, sqrt(b3_y^2 + b3_z^2)),   phi = atan2(-b3_y, b3_z),

which is the exact inverse of that b3 and ignores yaw (the thesis holds yaw constant, article II-B).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from mavp.wire import MocapPose
from onboard.model.kinematics import cable_vector, swing_from_positions
from onboard.model.layout import IDX, POS
from onboard.model.params import VehicleParams


def rotation_from_quaternion(q_wxyz: tuple[float, float, float, float] | np.ndarray) -> np.ndarray:
    """3x3 rotation matrix (body to ENU) of a unit quaternion [w, x, y, z] (normalised here)."""
    w, x, y, z = np.asarray(q_wxyz, float) / np.linalg.norm(q_wxyz)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def quaternion_from_pitch_roll(pitch_rad: float, roll_rad: float) -> tuple[float, float, float, float]:
    """q_wxyz of R = R_x(roll) R_y(pitch) (yaw 0): the attitude whose thrust axis the model assumes."""
    cr, sr = math.cos(roll_rad / 2), math.sin(roll_rad / 2)
    cp, sp = math.cos(pitch_rad / 2), math.sin(pitch_rad / 2)
    # [cr, sr, 0, 0] * [cp, 0, sp, 0] (Hamilton product)
    return (cr * cp, sr * cp, cr * sp, sr * sp)


def pitch_roll_from_quaternion(q_wxyz: tuple[float, float, float, float] | np.ndarray) -> tuple[float, float]:
    """(pitch, roll) [rad] of the model (eq 3) from the measured thrust axis b3 = R(q) e3."""
    b3 = rotation_from_quaternion(q_wxyz)[:, 2]
    return (math.atan2(b3[0], math.hypot(b3[1], b3[2])), math.atan2(-b3[1], b3[2]))


@dataclass(frozen=True, slots=True)
class ConfigurationMeasurement:
    """What one mocap frame says about the model: q (eq 14), pitch and roll, and the cable length.

    ``q`` is [x_q, y_q, z_q, theta_l, phi_l] (ENU m, rad); the swing entries and ``cable_length_m`` are
    None when the payload was not seen; pitch/roll are None when the vehicle pose had no orientation.
    """

    stamp_s: float
    suspension_enu_m: np.ndarray
    swing_rad: np.ndarray | None
    cable_length_m: float | None
    pitch_rad: float | None
    roll_rad: float | None

    @property
    def q(self) -> np.ndarray | None:
        if self.swing_rad is None:
            return None
        return np.concatenate([self.suspension_enu_m, self.swing_rad])


def configuration_from_mocap(vehicle_pose: MocapPose, payload: MocapPose | None,
                             vehicle: VehicleParams) -> ConfigurationMeasurement:
    """Reconstruct q (report eq 6-14..6-16) and the attitude from the vehicle pose and payload position."""
    p_body = np.asarray(vehicle_pose.pos_enu_m, float)
    offset = np.asarray(vehicle.suspension_offset_body_m, float)
    pitch = roll = None
    if vehicle_pose.q_wxyz_body_to_enu is not None:
        R = rotation_from_quaternion(vehicle_pose.q_wxyz_body_to_enu)
        p_susp = p_body + R @ offset
        pitch, roll = pitch_roll_from_quaternion(vehicle_pose.q_wxyz_body_to_enu)
    else:
        p_susp = p_body + offset  # no orientation: the level-attitude approximation
    swing = length = None
    if payload is not None:
        theta, phi, marker_dist = swing_from_positions(p_susp, np.asarray(payload.pos_enu_m, float))
        swing = np.array([float(theta), float(phi)])
        length = float(marker_dist) - vehicle.payload_marker_offset_m
    return ConfigurationMeasurement(stamp_s=float(vehicle_pose.stamp_s), suspension_enu_m=p_susp,
                                    swing_rad=swing, cable_length_m=length, pitch_rad=pitch,
                                    roll_rad=roll)


@lru_cache(maxsize=1)
def _cable_jacobian() -> ca.Function:
    th, ph, ell = ca.SX.sym("th"), ca.SX.sym("ph"), ca.SX.sym("l")
    r = cable_vector(th, ph, ell)
    return ca.Function("mavp_cable_jacobian", [th, ph, ell], [ca.jacobian(r, ca.vertcat(th, ph))])


def configuration_covariance(swing_rad: np.ndarray, cable_length_m: float, marker_std_m: float) -> np.ndarray:
    """Covariance (5x5) of q reconstructed from two markers with independent noise sigma (isotropic).

    With J = dr/d(theta_l, phi_l) (eq 10) and G = (J^T J)^-1 J^T the angles' sensitivity to the cable
    vector r = p_l - p_q: cov(p_q) = s^2 I, cov(angles) = 2 s^2 G G^T, cov(p_q, angles) = -s^2 G^T.
    """
    J = np.asarray(_cable_jacobian()(float(swing_rad[0]), float(swing_rad[1]), cable_length_m), float)
    G = np.linalg.solve(J.T @ J, J.T)
    s2 = marker_std_m**2
    R = np.zeros((5, 5))
    R[0:3, 0:3] = s2 * np.eye(3)
    R[3:5, 3:5] = 2 * s2 * G @ G.T
    R[0:3, 3:5] = -s2 * G.T
    R[3:5, 0:3] = -s2 * G
    return R


def mocap_from_state(stamp_s: float, frame_seq: int, x: np.ndarray, vehicle: VehicleParams,
                     vehicle_body: str = "vehicle", payload_body: str = "payload",
                     pitch_rad: float = 0.0, roll_rad: float = 0.0) -> tuple[MocapPose, MocapPose]:
    """The forward map, for test oracles and the bench's emulated mocap: the two poses a mocap system
    would report for model state ``x`` (16,) with the given attitude (exact, noiseless)."""
    q_wxyz = quaternion_from_pitch_roll(pitch_rad, roll_rad)
    R = rotation_from_quaternion(q_wxyz)
    p_susp = np.asarray(x[POS], float)
    p_body = p_susp - R @ np.asarray(vehicle.suspension_offset_body_m, float)
    r = cable_vector(float(x[IDX["theta_l_rad"]]), float(x[IDX["phi_l_rad"]]), vehicle.cable_length_m)
    p_marker = p_susp + r * (1.0 + vehicle.payload_marker_offset_m / vehicle.cable_length_m)
    return (MocapPose(vehicle_body, float(stamp_s), int(frame_seq), _f3(p_body), q_wxyz),
            MocapPose(payload_body, float(stamp_s), int(frame_seq), _f3(p_marker)))


def _f3(v: np.ndarray) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))
