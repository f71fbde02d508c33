"""Payload kinematics (article eq 8-11, report eq 5-5 to 5-9) and their inverse (report eq 6-15/6-16).

The cable vector in ENU is r_ql = R_x(pi) R_y(phi_l) R_x(theta_l) [0, 0, l]^T, which expands to

    r_ql = l * [ sin(phi_l) cos(theta_l),  sin(theta_l),  -cos(phi_l) cos(theta_l) ]

so theta_l swings the payload towards +y (north) and phi_l towards +x (east); at rest it hangs at -z.
Written once over an array namespace, so the same lines serve CasADi symbols and numpy arrays.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np


def cable_vector(theta_l: Any, phi_l: Any, length: Any) -> Any:
    """r_ql = p_l - p_q in ENU (eq 10). Works on floats, numpy arrays and CasADi symbols."""
    lib: Any = ca if isinstance(theta_l, ca.SX | ca.MX) else np
    ct, st = lib.cos(theta_l), lib.sin(theta_l)
    cp, sp = lib.cos(phi_l), lib.sin(phi_l)
    if lib is ca:
        return ca.vertcat(length * sp * ct, length * st, -length * cp * ct)
    return np.stack([length * sp * ct, length * st, -length * cp * ct], axis=-1)


def swing_from_positions(p_q: np.ndarray, p_l: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Inverse kinematics: (theta_l, phi_l, cable length) from quadrotor and payload positions.

    Report eq 6-15/6-16 with ``atan2`` instead of ``atan`` so it stays right past 90 degrees:
        phi_l   = atan2(x_l - x_q, -(z_l - z_q))
        theta_l = asin((y_l - y_q) / |p_l - p_q|)
    (eq 6-15 as printed, atan(-(x_l - x_q)/(z_l - z_q)), is the same for a hanging payload.)
    Returns the measured cable length too (eq 6-13), which is how slack is detected.
    """
    r = np.asarray(p_l, float) - np.asarray(p_q, float)
    length = np.linalg.norm(r, axis=-1)
    safe = np.where(length > 0, length, 1.0)
    theta = np.arcsin(np.clip(r[..., 1] / safe, -1.0, 1.0))
    phi = np.arctan2(r[..., 0], -r[..., 2])
    return theta, phi, length

