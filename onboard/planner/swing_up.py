"""Swing-up: pump the payload's swing sideways before passing over structure that the hanging load cannot
clear (ours, ``swing_up`` in the planner config; on by default).

The thesis' high bar (VI-A) is "impossible to execute without reducing the system's total vertical dimension
by swinging the load". A local plan does not find that swing from a hover: with the load hanging straight
down the payload's height has no first-order dependence on the swing angles (z_l = z_q - l cos(phi) cos(theta),
whose gradient is 0 at phi = theta = 0). The Gauss-Newton model (RTI), and a converged interior point solve
alike, then see a forward swing only as the payload moving into the bar at the same height, and the plan
stops in front of it (the thesis' "deadlock"). Measured on the planner's own plant (``agile_bar``, N = 18 and
36, Δt 0.05-0.1 s, IPOPT or RTI, with and without a pumping swing along the pass): no pass.

What works is a swing *across* the pass: it lifts the payload without carrying it into the bar, and once the
angles are large the model sees the lift. So while the vehicle is short of such an obstacle the planner's goal
is offset sideways, normal to the line to the goal, by ``offset_m`` against the payload's sideways swing rate
(energy pumping: the quadrotor accelerates away from the way the load swings, as one pumps a swing), the goal's
along-track part unchanged; the collision constraints and the field are untouched, so the plan stays as safe as
any other. Once the quadrotor is past the obstacle's centre the real goal comes back.

The trigger, each period: a static obstacle (kind ``static``, standing still) whose S_o does not span the room's
height (:meth:`onboard.planner.problem.PlannerProblem.blocks_height`), whose centre lies ahead along the line to
the goal within ``range_m`` and before the goal, which the quadrotor's straight line to the goal clears and the
payload's, hanging a cable length below, enters.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from onboard.model.geometry import quadric

SAMPLE_STEP_M = 0.05


def lateral_rate(theta: float, phi: float, theta_dot: float, phi_dot: float, length_m: float,
                 n: np.ndarray) -> float:
    """The payload's horizontal velocity relative to the quadrotor along the unit vector n (2,) [m/s], from
    the cable vector l [sin(phi) cos(theta), sin(theta), -cos(phi) cos(theta)] (:mod:`onboard.model.kinematics`)."""
    st, ct, sp, cp = np.sin(theta), np.cos(theta), np.sin(phi), np.cos(phi)
    v = length_m * np.array([-sp * st * theta_dot + cp * ct * phi_dot, ct * theta_dot])
    return float(v @ n)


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
        if np.any(np.asarray(quadric(line, c, ax)) < 0.0):
            continue  # the quadrotor's own line is blocked: a thing to go round, not over
        if np.any(np.asarray(quadric(hang, c, ax)) < 0.0) and along < best:
            best, best_i = along, i
    return best_i


def pump_goal(goal: np.ndarray, p_q: np.ndarray, rate_m_s: float, offset_m: float) -> np.ndarray:
    """The goal offset sideways (normal to the line p_q -> goal, horizontal) by ``offset_m`` against the
    payload's sideways rate ``rate_m_s`` along the left normal; at rest (|rate| < 1 mm/s): to the left."""
    goal, p_q = np.asarray(goal, float), np.asarray(p_q, float)
    e = goal[:2] - p_q[:2]
    e = e / max(float(np.linalg.norm(e)), 1e-9)
    n = np.array([-e[1], e[0]])
    sign = -np.sign(rate_m_s) if abs(rate_m_s) > 1e-3 else 1.0
    out = goal.copy()
    out[:2] += sign * offset_m * n
    return out
