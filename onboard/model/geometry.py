"""Obstacle geometry of article II-C/D and Appendix C: ellipsoids from cuboids, the quadric d_o, and the
cable's closest point of approach (CPA) to an ellipsoid.

Written over an array namespace so the planner (CasADi) and the tests/simulator (numpy) share the lines.
d_o is the ellipsoid's *quadric*, not a metric distance (SEED-NOTES erratum 8): metric clearances to
people and obstacles are computed geometrically in :mod:`sim_bridge.clearance`.
"""

from __future__ import annotations

import math
from typing import Any

import casadi as ca
import numpy as np

SQRT3_2 = math.sqrt(3.0) / 2.0


def ellipsoid_axes_from_cuboid(size_m: Any, buffer_m: float = 0.0) -> np.ndarray:
    """Semi-axes (a, b, c) = sqrt(3)/2 (u, v, w) + beta of the ellipsoid through a cuboid's corners."""
    return SQRT3_2 * np.asarray(size_m, float) + float(buffer_m)


def _lib(*xs: Any) -> Any:
    return ca if any(isinstance(v, ca.SX | ca.MX) for v in xs) else np


def quadric(p: Any, center: Any, axes: Any) -> Any:
    """d_o(p, S) = (p - p_o)^T Omega (p - p_o) - 1, Omega = diag(1/a^2, 1/b^2, 1/c^2) (eq 16).

    Negative inside the ellipsoid, zero on it, positive outside.
    """
    lib = _lib(p, center, axes)
    if lib is ca:
        d = (p - center) / axes
        return ca.sumsqr(d) - 1
    d = (np.asarray(p, float) - np.asarray(center, float)) / np.asarray(axes, float)
    return np.sum(d * d, axis=-1) - 1.0


def cable_cpa(p_q: Any, p_l: Any, center: Any, axes: Any) -> tuple[Any, Any]:
    """Closest point of the cable segment [p_q, p_l] to an ellipsoid in the quadric sense (Appendix C).

    Corrected per SEED-NOTES erratum 3 (with r = p_q - p_o the printed eqs 48-49 hold):
        s_hat = -(r^T W d) / (d^T W d),  W = diag(1/a^2, 1/b^2, 1/c^2),  d = p_l - p_q,
        s* = clip(s_hat, 0, 1),  p_c* = p_q + s* d.
    Returns (p_c*, s*).
    """
    lib = _lib(p_q, p_l, center, axes)
    if lib is ca:
        w = 1.0 / axes**2
        r = p_q - center
        d = p_l - p_q
        s_hat = -ca.sum1(r * w * d) / (ca.sum1(d * w * d) + 1e-12)
        s = ca.fmin(ca.fmax(s_hat, 0), 1)
        return p_q + s * d, s
    axes = np.asarray(axes, float)
    w = 1.0 / axes**2
    r = np.asarray(p_q, float) - np.asarray(center, float)
    d = np.asarray(p_l, float) - np.asarray(p_q, float)
    s_hat = -np.sum(r * w * d, axis=-1) / (np.sum(d * w * d, axis=-1) + 1e-12)
    s = np.clip(s_hat, 0.0, 1.0)
    return np.asarray(p_q, float) + np.asarray(s)[..., None] * d, s
