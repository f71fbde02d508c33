"""Which way round: the side of the deadlock breaker's sideways guess, chosen by where the free gap is.

A stalled plan (:meth:`onboard.planner.planner.Planner._is_stalled`) sits in a local minimum of the cost in
front of something that blocks the straight line to the goal. The breaker warm-starts the next solve with a
sideways tilt, normal to that line. Which side matters: in the slalom's second gate the nearest obstacle
centre (the first gate's pole, behind the vehicle) is on the side of the only gap, so "away from the
nearest centre" pushed the vehicle into the panel's corner for good.

The side chosen here is the one with the nearer free gap across the blocking obstacle: going out from the
blocker's centre along the normal to the goal direction, the first lateral offset from which a ``min_gap_m``
wide corridor, parallel to the goal direction and as long as the blocker is wide along it, is clear of every
used obstacle's S_o (horizontally for an obstacle that spans the room's height, else at the vehicle's height)
and inside the workspace less the quadrotor's radius. The
blocker is the used obstacle whose S_o the segment to the goal enters first, else the nearest one ahead,
else the nearest. Equal gaps (a symmetric scene) fall back to: away from the blocker's centre, then the
side with more room to the walls, then left of the goal direction.

The gap's middle is also a *detour*: a stalled plan sits in a basin of the potential field, and a sideways
warm start alone slides back into it (the slalom's first gate: 40 kicks in 20 s, none escaped). With
``deadlock.detour_s`` > 0 the planner steers for the gap point instead of the goal until it is within
``deadlock.detour_reach_m`` of it or the time is up (:meth:`onboard.planner.planner.Planner.solve`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from onboard.model.geometry import quadric

SCAN_STEP_M = 0.05


@dataclass(frozen=True)
class Gap:
    """The breaker's choice: ``side`` (2,) unit, horizontal; ``point`` (3,) the middle of the gap's first
    ``min_gap_m`` at p's height (None: none found, or a symmetric scene); ``blocker`` its obstacle's index;
    ``one_way``: the other side has no gap (a gate)."""

    side: np.ndarray
    point: np.ndarray | None
    blocker: int | None
    one_way: bool = False  # the other side has no gap at all (a gate: the only way past is this side)


def inside(q: np.ndarray, c: np.ndarray, ax: np.ndarray) -> np.ndarray:
    """Points q (..., 3) inside the axis-aligned ellipsoid (c, ax), by the model's d_o (eq 16); ax[2] = inf:
    a vertical cylinder."""
    return np.asarray(quadric(q, c, ax)) < 0.0


def stall_side(p: np.ndarray, goal: np.ndarray, centers: Sequence[np.ndarray], axes: Sequence[np.ndarray],
               ws_min: np.ndarray, ws_max: np.ndarray, radius_m: float, min_gap_m: float,
               room: Callable[[np.ndarray], float]) -> Gap:
    """The side (normal to p -> goal) and gap to go round by (:class:`Gap`). ``centers`` / ``axes``:
    the used obstacles' S_o (axes[i][2] = inf for one spanning the room's height); ``room(d)``: distance
    from p to the wall along d."""
    p = np.asarray(p, float)
    e = np.asarray(goal, float)[:2] - p[:2]
    d0 = max(float(np.linalg.norm(e)), 1e-9)
    e = e / d0
    n = np.array([-e[1], e[0]])  # left
    if not centers:
        return Gap(-n if room(-n) > room(n) + 1e-2 else n, None, None)
    C = np.array(centers, float)
    A = np.array(axes, float)
    rel = C[:, :2] - p[:2]
    along = rel @ e
    # the blocker: the S_o the segment to the goal enters first
    s = np.linspace(0.0, d0, max(2, int(d0 / SCAN_STEP_M) + 1))
    seg = p[None, :] + np.c_[s[:, None] * e[None, :], np.zeros((s.size, 1))]
    first = [(float(s[np.argmax(hit)]), i) for i in range(len(C))
             if (hit := inside(seg, C[i], A[i])).any()]
    if first:
        blocker = min(first)[1]
    else:
        ahead = [i for i in range(len(C)) if along[i] > 0.0]
        pool = ahead or list(range(len(C)))
        blocker = min(pool, key=lambda i: float(np.linalg.norm(rel[i])))
    base = p.copy()
    base[:2] = p[:2] + max(float(along[blocker]), 0.0) * e
    lo, hi = np.asarray(ws_min, float)[:2] + radius_m, np.asarray(ws_max, float)[:2] - radius_m
    need = max(1, int(np.ceil(min_gap_m / SCAN_STEP_M)) + 1)

    # the blocker's half-width along e: a gap must be clear over the whole crossing, not at one point (a point
    # beside the panel in front of a gate is not a way through it)
    ab = A[blocker][:2]
    half = 1.0 / float(np.sqrt(np.sum((e / ab) ** 2)))
    t = np.linspace(-half, half, max(2, int(2 * half / SCAN_STEP_M) + 1))
    reach = float(np.hypot(*(np.asarray(ws_max, float)[:2] - np.asarray(ws_min, float)[:2])))
    b = np.arange(0.0, reach + SCAN_STEP_M, SCAN_STEP_M)

    def gap(side: np.ndarray) -> float:
        q = np.repeat(np.repeat(base[None, None, :], b.size, axis=0), t.size, axis=1)  # (b, t, 3)
        q[..., :2] += b[:, None, None] * side[None, None, :] + t[None, :, None] * e[None, None, :]
        free = np.all((q[..., :2] >= lo) & (q[..., :2] <= hi), axis=-1)
        for c, ax in zip(C, A, strict=True):
            free &= ~inside(q, c, ax)
        clear = free.all(axis=1)
        run = 0
        for k, f in enumerate(clear):
            run = run + 1 if f else 0
            if run >= need:
                return float(b[k - need + 1])
        return np.inf

    g_left, g_right = gap(n), gap(-n)
    if abs(g_left - g_right) > 1e-9:
        side, offset = (n, g_left) if g_left < g_right else (-n, g_right)
        point = base.copy()
        point[:2] += (offset + 0.5 * min_gap_m) * side
        return Gap(side, point, blocker, one_way=not np.isfinite(max(g_left, g_right)))
    off = float(n @ rel[blocker])
    if abs(off) >= 1e-2:
        return Gap(-np.sign(off) * n, None, blocker)
    return Gap(-n if room(-n) > room(n) + 1e-2 else n, None, blocker)
