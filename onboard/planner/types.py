"""The planner's seam with the onboard loop: frozen dataclasses in, a frozen :class:`PlanResult` out.

Bare vectors live inside the solvers only; the arrays carried here are read-only and their column
order is the model's (:data:`onboard.model.STATE_NAMES`, :data:`onboard.model.INPUT_NAMES`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from enum import IntEnum
from typing import Protocol

import numpy as np

Vec3 = Sequence[float] | np.ndarray  # a 3-vector given as a list/tuple or an array


def _frozen_array(a: object, shape: tuple[int, ...] | None = None, what: str = "array") -> np.ndarray:
    arr = np.array(a, dtype=float)
    if shape is not None and arr.shape != shape:
        raise ValueError(f"{what} must have shape {shape}, got {arr.shape}")
    arr.setflags(write=False)
    return arr


OBSTACLE_KINDS = ("person", "static", "moving")


@dataclass(frozen=True)
class ObstacleEstimate:
    """An obstacle (a person, a box) as the estimator sees it: a cuboid moving at constant velocity.

    ``size_m`` is the cuboid's full extent (u, v, w) along ENU x, y, z; ``center_enu_m`` its centre.
    ``kind`` (the ground station's, ``mavp.wire``): ``person`` (the default, the cautious guess), ``static``
    (structure) or ``moving`` (a thing that moves); the planner detours round ``static`` obstacles only.
    """

    name: str
    center_enu_m: np.ndarray
    vel_enu_m_s: np.ndarray
    size_m: np.ndarray
    kind: str = "person"

    def __post_init__(self) -> None:
        for attr in ("center_enu_m", "vel_enu_m_s", "size_m"):
            arr = _frozen_array(getattr(self, attr), (3,), f"{self.name}.{attr}")
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"obstacle {self.name!r}: {attr} holds NaN or inf: {arr}")
            object.__setattr__(self, attr, arr)
        if np.any(self.size_m <= 0):
            raise ValueError(f"obstacle {self.name!r}: size_m must be positive, got {self.size_m}")
        if self.kind not in OBSTACLE_KINDS:
            raise ValueError(f"obstacle {self.name!r}: kind {self.kind!r} is not one of {OBSTACLE_KINDS}")


@dataclass(frozen=True)
class Setpoint:
    """The command for the vehicle's input controller (article II-B.1), ENU/FLU sign convention."""

    pitch_cmd_rad: float
    roll_cmd_rad: float
    climb_rate_cmd_m_s: float

    def as_array(self) -> np.ndarray:
        return np.array([self.pitch_cmd_rad, self.roll_cmd_rad, self.climb_rate_cmd_m_s])

    @classmethod
    def from_array(cls, u: np.ndarray) -> Setpoint:
        return cls(float(u[0]), float(u[1]), float(u[2]))


class PlanStatus(IntEnum):
    """Outcome of one planner solve. Values below FALLBACK carry a fresh plan."""

    CONVERGED = 0      # KKT/step tolerance met (IPOPT optimal, or SQP converged)
    ITERATE = 1        # real-time iterate: the QP(s) solved, no convergence claimed (RTI)
    TIME_BUDGET = 2    # the budget ran out; the best feasible iterate so far is returned
    FALLBACK = 3       # the solver failed: the time-shifted previous plan is returned
    NO_PLAN = 4        # failed with no previous plan: a hold (zero-input) rollout is returned

    @property
    def fresh(self) -> bool:
        return self < PlanStatus.FALLBACK


@dataclass(frozen=True)
class PlanResult:
    """One solve's outcome. Arrays: x_traj (N+1, 16), u_traj (N, 3), payload_traj (N+1, 3) ENU [m],
    slack_traj (N+1, 3) = [s_c, s_q, s_l] per stage (stage 0 from the measured state)."""

    u0: Setpoint
    x_traj: np.ndarray
    u_traj: np.ndarray
    payload_traj: np.ndarray
    slack_traj: np.ndarray
    status: PlanStatus
    iterations: int
    solve_time_s: float
    max_slack: float             # > tol: a planning violation (thesis III-A.2)
    physical_violation: bool     # the measured state x0 breaches a constraint (slack s_0 > tol)
    consecutive_failures: int    # FALLBACK/NO_PLAN results in a row, for the safety logic
    cost: float                  # objective J (eq 26) of the returned plan
    max_defect: float = 0.0      # largest dynamics defect |x_k+1 - F(x_k, u_k)| of the plan
    obstacles_used: tuple[str, ...] = ()
    obstacles_dropped: tuple[str, ...] = ()   # in range but beyond the slot count (nearest kept)
    message: str = ""

    @property
    def planning_violation(self) -> bool:
        return self.max_slack > SLACK_TOL


SLACK_TOL = 1e-4


class TrajectoryPlanner(Protocol):
    """The planner role as the onboard loop sees it (implemented by :class:`onboard.planner.Planner`)."""

    def solve(self, x0: np.ndarray, goal_enu_m: Vec3, obstacles: Sequence[ObstacleEstimate] = (),
              start_enu_m: Vec3 | None = None, t_budget_s: float | None = None) -> PlanResult: ...

    def reset(self) -> None: ...
