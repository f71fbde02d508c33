"""Swing-up: pump the payload's swing sideways before passing over structure that the hanging load cannot
clear (ours, ``swing_up`` in the planner config; on by default).

The thesis' high bar (VI-A) is "impossible to execute without reducing the system's total vertical dimension
by swinging the load". At the thesis' horizon (N = 18 at Δt = 0.05 s: 0.9 s, half a swing period) the plan does
not find that swing from a hover and stops about 0.4 m in front of the bar, the thesis' "deadlock". The
payload's height is of second order in the swing angles (z_l = z_q - l cos(phi) cos(theta), flat at
phi = theta = 0), so the lift a swing brings shows only once the swing is large, which a 0.9 s plan from rest
never reaches. A plan that sees a whole swing period does find it, as the thesis expected ("increasing the
horizon could rectify this"): on the planner's own plant (``agile_bar``, swing-up off) N = 36 flies 6 of 6
passes, 18 cm clear, and N = 18 at Δt = 0.1 s flies 6 of 6, 0.7 cm clear; N = 18 at Δt = 0.05 s flies none
(the RTI or converged IPOPT). The swing-up keeps N = 18 and its solve time.

The swing-up pumps a swing *across* the pass instead: it lifts the payload without carrying it into the bar, and
once the angles are large the model sees the lift. So while the vehicle is short of such an obstacle the
planner's goal is offset sideways, normal to the line to the goal, by ``offset_m`` against the payload's
sideways swing rate (energy pumping: the quadrotor accelerates away from the way the load swings, as one pumps a
swing), the goal's along-track part unchanged; the collision constraints and the field are untouched, so the
plan stays as safe as any other. Once the quadrotor is past the obstacle's centre the real goal comes back.

The trigger, each period: a static obstacle (kind ``static``, standing still) whose S_o does not span the room's
height (:meth:`onboard.planner.problem.PlannerProblem.blocks_height`), whose centre lies ahead along the line to
the goal within ``range_m`` and before the goal, which the quadrotor's straight line to the goal clears and the
payload's, hanging a cable length below, enters.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from onboard.model.kinematics import cable_vector
from onboard.model.layout import IDX, POS
from onboard.planner.stall import inside

SAMPLE_STEP_M = 0.05
RATE_STEP_S = 1e-4


def lateral_rate(theta: float, phi: float, theta_dot: float, phi_dot: float, length_m: float,
                 n: np.ndarray) -> float:
    """The payload's horizontal velocity relative to the quadrotor along the unit vector n (2,) [m/s]: the
    model's cable vector (:func:`onboard.model.kinematics.cable_vector`) differentiated along the swing rates
    (a central difference, exact to O(RATE_STEP_S^2))."""
    h = RATE_STEP_S
    ahead = np.asarray(cable_vector(theta + h * theta_dot, phi + h * phi_dot, length_m), float)
    behind = np.asarray(cable_vector(theta - h * theta_dot, phi - h * phi_dot, length_m), float)
    return float((ahead - behind)[:2] @ np.asarray(n, float)) / (2.0 * h)


def blocker_over(p_q: np.ndarray, goal: np.ndarray, length_m: float, centers: Sequence[np.ndarray],
                 axes: Sequence[np.ndarray], range_m: float) -> int | None:
    """Index of the nearest obstacle (centres, S_o semi-axes) the pass must swing over (module docstring),
    else None."""
    p_q, goal = np.asarray(p_q, float), np.asarray(goal, float)
    e = goal[:2] - p_q[:2]
    d0 = float(np.linalg.norm(e))
    if d0 < 1e-6:
        return None
    e = e / d0
    s = np.linspace(0.0, 1.0, max(2, int(d0 / SAMPLE_STEP_M) + 1))[:, None]
    line = p_q[None, :] + s * (goal - p_q)[None, :]
    hang = line - np.array([0.0, 0.0, length_m])
    best, best_i = np.inf, None
    for i, (c, ax) in enumerate(zip(centers, axes, strict=True)):
        c = np.asarray(c, float)
        along = float((c[:2] - p_q[:2]) @ e)
        if not (0.0 < along <= range_m and along < d0):
            continue
        if inside(line, c, ax).any():
            continue  # the quadrotor's own line is blocked: a thing to go round, not over
        if inside(hang, c, ax).any() and along < best:
            best, best_i = along, i
    return best_i


def pump_goal(goal: np.ndarray, x: np.ndarray, length_m: float, offset_m: float) -> np.ndarray:
    """The goal offset sideways (normal to the line from the quadrotor of state x (16,) to the goal,
    horizontal) by ``offset_m`` against the payload's sideways swing rate (:func:`lateral_rate`); at rest
    (|rate| < 1 mm/s): to the left."""
    goal, x = np.asarray(goal, float), np.asarray(x, float)
    e = goal[:2] - x[POS][:2]
    e = e / max(float(np.linalg.norm(e)), 1e-9)
    n = np.array([-e[1], e[0]])
    rate = lateral_rate(float(x[IDX["theta_l_rad"]]), float(x[IDX["phi_l_rad"]]),
                        float(x[IDX["theta_l_dot_rad_s"]]), float(x[IDX["phi_l_dot_rad_s"]]), length_m, n)
    sign = -np.sign(rate) if abs(rate) > 1e-3 else 1.0
    out = goal.copy()
    out[:2] += sign * offset_m * n
    return out
