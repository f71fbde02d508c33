"""The receding-horizon planner (article III-A.1): one solve per control period, never garbage.

Every :meth:`Planner.solve`

1. builds the stage parameters (goal, normaliser, predicted obstacles in range, steering direction);
2. warm-starts the method from the time-shifted previous solution (primal and, for IPOPT, dual);
3. runs the method within the time budget; with ``solver.refine_iterations`` it takes further SQP
   iterations from the new plan (same state) while that plan still needs slack (a planning violation);
4. turns its inputs into the returned plan by a rollout through the planner's model F, so the plan's
   states obey the dynamics exactly, and prices the slack that plan needs (planning violation);
5. on failure returns the shifted previous plan (or, with none, a hold rollout), flagged, and counts
   consecutive failures for the safety logic. When a method ran out of time the better (by objective)
   of its iterate and the shifted previous plan is returned.

The physical violation (article III-A.2) is judged on the measured state x_0: it breaches a collision
or workspace constraint (its slack s_0 > 0) or a state bound.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from onboard.codegen import NumpyCall
from onboard.model.geometry import ellipsoid_axes_from_cuboid
from onboard.model.layout import NU, NX, POS, VEL
from onboard.model.params import CABLE_LENGTH_INDEX, VehicleParams
from onboard.planner import refuge, stall, swing_up
from onboard.planner.assess import assess_function
from onboard.planner.base import Iterate, PlanningMethod, RawOutcome
from onboard.planner.config import PlannerConfig, SolverMethod
from onboard.planner.nlp import IpoptMethod
from onboard.planner.problem import NS, PlannerProblem, StageParameters
from onboard.planner.rti import RtiMethod
from onboard.planner.scout import Scout, resample_inputs
from onboard.planner.types import SLACK_TOL, ObstacleEstimate, PlanResult, PlanStatus, Setpoint, Vec3


@dataclass(frozen=True)
class _Assessed:
    X: np.ndarray        # (16, N+1) rollout
    S: np.ndarray        # (3, N+1) least slacks, column 0 for the measured state
    J: float             # objective with the slack term
    defect: float        # the method iterate's largest dynamics defect
    PL: np.ndarray       # (3, N+1) payload positions


class PlannerInputError(ValueError):
    """The state, goal or start handed to the planner is malformed (wrong size, NaN/inf)."""


def make_method(problem: PlannerProblem, method: SolverMethod | str | None = None,
                progress: bool = True) -> PlanningMethod:
    """The solving method for a problem: the config's, or the one named."""
    m = SolverMethod(method) if method is not None else problem.config.solver.method
    if m is SolverMethod.RTI:
        return RtiMethod(problem, progress=progress)
    return IpoptMethod(problem, progress=progress)


def _vec(v: Sequence[float] | np.ndarray, n: int, what: str) -> np.ndarray:
    a = np.asarray(v, float).ravel()
    if a.size != n or not np.isfinite(a).all():
        raise PlannerInputError(f"{what} must be {n} finite numbers, got {a}")
    return a


class Planner:
    """NMPC planner on the one model: ``Planner(config, vehicle).solve(x0, goal, obstacles)``."""

    def __init__(self, config: PlannerConfig, vehicle: VehicleParams,
                 method: SolverMethod | str | None = None, progress: bool = True) -> None:
        self.config = config
        self.vehicle = vehicle
        self.problem = PlannerProblem(config, vehicle)
        self.method = make_method(self.problem, method, progress)
        # the fused assessment (onboard.planner.assess); the RTI method compiles it with its linearisation
        self._assess_np = NumpyCall(getattr(self.method, "assess_fn", None) or assess_function(self.problem))
        N = self.problem.N
        n_x, n_s = NX * (N + 1), NS * (N + 1)
        self._assess_split = (n_x, n_x + n_s, n_x + 2 * n_s)
        self._zeros_X = np.zeros((NX, N + 1))
        self._zeros_P = np.zeros((self.problem.np, N + 1))
        self._prev: Iterate | None = None
        self._biased_now = False
        self._prev_U: np.ndarray | None = None
        self._failures = 0
        self._goal: np.ndarray | None = None
        self._start: np.ndarray | None = None
        self._seed: Iterate | None = None
        self._stalled = 0
        # a live detour: (gap point, where it began, cycles left, the goal it serves, its blocker's name)
        self._detour: tuple[np.ndarray, np.ndarray, int, np.ndarray, str] | None = None
        self._refuge: tuple[refuge.Refuge, np.ndarray] | None = None  # (the refuge, where the flight to it began)
        self._tilt_to_accel = self._input_map()
        self._scout = self._make_scout() if config.scout.enabled else None
        self._scout_hold = 0  # periods the scout flies on without a threat (scout.hold_s)

    def _make_scout(self) -> Scout:
        """The scout's coarse planner: this config on the scout's stages, solved by the Gauss-Newton SQP, with
        the refuge, the deadlock breaker, the swing-up and the scout itself off."""
        sc = self.config.scout
        cfg = self.config.replace(horizon=sc.horizon, dt_s=sc.dt_s, refuge={"enabled": False},
                                  deadlock={"enabled": False}, swing_up={"enabled": False}, scout={"enabled": False},
                                  solver={"method": "rti", "max_iterations": sc.iterations})
        return Scout(Planner(cfg, self.vehicle, progress=False), sc.starts, sc.guesses_per_period, self.config.dt_s,
                     sc.guess_tilt_s, sc.refresh_slack)

    def _input_map(self) -> np.ndarray:
        """M (2, 2): horizontal velocity gained per unit [pitch, roll] command from hover (the one model's
        F, yaw as modelled), so a sideways tilt for :meth:`_stall_guess` is found without re-deriving signs."""
        pr = self.problem
        x = np.zeros(NX)
        M = np.zeros((2, 2))
        for j in range(2):
            u = np.zeros(NU)
            u[j] = 1e-2
            xk = x.copy()
            for _ in range(10):
                xk = np.asarray(pr.dynamics(xk, u, np.zeros(pr.np), pr.pv), float).ravel()
            M[:, j] = xk[VEL][:2] / 1e-2
        return M

    def seed(self, plan: PlanResult) -> None:
        """Warm-start the next solve from ``plan`` as it is (not shifted): for solving the same state
        again, e.g. a reference solve from another method's plan."""
        self.seed_trajectory(plan.x_traj, plan.u_traj)

    def seed_trajectory(self, x_traj: np.ndarray, u_traj: np.ndarray) -> None:
        """Warm-start the next solve from a state trajectory (N+1, 16) and its inputs (N, 3), e.g. a
        closed-loop flight of a shorter-horizon planner (the pre-generated baseline's initial guess)."""
        N = self.problem.N
        X, U = np.asarray(x_traj, float), np.asarray(u_traj, float)
        if X.shape != (N + 1, NX) or U.shape != (N, NU) or not (np.isfinite(X).all() and np.isfinite(U).all()):
            raise PlannerInputError(f"a warm start needs finite ({N + 1}, {NX}) states and ({N}, {NU}) inputs, "
                                    f"got {X.shape} and {U.shape}")
        self._seed = Iterate(X=X.T.copy(), U=U.T.copy(), S=np.zeros((NS, N + 1)))

    def reset(self) -> None:
        """Forget the warm start, the remembered start and the failure count (e.g. after a mode change)."""
        self._prev, self._prev_U, self._failures, self._goal, self._start = None, None, 0, None, None
        self._refuge = None
        self._seed = None
        self._stalled = 0
        self._detour = None
        self._scout_hold = 0
        if self._scout is not None:
            self._scout.reset()

    @property
    def consecutive_failures(self) -> int:
        return self._failures

    @property
    def cable_length_m(self) -> float:
        """The cable length the plans are made with (the vehicle's, until :meth:`set_cable_length`)."""
        return float(self.problem.pv[CABLE_LENGTH_INDEX])

    def set_cable_length(self, length_m: float) -> None:
        """Plan from now on with cable length ``length_m`` (e.g. measured online by the estimator). Only
        the model's parameter vector changes: nothing is rebuilt. Within +-50 % of the
        configured length, else PlannerInputError (a wrong length would misplace the payload)."""
        l_cfg = self.vehicle.cable_length_m
        if not (math.isfinite(length_m) and 0.5 * l_cfg <= length_m <= 1.5 * l_cfg):
            raise PlannerInputError(f"cable length {length_m} m is not within 50 % of the configured "
                                    f"{l_cfg} m")
        self.problem.pv[CABLE_LENGTH_INDEX] = float(length_m)
        if self._scout is not None:
            self._scout.coarse.set_cable_length(length_m)

    def rollout(self, x0: np.ndarray, U: np.ndarray) -> np.ndarray:
        """X (16, N+1): inputs U (3, N) from x0 through the planner's model F (no external force)."""
        return self._assess(x0, np.ascontiguousarray(U, float), None, None).X

    # --- one solve -------------------------------------------------------------------------------
    def solve(self, x0: np.ndarray, goal_enu_m: Vec3, obstacles: Sequence[ObstacleEstimate] = (),
              start_enu_m: Vec3 | None = None, t_budget_s: float | None = None,
              weights: dict[str, float] | None = None,
              disturbance_n: Sequence[float] | np.ndarray | None = None) -> PlanResult:
        """Plan from the measured state x0 (16,) to ``goal_enu_m`` among ``obstacles``.

        ``start_enu_m`` is eq 28's p_start; by default the position at the first solve for this goal.
        ``t_budget_s`` overrides the config's budget; ``weights`` overrides some of its cost weights.
        ``disturbance_n`` is the estimated external force on the quadrotor, ENU [N] (wind, an unmodelled
        payload mass): the model carries it over the horizon, which removes the steady offset it would
        otherwise leave (offset-free MPC). None: the thesis' model, no force.
        """
        t0 = time.perf_counter()
        pr = self.problem
        x0 = _vec(x0, NX, "state x0")
        goal = _vec(goal_enu_m, 3, "goal_enu_m")
        if start_enu_m is not None:
            start = _vec(start_enu_m, 3, "start_enu_m")
        else:
            # np.allclose(self._goal, goal) (default tolerances), without its overhead (both are finite)
            if self._goal is None or self._start is None or \
                    not (np.abs(self._goal - goal) <= 1e-8 + 1e-5 * np.abs(goal)).all():
                self._start = x0[POS].copy()
            start = self._start
        self._goal = goal
        real_goal, own_weights = goal, weights
        if self._scout is not None:
            scouted = self._scouted(x0, goal, start, obstacles, weights, disturbance_n, t0, t_budget_s)
            if scouted is not None:
                return scouted
        refuged = self._refuge_goal(x0, goal, obstacles) if self.config.refuge.enabled else None
        if refuged is not None:  # a person walking at the vehicle comes before any detour round structure
            self._detour = None
            goal, start, ahead_note = refuged
        else:
            self._refuge = None
            ahead_note = self._detour_ahead(x0, goal, obstacles) if self._detour is None else ""
            goal, start = self._nav_goal(x0, goal, start, obstacles)
            if self._detour is None and self.config.swing_up.enabled:
                goal, swing_note = self._swing_up_goal(x0, goal, obstacles)
                ahead_note += swing_note
        if refuged is not None and self.config.refuge.field_scale < 1.0 and self._near_wall(x0):
            weights = self._field_scaled(weights, self.config.refuge.field_scale)  # it held it in the corner
        if self._detour is not None:  # through a chosen gap: the field's basin is what held the plan back
            weights = self._field_scaled(weights, self.config.deadlock.detour_field_scale,
                                         navigation_stage=self.config.deadlock.detour_stage_weight)
        try:
            sp = pr.parameters(x0, goal, start, obstacles, weights, disturbance_n)
        except ValueError as exc:
            raise PlannerInputError(str(exc)) from None
        budget = t_budget_s if t_budget_s is not None else self.config.solver.time_budget_s
        guess = self._guess(x0)
        biased = self._stalled >= self.config.deadlock.cycles and self.config.deadlock.enabled
        detour_note = ""
        if biased:
            if self._detour is not None:  # stalled on the way to a gap: plan afresh for the real goal
                self._detour = None
                goal, start = real_goal, self._start if self._start is not None else start
                sp = pr.parameters(x0, goal, start, obstacles, own_weights, disturbance_n)
            gap, kept = self._gap(x0, goal, obstacles, sp.used)
            detour_note = self._start_detour(x0, real_goal, gap, kept)
            guess = self._stall_guess(x0, gap.side, guess)
            self._stalled = 0
        try:
            raw = self.method.solve(x0, sp.P, guess, budget)
        except RuntimeError as exc:  # a solver plugin error: a failed solve, not a crash of the loop
            raw = RawOutcome(iterate=guess, ok=False, converged=False, out_of_time=False, iterations=0,
                             message=f"{self.method.name} raised: {exc}")
        if biased or ahead_note:
            stall_note = f", stall: sideways guess{detour_note}" if biased else ""
            raw = RawOutcome(iterate=raw.iterate, ok=raw.ok, converged=raw.converged, out_of_time=raw.out_of_time,
                             iterations=raw.iterations, message=f"{raw.message}{ahead_note}{stall_note}")
        self._biased_now = biased  # the deadlock breaker's plan is worse on purpose: not damped (_damp)
        res = self._result(x0, sp, raw, guess, budget, t0)
        if self._symmetric_block(x0, goal, obstacles, sp, res):
            self._stalled = self.config.deadlock.cycles
        else:
            self._stalled = self._stalled + 1 if self._is_stalled(x0, goal, sp, res) else 0
        return res

    # --- deadlock (a symmetric stall in front of an obstacle) --------------------------------------------
    def _is_stalled(self, x0: np.ndarray, goal: np.ndarray, sp: StageParameters, res: PlanResult) -> bool:
        """Slow, far from the goal, with obstacles in the slots, and the fresh plan barely gets closer."""
        dc = self.config.deadlock
        if not (dc.enabled and res.status.fresh and sp.used):
            return False
        d0 = float(np.linalg.norm(x0[POS] - goal))
        dN = float(np.linalg.norm(res.x_traj[-1, POS] - goal))
        return bool(np.linalg.norm(x0[VEL][:2]) < dc.speed_m_s and d0 > dc.goal_distance_m
                    and d0 - dN < dc.progress_m)

    def _symmetric_block(self, x0: np.ndarray, goal: np.ndarray, obstacles: Sequence[ObstacleEstimate],
                         sp: StageParameters, res: PlanResult) -> bool:
        """A stall that is certain before it happens: a used obstacle ahead, its centre (within
        ``deadlock.symmetric_offset_m``) on the horizontal line to the goal, and a fresh plan that stays on
        that line just as closely. The cost has no lateral gradient there (a saddle); waiting for the
        slow-down only loses time."""
        dc = self.config.deadlock
        eps = dc.symmetric_offset_m
        if not (dc.enabled and eps > 0 and res.status.fresh and sp.used):
            return False
        p = x0[POS][:2]
        e = np.asarray(goal, float)[:2] - p
        d0 = float(np.linalg.norm(e))
        if d0 <= dc.goal_distance_m:
            return False
        e = e / d0
        n = np.array([-e[1], e[0]])
        if float(np.max(np.abs((res.x_traj[:, POS][:, :2] - p) @ n))) >= eps:
            return False  # the plan already leaves the line: the symmetry is broken
        for o in obstacles:
            if o.name not in sp.used:
                continue
            c = np.asarray(o.center_enu_m, float)[:2] - p
            if abs(float(n @ c)) < eps and 0.0 < float(e @ c) < d0:
                return True
        return False

    def stall_side(self, x0: np.ndarray, goal: np.ndarray, obstacles: Sequence[ObstacleEstimate],
                   used: Sequence[str]) -> np.ndarray:
        """Unit horizontal direction (2,) of the sideways guess: normal to the line to the goal, towards the
        nearer free gap across the blocking obstacle (:mod:`onboard.planner.stall`); equal gaps: away from
        its centre, then the side with more room to the walls, then left of the goal direction."""
        return self._gap(x0, goal, obstacles, used)[0].side

    def _gap(self, x0: np.ndarray, goal: np.ndarray, obstacles: Sequence[ObstacleEstimate],
             used: Sequence[str]) -> tuple[stall.Gap, list[ObstacleEstimate]]:
        """:func:`onboard.planner.stall.stall_side` on the used obstacles' S_o, and those obstacles (the
        gap's ``blocker`` indexes them)."""
        p = x0[POS]
        ws = self.config.workspace
        lo, hi = np.array(ws.min_enu_m[:2]), np.array(ws.max_enu_m[:2])

        def room(d: np.ndarray) -> float:  # distance from p to the wall along d
            with np.errstate(divide="ignore", invalid="ignore"):
                t = np.where(d > 1e-9, (hi - p[:2]) / d, np.where(d < -1e-9, (lo - p[:2]) / d, np.inf))
            return float(np.min(t))

        kept = [o for o in obstacles if o.name in used]
        centers = [np.asarray(o.center_enu_m, float) for o in kept]
        axes = [self._collision_axes(o) for o in kept]
        gap = stall.stall_side(p, goal, centers, axes, np.array(ws.min_enu_m), np.array(ws.max_enu_m),
                               self.vehicle.quad_radius_m, self.config.deadlock.min_gap_m, room)
        return gap, kept

    def _collision_axes(self, o: ObstacleEstimate) -> np.ndarray:
        """S_o's semi-axes (3,); the vertical one infinite for an obstacle spanning the room's height."""
        ax = ellipsoid_axes_from_cuboid(o.size_m, self.config.obstacles.buffer_for(o.kind))
        if self.problem.blocks_height(float(o.center_enu_m[2]), float(ax[2])):
            ax = np.array([ax[0], ax[1], np.inf])
        return ax

    def _static(self, o: ObstacleEstimate) -> bool:
        return o.kind == "static" and \
            float(np.linalg.norm(o.vel_enu_m_s)) < self.config.deadlock.detour_static_speed_m_s

    def _start_detour(self, x0: np.ndarray, goal: np.ndarray, gap: stall.Gap,
                      kept: Sequence[ObstacleEstimate]) -> str:
        """Begin a detour through ``gap`` when it has a point and its blocker is static structure (kind
        ``static``, standing still): never round a person, who moves on, and near whom the detour's weaker field
        is no place; returns the note for the plan's message."""
        dc = self.config.deadlock
        blocker = kept[gap.blocker] if gap.blocker is not None else None
        if gap.point is None or blocker is None or dc.detour_s <= 0 or not self._static(blocker):
            return ""
        point = gap.point.copy()
        point[2] = float(np.clip(goal[2], point[2] - 0.5, point[2] + 0.5))
        self._detour = (point, x0[POS].copy(), round(dc.detour_s / self.config.dt_s), goal.copy(), blocker.name)
        return f", detour via ({point[0]:.2f}, {point[1]:.2f}, {point[2]:.2f})"

    def _detour_ahead(self, x0: np.ndarray, goal: np.ndarray, obstacles: Sequence[ObstacleEstimate]) -> str:
        """Do not wait for the stall: when the line to the goal enters a static obstacle's S_o within
        ``deadlock.detour_ahead_m`` and the only way past is one side (a gate: the other side has no gap), detour
        through that gap at once, provided its point is closer to the goal than the vehicle is (a detour always
        makes progress) and the last plan does not already veer to the gap's side (by more than
        ``detour_ahead_veer_m`` at its end)."""
        dc = self.config.deadlock
        if not dc.enabled or dc.detour_s <= 0 or dc.detour_ahead_m <= 0 or not obstacles:
            return ""
        p = x0[POS]
        if not any(self._static(o) for o in obstacles):
            return ""
        kept, _ = self.problem.select(p, obstacles)
        static = [o for o in kept if self._static(o)]
        e = np.asarray(goal, float)[:2] - p[:2]
        d0 = float(np.linalg.norm(e))
        if not static or d0 <= dc.goal_distance_m:
            return ""
        reach = min(d0, dc.detour_ahead_m)
        s = np.linspace(0.0, reach, max(2, int(reach / stall.SCAN_STEP_M) + 1))
        seg = np.repeat(p[None, :], s.size, axis=0)
        seg[:, :2] += s[:, None] * (e / d0)[None, :]
        if not any(bool(stall.inside(seg, np.asarray(o.center_enu_m, float), self._collision_axes(o)).any())
                   for o in static):
            return ""
        gap, used = self._gap(x0, goal, obstacles, [o.name for o in kept])
        if gap.point is None or not gap.one_way or \
                float(np.linalg.norm(gap.point[:2] - np.asarray(goal, float)[:2])) >= d0:
            return ""  # open on both sides (a pole): the plan may go round either way, no gate to aim for
        if self._prev is not None and \
                float((self._prev.X[POS.start:POS.start + 2, -1] - p[:2]) @ gap.side) > dc.detour_ahead_veer_m:
            return ""  # the plan already goes round on the gap's side: nothing to correct
        note = self._start_detour(x0, goal, gap, used)
        return note.replace("detour via", "detour ahead via")

    def _nav_goal(self, x0: np.ndarray, goal: np.ndarray, start: np.ndarray,
                  obstacles: Sequence[ObstacleEstimate]) -> tuple[np.ndarray, np.ndarray]:
        """The goal and p_start the cost steers for this cycle: a live detour's gap point (and the position
        where it began), else the goal. A detour ends within ``detour_reach_m`` of its point (horizontally),
        after ``detour_s``, when the goal changes, or when its blocker moves (or is no longer seen)."""
        d = self._detour
        if d is None:
            return goal, start
        point, began, cycles_left, for_goal, blocker = d
        dc = self.config.deadlock
        still = any(o.name == blocker and self._static(o) for o in obstacles)
        if cycles_left <= 0 or float(np.linalg.norm(x0[POS][:2] - point[:2])) < dc.detour_reach_m or \
                not np.array_equal(for_goal, goal) or not still:
            self._detour = None
            return goal, start
        self._detour = (point, began, cycles_left - 1, for_goal, blocker)
        return point, began

    def _swing_up_goal(self, x0: np.ndarray, goal: np.ndarray, obstacles: Sequence[ObstacleEstimate]
                       ) -> tuple[np.ndarray, str]:
        """(target, note): the goal offset sideways to pump the payload's swing while short of structure only a
        swung load clears (:mod:`onboard.planner.swing_up`), else (goal, "")."""
        su = self.config.swing_up
        over = [(o, ax) for o in obstacles if self._static(o) and np.isfinite((ax := self._collision_axes(o))[2])]
        if not over:
            return goal, ""
        p = x0[POS]
        length = self.cable_length_m
        i = swing_up.blocker_over(p, goal, length, [o.center_enu_m for o, _ in over], [a for _, a in over],
                                  su.range_m)
        if i is None:
            return goal, ""
        return swing_up.pump_goal(goal, x0, length, su.offset_m), f", swing-up over {over[i][0].name}"

    def _threats(self, x0: np.ndarray, obstacles: Sequence[ObstacleEstimate]
                 ) -> tuple[list[ObstacleEstimate], list[np.ndarray], list[str]]:
        """(the obstacles a refuge is scored against: people, and structure that nothing passes over or under
        (infinite vertical axis); their horizontal S_o semi-axes; the names of the people walking at the
        vehicle, :func:`onboard.planner.refuge.threats`)."""
        rc = self.config.refuge
        scored, axes = [], []
        for o in obstacles:
            ax = self._collision_axes(o)
            if o.kind != "static" or np.isinf(ax[2]):
                scored.append(o)
                axes.append(ax[:2])
        people = [(o, a) for o, a in zip(scored, axes, strict=True) if o.kind != "static"]
        who = refuge.threats(x0[POS][:2], [o for o, _ in people], [a for _, a in people], self.problem.predict,
                             rc.lookahead_s, rc.threat_m, rc.min_speed_m_s)
        return scored, axes, who

    def _scouted(self, x0: np.ndarray, goal: np.ndarray, start: np.ndarray,
                 obstacles: Sequence[ObstacleEstimate], weights: dict[str, float] | None,
                 disturbance_n: Sequence[float] | np.ndarray | None, t0: float,
                 t_budget_s: float | None) -> PlanResult | None:
        """While a person walks at the vehicle, the scout's plan (:mod:`onboard.planner.scout`) resampled onto
        this planner's stages, which it also warm-starts; None (the fine plan is flown): no threat, or none of
        the scout's starts gave a fresh plan. The search gets the solve's budget (``t_budget_s``, else the
        config's) less the time spent so far."""
        assert self._scout is not None
        pr, sc = self.problem, self.config.scout
        if self._threats(x0, obstacles)[2]:
            self._scout_hold = round(sc.hold_s / pr.dt)
        elif self._scout.active and self._scout_hold > 0:
            self._scout_hold -= 1
        else:
            self._scout.reset()
            return None
        fallback = None if self._prev_U is None else resample_inputs(self._prev_U, pr.dt, sc.horizon, sc.dt_s)
        budget = t_budget_s if t_budget_s is not None else self.config.solver.time_budget_s
        left = None if budget is None else budget - (time.perf_counter() - t0)
        plan = self._scout.search(x0, goal, obstacles, start, weights, disturbance_n, fallback, left)
        cut = f", {self._scout.tried} of {self._scout.offered} starts in the budget" if self._scout.cut else ""
        if self._scout.refreshed:
            cut = f", every guess (refresh_slack){cut}"
        if plan is None or not plan.status.fresh:  # the scout has forgotten its plan: the next search begins afresh
            return None
        try:
            sp = pr.parameters(x0, goal, start, obstacles, weights, disturbance_n)
        except ValueError as exc:
            raise PlannerInputError(str(exc)) from None
        U = np.ascontiguousarray(resample_inputs(np.asarray(plan.u_traj).T, sc.dt_s, pr.N, pr.dt))
        a = self._assess(x0, U, None, sp)
        self._prev, self._prev_U, self._failures = Iterate(X=a.X, U=U, S=a.S), U, 0
        self._refuge, self._detour, self._stalled = None, None, 0
        physical = bool(np.max(a.S[:, 0]) > SLACK_TOL or pr.state_bound_violation(x0) > 1e-9)
        return PlanResult(
            u0=Setpoint.from_array(U[:, 0]), x_traj=_ro(a.X.T), u_traj=_ro(U.T), payload_traj=_ro(a.PL.T),
            slack_traj=_ro(a.S.T), status=PlanStatus.TIME_BUDGET if cut else plan.status, iterations=plan.iterations,
            solve_time_s=time.perf_counter() - t0, max_slack=float(np.max(a.S[:, 1:])), physical_violation=physical,
            consecutive_failures=0, cost=a.J, max_defect=0.0, obstacles_used=sp.used, obstacles_dropped=sp.dropped,
            message=f"scout {sc.horizon} x {sc.dt_s:g} s: {plan.message}{cut}")

    def _refuge_goal(self, x0: np.ndarray, goal: np.ndarray, obstacles: Sequence[ObstacleEstimate]
                     ) -> tuple[np.ndarray, np.ndarray, str] | None:
        """(target, p_start, note) while a refuge from people walking at the vehicle is taken
        (:mod:`onboard.planner.refuge`), else None. Taken when flying for the goal is predicted to keep less
        clearance (counted up to ``enough_m``) than the best refuge by ``switch_gain_m``; left when it keeps
        as much as the refuge held (a band, so the target does not flip between the two every cycle)."""
        rc, ws = self.config.refuge, self.config.workspace
        p = x0[POS][:2]
        scored, axes, who = self._threats(x0, obstacles)
        if not who:
            self._refuge = None
            return None
        lo = np.asarray(ws.min_enu_m[:2], float) + rc.wall_margin_m
        hi = np.asarray(ws.max_enu_m[:2], float) - rc.wall_margin_m
        point, score, _, _ = refuge.best_refuge(p, goal[:2], scored, axes, self.problem.predict, lo, hi,
                                                rc.lookahead_s, rc.grid_m, rc.speed_m_s, rc.enough_m)
        old = self._refuge
        to_goal, kept = (float(v) for v in refuge.path_scores(
            p, np.stack([goal[:2], old[0].point_xy if old is not None else goal[:2]]), scored, axes,
            self.problem.predict, rc.lookahead_s, rc.speed_m_s))
        cap = rc.enough_m
        if old is None and min(to_goal, cap) >= min(score, cap) - rc.switch_gain_m:
            return None  # the way to the goal is as good as any refuge
        if old is not None and min(to_goal, cap) >= min(kept, cap):
            self._refuge = None  # the way to the goal is as good as the refuge again
            return None
        if old is not None and min(score, cap) <= min(kept, cap) + rc.switch_gain_m:
            point, score, began = old[0].point_xy, kept, old[1]
        else:
            began = x0[POS].copy()
        self._refuge = (refuge.Refuge(point, score, who[0]), began)
        target = np.array([point[0], point[1], goal[2]])
        return target, began, f", refuge ({point[0]:.2f}, {point[1]:.2f}) from {who[0]}"

    def _stall_guess(self, x0: np.ndarray, side: np.ndarray, guess: Iterate) -> Iterate:
        """The warm start replaced by a rollout of the guess's inputs plus a sideways tilt (deadlock.tilt_deg
        along ``side``, from :meth:`stall_side`) over the first half of the horizon."""
        pr = self.problem
        tilt = np.linalg.solve(self._tilt_to_accel, side)
        tilt *= np.radians(self.config.deadlock.tilt_deg) / max(float(np.max(np.abs(tilt))), 1e-12)
        U = np.array(guess.U, float)
        U[:2, :max(1, pr.N // 2)] += tilt[:, None]
        U = np.clip(U, pr.u_lb[:, None], pr.u_ub[:, None])
        return Iterate(X=self._assess(x0, U, None, None).X, U=U, S=np.zeros((NS, pr.N + 1)))

    def _guess(self, x0: np.ndarray) -> Iterate:
        N = self.problem.N
        if self._seed is not None:
            g, self._seed = self._seed, None
            X = g.X.copy()
            X[:, 0] = x0
            return Iterate(X=X, U=g.U, S=g.S)
        if self._prev is not None:
            g = self._prev.shifted()
            X = g.X.copy()
            X[:, 0] = x0
            return Iterate(X=X, U=g.U, S=g.S, lam_g=g.lam_g, lam_x=g.lam_x)
        U = np.zeros((NU, N))
        return Iterate(X=self._assess(x0, U, None, None).X, U=U, S=np.zeros((NS, N + 1)))

    def _assess(self, x0: np.ndarray, U: np.ndarray, X_it: np.ndarray | None,
                sp: StageParameters | None) -> _Assessed:
        """The plan made of U: rollout, slack it needs (column 0: the measured state), objective."""
        pr = self.problem
        P = sp.P if sp is not None else self._zeros_P
        out = self._assess_np.raw(x0, U, X_it if X_it is not None else self._zeros_X, P, pr.pv)[0].copy()
        a, b, c = self._assess_split
        N1 = pr.N + 1
        X = out[:a].reshape(N1, NX).T       # column-major (16, N+1)
        S = out[a:b].reshape(N1, NS).T
        PL = out[b:c].reshape(N1, 3).T
        return _Assessed(X, S, float(out[c]), float(out[c + 1]) if X_it is not None else 0.0, PL)

    def _result(self, x0: np.ndarray, sp: StageParameters, raw: RawOutcome, guess: Iterate,
                budget: float | None, t0: float) -> PlanResult:
        pr = self.problem
        status: PlanStatus
        if raw.ok:
            raw, a = self._refine(x0, sp, raw, budget, t0)
            raw, a = self._damp(x0, sp, raw, a)
            U = raw.iterate.U
            elapsed = time.perf_counter() - t0
            over = budget is not None and elapsed > budget
            status = PlanStatus.CONVERGED if raw.converged else PlanStatus.ITERATE
            if raw.out_of_time or over:
                status = PlanStatus.TIME_BUDGET
            if raw.out_of_time and self._prev_U is not None:  # best feasible: iterate or shifted previous
                Up = self._shift_u(self._prev_U)
                ap = self._assess(x0, Up, None, sp)
                if ap.J < a.J:
                    a, U = ap, Up
            self._prev = raw.iterate
            self._failures = 0
        else:
            self._failures += 1
            if self._prev_U is not None:
                U = self._shift_u(self._prev_U)
                status = PlanStatus.FALLBACK
                self._prev = guess
            else:
                U = np.zeros((NU, pr.N))
                status = PlanStatus.NO_PLAN
                self._prev = None
            a = self._assess(x0, U, None, sp)
        self._prev_U = U
        s0 = a.S[:, 0]
        physical = bool(np.max(s0) > SLACK_TOL or pr.state_bound_violation(x0) > 1e-9)
        return PlanResult(
            u0=Setpoint.from_array(U[:, 0]), x_traj=_ro(a.X.T), u_traj=_ro(U.T), payload_traj=_ro(a.PL.T),
            slack_traj=_ro(a.S.T), status=status, iterations=raw.iterations,
            solve_time_s=time.perf_counter() - t0, max_slack=float(np.max(a.S[:, 1:])),
            physical_violation=physical, consecutive_failures=self._failures, cost=a.J,
            max_defect=a.defect, obstacles_used=sp.used, obstacles_dropped=sp.dropped, message=raw.message)

    def _near_wall(self, x0: np.ndarray) -> bool:
        """The quadrotor within ``refuge.field_scale_wall_m`` of a side wall (always if None, the default)."""
        reach = self.config.refuge.field_scale_wall_m
        if reach is None:
            return True
        ws, p = self.config.workspace, x0[POS][:2]
        return bool(min(np.min(p - np.asarray(ws.min_enu_m[:2], float)),
                        np.min(np.asarray(ws.max_enu_m[:2], float) - p)) < reach)

    def _field_scaled(self, weights: dict[str, float] | None, scale: float, **more: float) -> dict[str, float]:
        """The weight overrides with w_pf (theirs, else the config's) times ``scale``, and ``more`` set."""
        w_pf = (weights or {}).get("potential_field", self.config.weights.potential_field)
        return {**(weights or {}), "potential_field": w_pf * scale, **more}

    def _refine(self, x0: np.ndarray, sp: StageParameters, raw: RawOutcome, budget: float | None,
                t0: float) -> tuple[RawOutcome, _Assessed]:
        """``solver.refine_iterations``: while the plan's rollout needs slack (a planning violation, e.g. the
        millimetres one RTI step leaves on an active constraint), take another SQP iteration from it at the
        same state, if the budget allows; keep the better plan (by objective, slack priced in)."""
        a = self._assess(x0, raw.iterate.U, raw.iterate.X, sp)
        iterations, note = raw.iterations, raw.message  # the first solve's note: a refuge or detour taken
        for _ in range(self.config.solver.refine_iterations):
            if float(np.max(a.S[:, 1:])) <= SLACK_TOL:
                break
            left = None if budget is None else budget - (time.perf_counter() - t0)
            if left is not None and left < 0.5 * (time.perf_counter() - t0):
                break
            more = self.method.solve(x0, sp.P, raw.iterate, left)
            if not more.ok:
                break
            iterations += more.iterations
            b = self._assess(x0, more.iterate.U, more.iterate.X, sp)
            if b.J > a.J:
                break
            raw, a = more, b
        if iterations != raw.iterations:
            raw = RawOutcome(iterate=raw.iterate, ok=raw.ok, converged=raw.converged, out_of_time=raw.out_of_time,
                             iterations=iterations, message=f"{note}, refined")
        return raw, a

    def _damp(self, x0: np.ndarray, sp: StageParameters, raw: RawOutcome, a: _Assessed,
               ) -> tuple[RawOutcome, _Assessed]:
        """Globalisation of the real-time iteration (``solver.step_fractions``): a full Gauss-Newton step that
        makes the plan worse than the shifted previous plan (by the objective with the slack priced in, an
        exact-penalty merit function) is shortened along the input change, U_prev + alpha (U - U_prev); the
        first fraction that beats the previous plan is taken, else the best of all. Without it, crowded or
        tightly constrained scenes drove a period-2 oscillation: the step from plan A landed on plan B and
        the step from B back on A, with full-deflection commands every other cycle."""
        fractions = self.config.solver.step_fractions
        if not fractions or self._prev_U is None or self._biased_now:
            return raw, a
        Up = self._shift_u(self._prev_U)
        ap = self._assess(x0, Up, None, sp)
        if a.J <= ap.J:
            return raw, a
        U = raw.iterate.U
        best, best_a, best_f = U, a, 1.0
        for f in fractions:
            Uf = Up + f * (U - Up)
            af = self._assess(x0, Uf, None, sp)
            if af.J < best_a.J:
                best, best_a, best_f = Uf, af, f
            if af.J <= ap.J:
                break
        if ap.J < best_a.J:
            best, best_a, best_f = Up, ap, 0.0
        it = raw.iterate
        iterate = Iterate(X=best_a.X, U=best, S=best_a.S, lam_g=it.lam_g, lam_x=it.lam_x)
        return RawOutcome(iterate=iterate, ok=raw.ok, converged=False, out_of_time=raw.out_of_time,
                          iterations=raw.iterations, message=f"{raw.message}, step x{best_f:g}"), best_a

    @staticmethod
    def _shift_u(U: np.ndarray) -> np.ndarray:
        return np.concatenate([U[:, 1:], U[:, -1:]], axis=1)


def _ro(a: np.ndarray) -> np.ndarray:
    a = np.array(a, float)
    a.setflags(write=False)
    return a
