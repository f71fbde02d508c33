"""Benchmark scenes of the thesis' simulation study (article V-A) as obstacle sources over time.

* ``head_on`` (V-A1): the quadrotor from (-2, 0, 1.1) with a random initial swing (|theta_l|, |phi_l| <
  10 deg) to (2, 0, 1.1); one person (cuboid 0.5 x 0.5 x 1.8 m, SEED-NOTES' choice) from (2, 0) walking
  at 0.5 m/s towards it, so they swap places.
* ``random`` (V-A2): (-2.5, -1, 1) to (2.5, 1, 1) among n_o people at random positions in the workspace
  (at least 1 m from start and goal) with random constant velocities <= 1 m/s, walking straight on (also
  out of the workspace), as the thesis' "randomised dynamic obstacles" read. ``bounce=True`` keeps them in
  the room instead (reflected at the walls): a much harder, often unavoidable crowd (8 people whose S_o
  are 1.3 m wide in a 3 m wide room), kept as an option.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from onboard.model import hover_state
from onboard.planner.types import ObstacleEstimate

PERSON_SIZE_M = np.array([0.5, 0.5, 1.8])


@dataclass
class Walker:
    name: str
    pos_xy: np.ndarray
    vel_xy: np.ndarray


@dataclass
class Scene:
    """A start state, a goal, and people moving at constant velocity (reflected at the walls)."""

    name: str
    x0: np.ndarray
    goal: np.ndarray
    walkers: list[Walker]
    bounds_xy: tuple[tuple[float, float], tuple[float, float]] | None = None

    def obstacles(self) -> list[ObstacleEstimate]:
        return [ObstacleEstimate(w.name, np.array([*w.pos_xy, 0.5 * PERSON_SIZE_M[2]]),
                                 np.array([*w.vel_xy, 0.0]), PERSON_SIZE_M) for w in self.walkers]

    def advance(self, dt: float) -> None:
        for w in self.walkers:
            w.pos_xy = w.pos_xy + w.vel_xy * dt
            if self.bounds_xy is None:
                continue
            for i, (lo, hi) in enumerate(self.bounds_xy):
                half = 0.5 * PERSON_SIZE_M[i]
                if (w.pos_xy[i] < lo + half and w.vel_xy[i] < 0) or (w.pos_xy[i] > hi - half and w.vel_xy[i] > 0):
                    w.vel_xy[i] = -w.vel_xy[i]


def head_on(rng: np.random.Generator) -> Scene:
    swing = rng.uniform(-np.radians(10.0), np.radians(10.0), 2)
    return Scene("head_on", hover_state((-2.0, 0.0, 1.1), swing_rad=tuple(swing)), np.array([2.0, 0.0, 1.1]),
                 [Walker("person", np.array([2.0, 0.0]), np.array([-0.5, 0.0]))])


def random_movers(rng: np.random.Generator, n: int, workspace_min: tuple[float, float, float],
                  workspace_max: tuple[float, float, float], bounce: bool = False) -> Scene:
    start, goal = np.array([-2.5, -1.0, 1.0]), np.array([2.5, 1.0, 1.0])
    lo, hi = np.array(workspace_min[:2]), np.array(workspace_max[:2])
    walkers: list[Walker] = []
    while len(walkers) < n:
        p = rng.uniform(lo + 0.25, hi - 0.25)
        if min(np.linalg.norm(p - start[:2]), np.linalg.norm(p - goal[:2])) < 1.0:
            continue
        speed, heading = rng.uniform(0.0, 1.0), rng.uniform(-np.pi, np.pi)
        walkers.append(Walker(f"person{len(walkers)}", p, speed * np.array([np.cos(heading), np.sin(heading)])))
    bounds = ((float(lo[0]), float(hi[0])), (float(lo[1]), float(hi[1])))
    return Scene("random", hover_state(tuple(start)), goal, walkers, bounds if bounce else None)
