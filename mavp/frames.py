"""Frame conversions between the MAVLink wire (NED world, FRD body) and the model (ENU world, FLU body).

Quaternions are scalar first, ``[w, x, y, z]``, and name the rotation they perform:
``q_wxyz_body_to_ned`` maps body-FRD vectors into NED (``v_ned = R(q) v_frd``), which is the attitude
quaternion of MAVLink's ATTITUDE_QUATERNION and SET_ATTITUDE_TARGET ("rotates NED onto body FRD").

Axis maps (both are their own inverse)::

    ENU <-> NED:  (x, y, z) -> (y, x, -z)       R_ned_enu = [[0,1,0],[1,0,0],[0,0,-1]]
    FLU <-> FRD:  (x, y, z) -> (x, -y, -z)      R_frd_flu = diag(1, -1, -1)

so ``R_enu_flu = R_enu_ned R_ned_frd R_frd_flu``, and Euler angles (ZYX) convert as
``roll_flu = roll_frd``, ``pitch_flu = -pitch_frd``, ``yaw_enu = pi/2 - yaw_ned``.

Tilt and heading (the convention of this simulator)
---------------------------------------------------
The thesis model (article eq 3) has no yaw: its inputs are a pitch and a roll about a body frame whose
x axis stays along ENU +x (east), F_u = [m g tan(theta)/cos(phi), -m g tan(phi), ...], so positive model
pitch accelerates towards +x (east) and positive model roll towards -y (south). With the model's body x
pointing east, that body is the FLU body of a vehicle whose NED yaw is +90 deg, and the model's
(pitch, roll) are then its nose-down pitch and right-wing-down roll.

The plant (:mod:`sim_bridge.plant`) orients the airframe as R = R_x(phi) R_y(theta) R_z(yaw_enu)
(body FLU -> ENU), whose thrust axis d = R e_z = [sin(theta), -sin(phi) cos(theta), cos(phi) cos(theta)]
is parallel to F_u for any yaw. A wire attitude is therefore mapped to the model through its thrust axis,
which does not depend on the heading:

    phi_model = atan2(-d_y, d_z),   theta_model = asin(d_x),   d = body up axis in ENU,

and the heading (NED yaw of the quaternion, ZYX) becomes the plant's yaw_enu = pi/2 - yaw_ned.
For NED yaw = 90 deg and a pure pitch or roll this is theta_model = -pitch_ned, phi_model = roll_ned.
For NED yaw = 0 (nose north) a nose-down pitch of 10 deg gives phi_model = -10 deg, an acceleration
towards ENU +y = north, as MAVLink says. :func:`q_body_to_ned_from_model_tilt` is the inverse (the
plant's R converted to NED/FRD), used for ATTITUDE telemetry. Under a combined tilt and heading the
ZYX yaw of that attitude differs from yaw_ned by a second-order amount (R_z is applied in the body).

Geodesy: :func:`enu_to_geodetic` is the flat-earth (local tangent plane) map used by SITL for small
areas: dlat = north / R_N, dlon = east / (R_E cos(lat0)), on the WGS-84 radii of curvature.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

ArrayLike = Sequence[float] | np.ndarray

R_NED_ENU = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
R_FRD_FLU = np.diag([1.0, -1.0, -1.0])
# 180 deg about (1, 1, 0)/sqrt(2) and about x: the quaternions of the two axis maps above.
Q_NED_ENU = np.array([0.0, math.sqrt(0.5), math.sqrt(0.5), 0.0])
Q_FRD_FLU = np.array([0.0, 1.0, 0.0, 0.0])

WGS84_A_M = 6378137.0
WGS84_E2 = 6.69437999014e-3


class FrameError(ValueError):
    """A vector or quaternion is malformed (wrong size, NaN/inf, zero norm)."""


def _vec3(v: ArrayLike) -> np.ndarray:
    a = np.asarray(v, float).reshape(-1)
    if a.size != 3 or not np.all(np.isfinite(a)):
        raise FrameError(f"expected 3 finite components, got {v!r}")
    return a


def enu_to_ned(v_enu: ArrayLike) -> np.ndarray:
    """A position, velocity or acceleration from ENU to NED: (e, n, u) -> (n, e, -u)."""
    return R_NED_ENU @ _vec3(v_enu)


def ned_to_enu(v_ned: ArrayLike) -> np.ndarray:
    """A position, velocity or acceleration from NED to ENU (the same map: it is an involution)."""
    return R_NED_ENU @ _vec3(v_ned)


def flu_to_frd(v_flu: ArrayLike) -> np.ndarray:
    return R_FRD_FLU @ _vec3(v_flu)


def frd_to_flu(v_frd: ArrayLike) -> np.ndarray:
    return R_FRD_FLU @ _vec3(v_frd)


# --- quaternions -------------------------------------------------------------------------------------
def quat_check(q: ArrayLike, tol: float = 1e-3) -> np.ndarray:
    """``q`` as a float array; raise :class:`FrameError` unless it is finite and unit within ``tol``."""
    a = np.asarray(q, float).reshape(-1)
    if a.size != 4 or not np.all(np.isfinite(a)):
        raise FrameError(f"quaternion must have 4 finite components, got {q!r}")
    n = float(np.linalg.norm(a))
    if abs(n - 1.0) > tol:
        raise FrameError(f"quaternion norm {n:.6f} is not 1 within {tol}")
    return a


def quat_normalize(q: ArrayLike) -> np.ndarray:
    a = np.asarray(q, float).reshape(-1)
    n = float(np.linalg.norm(a))
    if a.size != 4 or not math.isfinite(n) or n < 1e-9:
        raise FrameError(f"cannot normalise quaternion {q!r}")
    return a / n


def quat_multiply(a: ArrayLike, b: ArrayLike) -> np.ndarray:
    """Hamilton product a ⊗ b (wxyz): the rotation b followed by a."""
    w1, x1, y1, z1 = np.asarray(a, float)
    w2, x2, y2, z2 = np.asarray(b, float)
    return np.array([
        w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
        w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
        w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
    ])


def quat_conjugate(q: ArrayLike) -> np.ndarray:
    w, x, y, z = np.asarray(q, float)
    return np.array([w, -x, -y, -z])


def quat_to_rotmat(q: ArrayLike) -> np.ndarray:
    """The rotation matrix R(q) of a unit quaternion (v_out = R v_in)."""
    w, x, y, z = quat_normalize(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def quat_from_euler(roll_rad: float, pitch_rad: float, yaw_rad: float) -> np.ndarray:
    """q = q_z(yaw) ⊗ q_y(pitch) ⊗ q_x(roll) (aerospace ZYX order), wxyz."""
    cr, sr = math.cos(roll_rad / 2), math.sin(roll_rad / 2)
    cp, sp = math.cos(pitch_rad / 2), math.sin(pitch_rad / 2)
    cy, sy = math.cos(yaw_rad / 2), math.sin(yaw_rad / 2)
    return np.array([
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    ])


def euler_from_quat(q: ArrayLike) -> tuple[float, float, float]:
    """(roll, pitch, yaw) [rad] of a unit quaternion, ZYX order; pitch in [-pi/2, pi/2]."""
    w, x, y, z = quat_normalize(q)
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return roll, pitch, yaw


def quat_angle_between(a: ArrayLike, b: ArrayLike) -> float:
    """The relative rotation angle [rad] between two attitudes (sign-of-q independent)."""
    r = quat_multiply(quat_conjugate(quat_normalize(a)), quat_normalize(b))
    return 2.0 * math.atan2(float(np.linalg.norm(r[1:])), abs(float(r[0])))


def q_body_to_enu_from_ned(q_wxyz_frd_to_ned: ArrayLike) -> np.ndarray:
    """q_flu_to_enu = Q_ENU_NED ⊗ q_frd_to_ned ⊗ Q_FRD_FLU."""
    q = quat_multiply(Q_NED_ENU, quat_multiply(quat_normalize(q_wxyz_frd_to_ned), Q_FRD_FLU))
    return q if q[0] >= 0 else -q


def q_body_to_ned_from_enu(q_wxyz_flu_to_enu: ArrayLike) -> np.ndarray:
    """q_frd_to_ned = Q_NED_ENU ⊗ q_flu_to_enu ⊗ Q_FLU_FRD (the same axis maps, self-inverse)."""
    q = quat_multiply(Q_NED_ENU, quat_multiply(quat_normalize(q_wxyz_flu_to_enu), Q_FRD_FLU))
    return q if q[0] >= 0 else -q


def yaw_ned_to_enu(yaw_ned_rad: float) -> float:
    return wrap_pi(math.pi / 2 - yaw_ned_rad)


def yaw_enu_to_ned(yaw_enu_rad: float) -> float:
    return wrap_pi(math.pi / 2 - yaw_enu_rad)


def wrap_pi(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


# --- the model's tilt --------------------------------------------------------------------------------
def thrust_axis_enu_from_model_tilt(pitch_model_rad: float, roll_model_rad: float) -> np.ndarray:
    """Body up axis in ENU for the model's (pitch, roll): R_x(phi) R_y(theta) e_z, parallel to eq 3's F_u."""
    ct, st = math.cos(pitch_model_rad), math.sin(pitch_model_rad)
    cp, sp = math.cos(roll_model_rad), math.sin(roll_model_rad)
    return np.array([st, -sp * ct, cp * ct])


def model_tilt_from_thrust_axis_enu(d_enu: ArrayLike) -> tuple[float, float]:
    """(pitch_model, roll_model) [rad] whose thrust axis is ``d_enu`` (normalised here)."""
    d = _vec3(d_enu)
    n = float(np.linalg.norm(d))
    if n < 1e-9:
        raise FrameError("zero thrust axis")
    d = d / n
    return math.asin(max(-1.0, min(1.0, d[0]))), math.atan2(-d[1], d[2])


def model_tilt_from_q_body_to_ned(q_wxyz_frd_to_ned: ArrayLike) -> tuple[float, float, float]:
    """(pitch_model, roll_model, yaw_ned) [rad] for a wire attitude; see the module docstring."""
    r_ned = quat_to_rotmat(q_wxyz_frd_to_ned)
    up_ned = r_ned @ np.array([0.0, 0.0, -1.0])  # body up (-z FRD) in NED
    pitch_m, roll_m = model_tilt_from_thrust_axis_enu(R_NED_ENU @ up_ned)
    return pitch_m, roll_m, euler_from_quat(q_wxyz_frd_to_ned)[2]


def q_body_to_enu_from_model_tilt(pitch_model_rad: float, roll_model_rad: float,
                                  yaw_enu_rad: float) -> np.ndarray:
    """q of R = R_x(roll) R_y(pitch) R_z(yaw_enu), body FLU -> ENU (the plant's orientation)."""
    qx = np.array([math.cos(roll_model_rad / 2), math.sin(roll_model_rad / 2), 0.0, 0.0])
    qy = np.array([math.cos(pitch_model_rad / 2), 0.0, math.sin(pitch_model_rad / 2), 0.0])
    qz = np.array([math.cos(yaw_enu_rad / 2), 0.0, 0.0, math.sin(yaw_enu_rad / 2)])
    return quat_multiply(quat_multiply(qx, qy), qz)


def q_body_to_ned_from_model_tilt(pitch_model_rad: float, roll_model_rad: float,
                                  yaw_ned_rad: float) -> np.ndarray:
    """The wire attitude (FRD -> NED) of the plant's orientation with heading ``yaw_ned_rad``."""
    return q_body_to_ned_from_enu(
        q_body_to_enu_from_model_tilt(pitch_model_rad, roll_model_rad, yaw_ned_to_enu(yaw_ned_rad)))


# --- geodesy ----------------------------------------------------------------------------------------
def enu_to_geodetic(pos_enu_m: ArrayLike, lat0_deg: float, lon0_deg: float,
                    alt0_m: float) -> tuple[float, float, float]:
    """(lat_deg, lon_deg, alt_m AMSL) of a local ENU position about the origin (flat earth)."""
    e, n, u = _vec3(pos_enu_m)
    lat0 = math.radians(lat0_deg)
    s2 = math.sin(lat0) ** 2
    r_n = WGS84_A_M * (1 - WGS84_E2) / (1 - WGS84_E2 * s2) ** 1.5  # meridian radius
    r_e = WGS84_A_M / math.sqrt(1 - WGS84_E2 * s2)                 # prime-vertical radius
    lat = lat0_deg + math.degrees(n / r_n)
    lon = lon0_deg + math.degrees(e / (r_e * math.cos(lat0)))
    return lat, lon, alt0_m + u


def geodetic_to_enu(lat_deg: float, lon_deg: float, alt_m: float, lat0_deg: float, lon0_deg: float,
                    alt0_m: float) -> np.ndarray:
    """The inverse of :func:`enu_to_geodetic`."""
    lat0 = math.radians(lat0_deg)
    s2 = math.sin(lat0) ** 2
    r_n = WGS84_A_M * (1 - WGS84_E2) / (1 - WGS84_E2 * s2) ** 1.5
    r_e = WGS84_A_M / math.sqrt(1 - WGS84_E2 * s2)
    n = math.radians(lat_deg - lat0_deg) * r_n
    e = math.radians(lon_deg - lon0_deg) * r_e * math.cos(lat0)
    return np.array([e, n, alt_m - alt0_m])
