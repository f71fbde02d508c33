"""Goal-directed assistive steering (article III-B.3, eq 30): the free direction closest to the goal's.

The quadrotor position and the obstacles' expanded ellipsoids S_e are projected on the horizontal plane
(T_P = diag(1, 1, 0)). Of the n_d candidate directions gamma_i = i 2 pi / n_d, a direction is *free* when
the ray from T_P p_q of length min(range, |goal - p_q|_xy) misses every projected ellipse; the steering
direction is the free one with the least angular offset to the goal's heading (eq 30). The cost (eq 31)
then penalises the deviation of the velocity heading from it, see :mod:`onboard.planner.problem`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def _ray_hits_ellipse(origin: np.ndarray, direction: np.ndarray, length: float, center: np.ndarray,
                      axes: np.ndarray) -> bool:
    """Does the segment origin + t direction, t in [0, length], meet the ellipse (x-c)^T W (x-c) <= 1?"""
    w = 1.0 / axes**2
    r = origin - center
    a = float(np.sum(w * direction * direction))
    b = 2.0 * float(np.sum(w * r * direction))
    c = float(np.sum(w * r * r)) - 1.0
    if c <= 0.0:
        return True  # starting inside
    disc = b * b - 4 * a * c
    if disc < 0:
        return False
    sq = np.sqrt(disc)
    t1, t2 = (-b - sq) / (2 * a), (-b + sq) / (2 * a)
    return (0.0 <= t1 <= length) or (0.0 <= t2 <= length)


def steering_direction(p_q: np.ndarray, goal: np.ndarray, centers: Sequence[np.ndarray],
                       axes: Sequence[np.ndarray], n_directions: int, range_m: float) -> np.ndarray | None:
    """Unit 2-vector of gamma* (eq 30), or None when every direction is blocked or the goal is here.

    ``centers``/``axes`` are 3-D ellipsoid centres and semi-axes (S_e); only their x, y parts are used.
    """
    origin = np.asarray(p_q, float)[:2]
    to_goal = np.asarray(goal, float)[:2] - origin
    dist = float(np.hypot(*to_goal))
    if dist < 1e-6:
        return None
    gamma_goal = float(np.arctan2(to_goal[1], to_goal[0]))
    length = min(range_m, dist)
    best: tuple[float, np.ndarray] | None = None
    for i in range(1, n_directions + 1):
        gamma = i * 2.0 * np.pi / n_directions
        e = np.array([np.cos(gamma), np.sin(gamma)])
        if any(_ray_hits_ellipse(origin, e, length, np.asarray(c, float)[:2], np.asarray(a, float)[:2])
               for c, a in zip(centers, axes, strict=True)):
            continue
        offset = abs(float(np.angle(np.exp(1j * (gamma - gamma_goal)))))  # wrapped |gamma - gamma_goal|
        if best is None or offset < best[0] - 1e-12:
            best = (offset, e)
    return None if best is None else best[1]
