"""The thesis' baselines of Table IV (article V-B), built from the same problem and solvers.

* **Minimal swing**: the NMPC with w_swing = 1 (instead of 0.001), N = 18: :func:`minimal_swing_config`.
* **Pre-generated**: one long offline solve (N = 200, IPOPT to convergence) from start to goal, then
  tracked (:class:`PregeneratedTracker`). Choices the thesis leaves open, made here:
  (i) with eq 28 as a *terminal* cost only, a 10 s plan has no reason to arrive before its end, while the
  thesis' pre-generated plan arrives *earlier* than the NMPC (2.25 s vs 2.65 s); so the offline problem
  also carries eq 28 as a stage cost (``weights.navigation_stage``, default 1.0 here);
  (ii) the initial guess is the NMPC's own closed-loop flight on the planner's model (N = 18, 200 periods):
  from hover with zero inputs the simple task took 3x as long off-line, to the same plan
  (``python -m tools.pregen_offline simple_task --cold``); the guess's flight is part of the offline time.
  The receding horizon's deadlock breaker is off for the offline solve (it aimed the whole plan at the
  slalom's first gap, and the plan never reached the goal);
  (iii) "tracked" is a time-varying LQR on the planner's model linearised along the plan
  (:func:`tracking_gains`), fed the plant's state: on the planner's own plant it replays the plan, and
  under model mismatch it corrects the drift an open-loop replay cannot (the replay without gains is still
  there: ``PregeneratedTracker.setpoint(t)``). Obstacles are predicted at constant velocity over the plan.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

import casadi as ca
import numpy as np
from scipy.linalg import solve_discrete_are

from onboard.model.layout import NU, NX, POS, SWING, SWING_RATE, VEL
from onboard.model.params import VehicleParams
from onboard.planner.config import PlannerConfig, SolverMethod
from onboard.planner.planner import Planner
from onboard.planner.types import ObstacleEstimate, PlanResult, Setpoint, Vec3

PREGENERATED_HORIZON = 200
# the tracker's LQR weights, per state (position, velocity, swing, swing rate; the input-model states
# lightly) and per input: picked once, not tuned; with them the simple task's plan is followed within 2.4 mm on
# the nominal plant (python -m tools.pregen_offline simple_task)
TRACK_Q = {"position": 20.0, "velocity": 2.0, "swing": 0.5, "swing_rate": 0.05, "other": 1e-3}
TRACK_R = (20.0, 20.0, 2.0)


def minimal_swing_config(config: PlannerConfig, swing_weight: float = 1.0) -> PlannerConfig:
    """Table IV's "minimal swing" NMPC: the same planner with a high swing weight."""
    return config.replace(weights={**config.weights.model_dump(), "swing": swing_weight})


def pregenerated_config(config: PlannerConfig, horizon: int = PREGENERATED_HORIZON,
                        navigation_stage: float = 1.0) -> PlannerConfig:
    """The offline problem: long horizon, converged IPOPT, eq 28 also as a stage cost."""
    return config.replace(
        horizon=horizon,
        weights={**config.weights.model_dump(), "navigation_stage": navigation_stage},
        solver={**config.solver.model_dump(), "method": SolverMethod.IPOPT.value,
                "ipopt_max_iterations": 3000})


@dataclass(frozen=True)
class PregeneratedTracker:
    """Tracks a pre-generated plan: ``setpoint(t, x)`` is the stage's planned input corrected by the
    time-varying LQR gain for the state ``x`` (clipped to the input limits); after the plan's end, the LQR
    holds its last state. ``setpoint(t)`` without a state (or without gains) replays the plan open-loop,
    zero inputs after its end."""

    plan: PlanResult
    dt_s: float
    offline_s: float
    offline_build_s: float | None = None  # of offline_s: building the NLP (a first build compiles its derivatives)
    gains: np.ndarray | None = None       # (N + 1, 3, 16): stage k's K, the last one the plan's end
    u_lb: np.ndarray | None = None
    u_ub: np.ndarray | None = None

    def setpoint(self, t_s: float, x: np.ndarray | None = None) -> Setpoint:
        k = int(np.floor(t_s / self.dt_s + 1e-9))
        n = self.plan.u_traj.shape[0]
        if x is None or self.gains is None:
            if k < 0 or k >= n:
                return Setpoint(0.0, 0.0, 0.0)
            return Setpoint.from_array(self.plan.u_traj[k])
        k = min(max(k, 0), n)
        u_ref = self.plan.u_traj[k] if k < n else np.zeros(NU)
        u = u_ref - self.gains[k] @ (np.asarray(x, float) - self.plan.x_traj[k])
        if self.u_lb is not None and self.u_ub is not None:
            u = np.clip(u, self.u_lb, self.u_ub)
        return Setpoint.from_array(u)


def tracking_gains(planner: Planner, plan: PlanResult, q: dict[str, float] | None = None,
                   r: Sequence[float] = TRACK_R) -> np.ndarray:
    """Time-varying LQR gains (N + 1, 3, 16) along ``plan`` on the planner's discrete model (its RK2 step,
    linearised at each planned state and input); the last is the infinite-horizon gain at the plan's end
    (hover inputs), which also ends the backward recursion."""
    pr = planner.problem
    qd = {**TRACK_Q, **(q or {})}
    Q = np.full(NX, qd["other"])
    Q[POS], Q[VEL], Q[SWING], Q[SWING_RATE] = qd["position"], qd["velocity"], qd["swing"], qd["swing_rate"]
    Qm, R = np.diag(Q), np.diag(np.asarray(r, float))
    x, u = ca.SX.sym("x", NX), ca.SX.sym("u", NU)
    xn = pr.dynamics(x, u, ca.DM.zeros(pr.np), pr.pv)
    jac = ca.Function("AB", [x, u], [ca.jacobian(xn, x), ca.jacobian(xn, u)])

    def ab(xk: np.ndarray, uk: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        A, B = jac(xk, uk)
        return np.asarray(A, float), np.asarray(B, float)

    def gain(A: np.ndarray, B: np.ndarray, P: np.ndarray) -> np.ndarray:
        return np.asarray(np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A))

    n = plan.u_traj.shape[0]
    A, B = ab(plan.x_traj[-1], np.zeros(NU))
    P = np.asarray(solve_discrete_are(A, B, Qm, R))  # the plan's end: the infinite-horizon Riccati solution
    K_all = np.zeros((n + 1, NU, NX))
    K_all[n] = gain(A, B, P)
    for k in range(n - 1, -1, -1):
        A, B = ab(plan.x_traj[k], plan.u_traj[k])
        K = gain(A, B, P)
        K_all[k] = K
        P = Qm + A.T @ P @ (A - B @ K)
        P = 0.5 * (P + P.T)
    return K_all


def nmpc_flight(config: PlannerConfig, vehicle: VehicleParams, x0: np.ndarray, goal_enu_m: Vec3,
                obstacles: Sequence[ObstacleEstimate], periods: int) -> tuple[np.ndarray, np.ndarray]:
    """The NMPC's closed-loop flight on the planner's own model: states (periods + 1, 16), inputs (periods, 3)."""
    nmpc = Planner(config, vehicle, progress=False)
    pr = nmpc.problem
    X, U = [np.asarray(x0, float)], []
    p0 = np.zeros(pr.np)
    for _ in range(periods):
        u = nmpc.solve(X[-1], goal_enu_m, obstacles).u0.as_array()
        U.append(u)
        X.append(np.asarray(pr.dynamics(X[-1], u, p0, pr.pv), float).ravel())
    return np.array(X), np.array(U)


def pregenerate(config: PlannerConfig, vehicle: VehicleParams, x0: np.ndarray, goal_enu_m: Vec3,
                obstacles: Sequence[ObstacleEstimate] = (), horizon: int = PREGENERATED_HORIZON,
                navigation_stage: float = 1.0, warm_start: bool = True) -> PregeneratedTracker:
    """Solve the whole task offline once (Table IV "pre-generated") and return its tracker.

    ``config`` is the NMPC's; ``warm_start`` seeds the offline solve with the NMPC's closed-loop flight on
    the planner's model (else: hover, zero inputs). The detection range is lifted for the offline solve (the
    plan sees every obstacle from the start). ``offline_s`` includes the guess's flight and building the
    NLP, as the thesis' "off-line computation" includes its set-up; ``offline_build_s`` is that build alone. The
    first build on a machine also compiles the NLP's stage derivatives (gcc, :mod:`onboard.planner.nlp_derivatives`;
    about 15 s, then cached on disk for every task and horizon).
    """
    t0 = time.perf_counter()
    cfg = pregenerated_config(config, horizon, navigation_stage)
    # the deadlock breaker (detours through gaps, sideways guesses) is for the receding horizon: off here, else
    # the whole-task plan would be aimed at the first gate's gap instead of the goal
    cfg = cfg.replace(obstacles={**cfg.obstacles.model_dump(), "detection_range_m": 1e3,
                                 "slots": max(1, len(obstacles))},
                      deadlock={**cfg.deadlock.model_dump(), "enabled": False})
    planner = Planner(cfg, vehicle, progress=False)
    t_build = time.perf_counter() - t0
    if warm_start:
        planner.seed_trajectory(*nmpc_flight(config, vehicle, x0, goal_enu_m, obstacles, horizon))
    plan = planner.solve(x0, goal_enu_m, obstacles)
    gains = tracking_gains(planner, plan)
    return PregeneratedTracker(plan=plan, dt_s=cfg.dt_s, offline_s=time.perf_counter() - t0, offline_build_s=t_build,
                               gains=gains,
                               u_lb=planner.problem.u_lb.copy(), u_ub=planner.problem.u_ub.copy())
