"""Plan-quality measures in metres and seconds (SEED-NOTES: clearances are metric, not quadric values).

* clearance: the least Euclidean distance between an obstacle's cuboid and the vehicle's collision bodies
  (quadrotor sphere, payload sphere, the cable segment), minus the body radii;
* time-to-goal (article eq 44): the time after which |p_q - p_goal| stays below 0.2 m.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from onboard.planner.types import Vec3

GOAL_RADIUS_M = 0.2


def point_box_distance(p: np.ndarray, center: np.ndarray, size: np.ndarray) -> np.ndarray:
    """Euclidean distance from points p (..., 3) to an axis-aligned cuboid (0 inside)."""
    d = np.abs(np.asarray(p, float) - center) - 0.5 * np.asarray(size, float)
    return np.linalg.norm(np.maximum(d, 0.0), axis=-1)


def clearance_m(p_q: np.ndarray, p_l: np.ndarray, center: np.ndarray, size: np.ndarray,
                quad_radius_m: float, payload_radius_m: float, cable_samples: int = 33) -> dict[str, float]:
    """Metric clearances [m] of quadrotor, payload and cable to one cuboid (negative: contact)."""
    s = np.linspace(0.0, 1.0, cable_samples)[:, None]
    cable = np.asarray(p_q)[None, :] + s * (np.asarray(p_l) - np.asarray(p_q))[None, :]
    return {
        "quadrotor": float(point_box_distance(p_q, center, size)) - quad_radius_m,
        "payload": float(point_box_distance(p_l, center, size)) - payload_radius_m,
        "cable": float(np.min(point_box_distance(cable, center, size))),
    }


def time_to_goal(t_s: Sequence[float] | np.ndarray, pos: np.ndarray, goal: Vec3,
                 radius_m: float = GOAL_RADIUS_M) -> float:
    """Eq 44: the earliest time after which the distance to the goal strictly stays below radius (inf if
    it does not end inside)."""
    d = np.linalg.norm(np.asarray(pos, float) - np.asarray(goal, float), axis=1)
    outside = np.nonzero(d >= radius_m)[0]
    if outside.size == 0:
        return float(t_s[0])
    last = int(outside[-1])
    return float(t_s[last + 1]) if last + 1 < len(t_s) else float("inf")
