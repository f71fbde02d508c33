"""A refuge from people walking at the vehicle (ours, ``refuge`` in the planner config; on by default).

The NMPC sees 0.9 s ahead (N = 18). A person walking at 1 m/s who will reach a hovering vehicle in 1.5 s is
beyond that, and when the plan does react, it dodges to the locally best side, which in a small room can
be a corner the person then walks into (30-minute soak: each contact followed a dodge into a corner or
against a wall). This module looks further ahead and across the whole room, in the spirit of the thesis'
assistive steering (eq 30), which also picks a direction for the optimiser to follow:

* **threat**: a moving person (kind ``person``/``moving``, faster than ``min_speed_m_s``) whose
  constant-velocity prediction comes within ``threat_m`` of the vehicle's horizontal position (the vehicle
  held where it is) in the next ``lookahead_s``;
* **goal first**: no refuge while flying straight for the goal (at ``speed_m_s``, then staying there) is
  predicted to keep as much clearance (up to ``enough_m``, less ``switch_gain_m``) as the best refuge: a
  person crossing far ahead, or walking away, leaves the flight alone;
* **refuge**: otherwise, of the points of a ``grid_m`` grid over the workspace less ``wall_margin_m``, the one
  where the vehicle, flying there in a straight line at ``speed_m_s`` and staying, keeps the largest
  smallest horizontal distance to every person's predicted footprint over the look-ahead, counted up to
  ``enough_m`` only (ties, to 5 cm: nearer the goal). Without the cap the farthest corner always won, and a
  corner is where the next person traps the vehicle. The planner steers for it instead of the goal (the
  collision constraints unchanged; the people's field weighted ``field_scale``, optionally near a wall only, see
  :class:`onboard.planner.config.Refuge`) until no threat is left; it changes refuge only for one
  ``switch_gain_m`` better.

Clearances are horizontal, to each obstacle's S_o (the planner's own collision set, people with
``person_buffer_m``) as an ellipse: (|((x, y) - c) / (a, b)| - 1) min(a, b), exact for a round person and
short of the truth (so safe) elsewhere. Static structure that spans the room's height is scored too (a
refuge behind a pillar is no refuge), at rest; predictions reflect at the walls as the planner's do.
Candidates lie within ``speed_m_s * lookahead_s`` of the vehicle (the cost stays bounded in a big room).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from onboard.planner.types import ObstacleEstimate


@dataclass(frozen=True)
class Refuge:
    point_xy: np.ndarray   # (2,) where to go, ENU [m]
    score_m: float         # its smallest predicted clearance over the look-ahead [m]
    threat: str            # the name of the person who triggered it


Predict = Callable[[ObstacleEstimate, np.ndarray], np.ndarray]


def _clearance(d: np.ndarray, ab: np.ndarray) -> np.ndarray:
    """Horizontal clearance [m] of offsets d (..., 2) from an S_o of horizontal semi-axes ab (2,)."""
    return (np.linalg.norm(d / ab, axis=-1) - 1.0) * float(np.min(ab))


def threats(p_xy: np.ndarray, people: Sequence[ObstacleEstimate], axes_xy: Sequence[np.ndarray],
            predict: Predict, lookahead_s: float, threat_m: float, min_speed_m_s: float,
            step_s: float = 0.1) -> list[str]:
    """Names of the people whose predicted S_o (horizontal) comes within ``threat_m`` of ``p_xy``."""
    t = np.arange(0.0, lookahead_s + 1e-9, step_s)
    out = []
    for ob, ab in zip(people, axes_xy, strict=True):
        if float(np.linalg.norm(ob.vel_enu_m_s[:2])) < min_speed_m_s:
            continue
        c = predict(ob, t)[:2].T                                  # (K, 2)
        if float(_clearance(p_xy[None, :] - c, np.asarray(ab, float)).min()) < threat_m:
            out.append(ob.name)
    return out


def path_scores(p_xy: np.ndarray, cand: np.ndarray, people: Sequence[ObstacleEstimate],
                axes_xy: Sequence[np.ndarray], predict: Predict, lookahead_s: float, speed_m_s: float,
                step_s: float = 0.2) -> np.ndarray:
    """(M,) the smallest predicted clearance to any person's S_o (horizontal) [m] of flying from ``p_xy`` to
    each candidate (M, 2) in a straight line at ``speed_m_s`` and staying there, over the look-ahead."""
    t = np.arange(0.0, lookahead_s + 1e-9, step_s)                              # (K,)
    travel = np.linalg.norm(cand - p_xy, axis=1)                                # (M,)
    frac = np.clip(t[None, :] * speed_m_s / np.maximum(travel[:, None], 1e-9), 0.0, 1.0)  # (M, K)
    path = p_xy[None, None, :] + frac[..., None] * (cand - p_xy)[:, None, :]   # (M, K, 2)
    score = np.full(len(cand), np.inf)
    for ob, ab in zip(people, axes_xy, strict=True):
        ab = np.asarray(ab, float)
        c = predict(ob, t)[:2].T                                                # (K, 2)
        q = (path - c[None]) / ab                                               # (M, K, 2), in S_o's axes
        r2 = np.einsum("mkj,mkj->mk", q, q).min(axis=1)                         # nearest over time
        score = np.minimum(score, (np.sqrt(r2) - 1.0) * float(np.min(ab)))
    return score


def candidates(p_xy: np.ndarray, lo_xy: np.ndarray, hi_xy: np.ndarray, grid_m: float, reach_m: float) -> np.ndarray:
    """(M, 2) grid points of the box [lo, hi] (its middle on an axis where lo > hi) within ``reach_m`` of
    ``p_xy``; never empty (the nearest point of the box if none is in reach)."""
    lo, hi = np.asarray(lo_xy, float).copy(), np.asarray(hi_xy, float).copy()
    mid = 0.5 * (lo + hi)
    lo, hi = np.where(lo > hi, mid, lo), np.where(lo > hi, mid, hi)
    xs = np.arange(lo[0], hi[0] + 1e-9, grid_m)
    ys = np.arange(lo[1], hi[1] + 1e-9, grid_m)
    cand = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1).reshape(-1, 2)
    near = cand[np.linalg.norm(cand - p_xy, axis=1) <= reach_m]
    return near if len(near) else np.clip(p_xy, lo, hi)[None, :]


def best_refuge(p_xy: np.ndarray, goal_xy: np.ndarray, people: Sequence[ObstacleEstimate],
                axes_xy: Sequence[np.ndarray], predict: Predict, lo_xy: np.ndarray, hi_xy: np.ndarray,
                lookahead_s: float, grid_m: float, speed_m_s: float,
                enough_m: float = np.inf) -> tuple[np.ndarray, float, np.ndarray, np.ndarray]:
    """(point (2,), its score [m], the candidates (M, 2), their scores (M,)): the refuge search (module
    docstring)."""
    cand = candidates(p_xy, lo_xy, hi_xy, grid_m, speed_m_s * lookahead_s)
    score = path_scores(p_xy, cand, people, axes_xy, predict, lookahead_s, speed_m_s)
    # clearance counts up to enough_m; ties (within 5 cm) go to the candidate nearer the goal
    rank = np.round(np.minimum(score, enough_m) / 0.05) - 1e-3 * np.linalg.norm(cand - goal_xy, axis=1)
    i = int(np.argmax(rank))
    return cand[i], float(score[i]), cand, score
