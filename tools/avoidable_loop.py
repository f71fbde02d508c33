"""Would another solver, flown closed-loop from the true state before a run's miss, have avoided it?::

    .venv/bin/python -m tools.avoidable_loop RUN_DIR [RUN_DIR ...] [--lookback-s 2] [--after-s 1]
        [--solver rti|ipopt] [--starts K] [--choose objective|outcome] [--horizon-s H] [--ipopt-iterations M]
        [--set SECTION.KEY=VALUE ...] [--at-s T]

:mod:`tools.avoidable` asks whether one converged plan from the true state, knowing everything, avoids the first
contact with a mover (or the first workspace exit); this asks what a *receding-horizon* planner would have done
from there: from the true state ``--lookback-s`` before the event (never before the mission start) it plans every
period, flies the plan's first input for one period on the true plant model (mass, cable and drag as flown; no
wind, lag or mocap noise), and judges the flight up to ``--after-s`` after the event as the campaign judges a run
(contact: metric clearance to a mover's recorded cuboid below 0; exit: quadrotor or payload point more than 1 mm
out of the workspace box). The planner knows what the flown one knew: the nominal vehicle model (the run's
``vehicle``), the run's planner overrides, and the movers' true centres and velocities each period (the flown
planner's estimates, noise-free), predicted as it predicts them.

``--at-s T`` replays around mission time T instead (a close approach of a run without contact, e.g. among two
people), and every replay also gives the least distance to a mover's S_o (beta_o 0.2, the thesis' closest
approach, as ``mavp.eval.derive`` scores a run) beside the flown one's. A moving goal (the ground station's ellipse,
``config/ground.yaml``) moves as the onboard process moved it, and a trimmed soak run's point goals change when
they changed in flight, each flown from where its flight began (eq 28's p_start; ``tools.trim_run``'s
``goals_flown``). The movers walk as recorded: walkers who react to
the vehicle (``keep_away_m``) reacted to the flown vehicle, not to the replayed one, so the longer a replay departs
from the flight, the less it says.

``--solver rti`` is the flown planner itself (refuge, scout, deadlock breaker and all; it starts cold, from a hover
guess). ``--solver ipopt`` solves every period to convergence, warm-started from its own shifted plan; ``--starts
K`` (K > 1) adds K - 1 guesses that tilt at the limit in evenly spaced directions and flies the plan of least
objective (eq 26, slack priced in), or with ``--choose outcome`` the one predicted to touch a mover and leave the
room least (the planner's own prediction of the movers; then the objective): either is a choice an onboard solver
could make. With ipopt (and sqp) the refuge, the deadlock breaker and the scout are off (their state does not
survive several starts): the thesis' NMPC, converged. Prints one line per run: the replay's least clearance to a
mover, its largest excursion out of the room, and the solve times. ``--solver sqp`` is ipopt's multi-start replaced
by the flown Gauss-Newton SQP iterated ``--sqp-iterations`` times a start: with ``--horizon-s 3 --set dt_s=0.15``
the scout's search (``planner.scout``) flown on its own coarse stages.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from mavp.eval.derive import closest_approach_m
from onboard.model import load_vehicle, payload_position, step
from onboard.model.layout import NX, POS
from onboard.planner.config import load_planner_config
from onboard.planner.metrics import clearance_m
from onboard.planner.planner import Planner
from onboard.planner.scout import tilt_inputs
from onboard.planner.types import ObstacleEstimate, PlanResult
from tools.avoidable import (
    EXIT_TOL_M,
    Run,
    first_event,
    judge,
    load_run,
    mover_estimates,
    true_state,
)


@dataclass(frozen=True)
class Replay:
    """One closed-loop replay's outcome."""

    least_clearance_m: float     # to any mover's cuboid, over the judged window (< 0: contact)
    least_so_m: float            # of the quadrotor or payload point to any mover's S_o (beta_o 0.2; mavp.eval.derive)
    worst_exit_m: float          # largest excursion of the quadrotor or payload point out of the room
    first_contact_s: float | None
    first_exit_s: float | None
    solve_median_s: float
    periods: int

    @property
    def avoided(self) -> bool:
        return self.least_clearance_m >= 0.0 and self.worst_exit_m <= EXIT_TOL_M


def _dotted(sets: list[str]) -> dict[str, object]:
    """``["refuge.switch_gain_m=0.3", ...]`` as nested planner-config changes (values parsed as YAML)."""
    out: dict[str, object] = {}
    for item in sets:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise SystemExit(f"--set {item!r}: expected SECTION.KEY=VALUE or KEY=VALUE")
        *path, leaf = key.split(".")
        node = out
        for part in path:
            node = node.setdefault(part, {})  # type: ignore[assignment]
        node[leaf] = yaml.safe_load(value)
    return out


def flight_planner(run: Run, run_dir: Path, solver: str, horizon_s: float | None,
                   ipopt_iterations: int | None = None, sets: Sequence[str] = (), sqp_iterations: int = 10) -> Planner:
    """The flown planner's config (the run's overrides, then ``sets``) on the nominal model, with ``solver`` and
    ``horizon_s``."""
    cfg = load_planner_config().replace(**run.planner_overrides)
    try:
        cfg = cfg.replace(**_dotted(list(sets)))
    except ValueError as exc:  # pydantic's ValidationError: a misspelt key, a bad value
        raise SystemExit(f"--set: {exc}") from None
    changes: dict[str, object] = {"obstacles": {"slots": max(cfg.obstacles.slots, len(run.sizes))}}
    if horizon_s is not None:
        changes["horizon"] = max(2, round(horizon_s / cfg.dt_s))
    if solver == "ipopt":
        iters = ipopt_iterations or cfg.solver.ipopt_max_iterations
        changes.update(refuge={"enabled": False}, deadlock={"enabled": False}, scout={"enabled": False},
                       solver={"method": "ipopt", "ipopt_max_iterations": iters})
    elif solver == "sqp":
        changes.update(refuge={"enabled": False}, deadlock={"enabled": False}, scout={"enabled": False},
                       solver={"method": "rti", "max_iterations": sqp_iterations})
    onboard = yaml.safe_load((run_dir / "config" / "onboard.yaml").read_text())
    return Planner(cfg.replace(**changes), load_vehicle(onboard.get("vehicle", "bebop2")), progress=False)


def tilt_guesses(planner: Planner, x0: np.ndarray, k: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """:func:`onboard.planner.scout.tilt_inputs` (k directions) and their rollouts from x0 on the planner's own model:
    (X (N+1, 16), U (N, 3)) each."""
    return [(planner.rollout(x0, U).T, U.T) for U in tilt_inputs(planner, k)]


def _shifted(plan: PlanResult) -> tuple[np.ndarray, np.ndarray]:
    X, U = np.asarray(plan.x_traj), np.asarray(plan.u_traj)
    return np.vstack([X[1:], X[-1:]]), np.vstack([U[1:], U[-1:]])


def _movers_at(run: Run, t: float) -> list[ObstacleEstimate]:
    i = max(1, min(int(np.searchsorted(run.t, t)), len(run.t) - 2))
    return mover_estimates(run, i)


def predicted_miss_m(planner: Planner, plan: PlanResult, obs: list[ObstacleEstimate],
                     workspace: tuple[np.ndarray, np.ndarray]) -> float:
    """How far the plan is predicted to touch a mover (metric, the planner's own prediction of each) plus how far
    its quadrotor or payload point leaves the room, over its horizon [m]; 0: a clean plan."""
    pr = planner.problem
    t = np.arange(pr.N + 1) * pr.dt
    X, PL = np.asarray(plan.x_traj), np.asarray(plan.payload_traj)
    depth = 0.0
    for ob in obs:
        C = pr.predict(ob, t)
        for k in range(pr.N + 1):
            c = min(clearance_m(X[k, POS], PL[k], C[:, k], ob.size_m, planner.vehicle.quad_radius_m,
                                planner.vehicle.payload_radius_m).values())
            depth = max(depth, -c)
    lo, hi = workspace
    out = max(0.0, float(np.max(np.c_[lo - X[:, POS], X[:, POS] - hi, lo - PL, PL - hi])))
    return depth + out


def so_distance_m(run: Run, t: float, x: np.ndarray) -> float:
    """The least metric distance of state x's quadrotor or payload point to a mover's S_o at time t (the thesis'
    closest approach, as ``mavp.eval.derive`` scores a run; negative inside)."""
    centres = {name: np.array([[np.interp(t, run.t, c[:, d]) for d in range(3)]]) for name, c in run.movers.items()}
    return float(closest_approach_m(x[POS][None], payload_position(x, run.vehicle)[None], centres, run.sizes)[0])


def replay(run: Run, run_dir: Path, planner: Planner, solver: str, starts: int, t_from: float, t_to: float,
           substeps: int = 4, choose: str = "objective", progress: bool = False) -> Replay:
    """Fly ``planner`` closed-loop on the true plant from the true state at ``t_from`` to ``t_to``. A moving goal
    (``Run.orbit``) moves as the onboard process moved it, and the planner keeps its own eq 28 start as there."""
    i0 = max(1, min(int(np.searchsorted(run.t, t_from)), len(run.t) - 2))
    x, t = true_state(run, i0), float(run.t[i0])
    dt = planner.config.dt_s
    least, least_so, worst = math.inf, math.inf, 0.0
    first_contact: float | None = None
    first_exit: float | None = None
    warm: tuple[np.ndarray, np.ndarray] | None = None
    times: list[float] = []
    periods = 0
    t_end = min(t_to, float(run.t[-1]))
    while t + dt <= t_end + 1e-9:
        obs = _movers_at(run, t)
        goal, start = run.goal_at(t), run.start_at(t)
        t0 = time.perf_counter()
        if solver == "rti":
            plan = planner.solve(x, goal, obs, start_enu_m=start)
        else:
            seeds: list[tuple[np.ndarray, np.ndarray] | None] = [warm]  # None at first: the hover guess
            seeds += tilt_guesses(planner, x, starts - 1)
            best: PlanResult | None = None
            best_key = (math.inf, math.inf)
            for seed in seeds:
                planner.reset()
                if seed is not None:
                    planner.seed_trajectory(*seed)
                p = planner.solve(x, goal, obs, start_enu_m=start)
                key = (predicted_miss_m(planner, p, obs, run.workspace) if choose == "outcome" else 0.0, p.cost)
                if best is None or key < best_key:
                    best, best_key = p, key
            assert best is not None
            plan = best
            warm = _shifted(plan)
        times.append(time.perf_counter() - t0)
        u = np.asarray(plan.u_traj)[0]
        for _ in range(substeps):
            x = step(x, u, dt / substeps, "rk4", run.vehicle)
            t += dt / substeps
            cl, out = judge(run, t, x)
            least, worst = min(least, cl), max(worst, out)
            least_so = min(least_so, so_distance_m(run, t, x))
            if cl < 0 and first_contact is None:
                first_contact = t
            if out > EXIT_TOL_M and first_exit is None:
                first_exit = t
        periods += 1
        if progress and periods % 10 == 0:
            print(f"  {run_dir.name}: {periods} periods, t = {t - run.mission_start_s:.2f} s, least clearance "
                  f"{least * 100:+.1f} cm, {max(0.0, worst) * 100:.1f} cm out", file=sys.stderr, flush=True)
        if not np.all(np.isfinite(x)) or x.shape != (NX,):
            raise RuntimeError(f"{run_dir}: the replay diverged at t = {t:.2f} s")
    return Replay(least, least_so, worst, first_contact, first_exit, float(np.median(times)) if times else math.nan,
                  periods)


def flown_so_m(run: Run, t_from: float, t_to: float) -> float:
    """The recorded flight's least distance to a mover's S_o over [t_from, t_to] (as :func:`so_distance_m`)."""
    k = (run.t >= t_from) & (run.t <= t_to)
    if not k.any():
        return math.inf
    return float(closest_approach_m(run.pq[k], run.pl[k], {n: c[k] for n, c in run.movers.items()}, run.sizes).min())


def replay_run(run_dir: Path, lookback_s: float, after_s: float, solver: str, starts: int,
               horizon_s: float | None, choose: str = "objective", ipopt_iterations: int | None = None,
               progress: bool = False, sets: list[str] | None = None, sqp_iterations: int = 10,
               at_s: float | None = None) -> str:
    """One run's replay around its first contact or exit, or around ``at_s`` (mission time) if given."""
    metrics = json.loads((run_dir / "metrics.json").read_text())
    run = load_run(run_dir)
    if at_s is not None:
        t_ev = run.mission_start_s + at_s
        if not run.t[0] < t_ev <= run.t[-1]:
            raise SystemExit(f"{run_dir}: --at-s {at_s} is outside the recorded flight "
                             f"({run.t[0] - run.mission_start_s:.2f} to {run.t[-1] - run.mission_start_s:.2f} s)")
        ev: tuple[float, str] | None = (t_ev, "the moment asked for")
    else:
        ev = first_event(run, metrics)
    if ev is None:
        return f"{run_dir}: no contact with a mover and no workspace exit in the mission"
    t_e, what = ev
    planner = flight_planner(run, run_dir, solver, horizon_s, ipopt_iterations, sets or [], sqp_iterations)
    t_from = max(run.mission_start_s, t_e - lookback_s)
    r = replay(run, run_dir, planner, solver, starts, t_from, t_e + after_s, choose=choose, progress=progress)
    m0 = run.mission_start_s

    def at(t: float | None) -> str:
        return "-" if t is None else f"{t - m0:.2f} s"
    return (f"{run_dir}: {what} at {t_e - m0:.2f} s; replay {solver} x{starts} by {choose} "
            f"N = {planner.problem.N} from {t_from - m0:.2f} s: {'AVOIDED' if r.avoided else 'missed'} "
            f"(least clearance {r.least_clearance_m * 100:+.1f} cm, first contact {at(r.first_contact_s)}; "
            f"{max(0.0, r.worst_exit_m) * 100:.1f} cm out, first exit {at(r.first_exit_s)}; "
            f"least distance to S_o {r.least_so_m * 100:+.1f} cm, flown "
            f"{flown_so_m(run, t_from, t_e + after_s) * 100:+.1f} cm; "
            f"{r.periods} periods, solve median {r.solve_median_s * 1e3:.0f} ms)")


def main() -> None:
    cli = argparse.ArgumentParser(prog="python -m tools.avoidable_loop", description=__doc__.split("::")[0])
    cli.add_argument("runs", nargs="+", type=Path, help="run directories of mavp eval / mavp sim")
    cli.add_argument("--lookback-s", type=float, default=2.0)
    cli.add_argument("--after-s", type=float, default=1.0, help="judge the replay this long after the event")
    cli.add_argument("--solver", choices=("rti", "sqp", "ipopt"), default="ipopt",
                     help="rti: the flown planner; sqp: its Gauss-Newton SQP iterated (--sqp-iterations) with the "
                          "refuge, the deadlock breaker and the scout off, as ipopt")
    cli.add_argument("--sqp-iterations", type=int, default=10, help="sqp: SQP iterations a solve")
    cli.add_argument("--starts", type=int, default=1, help="ipopt: the warm start plus K - 1 tilt guesses")
    cli.add_argument("--horizon-s", type=float, default=None, help="default: the run's planner horizon")
    cli.add_argument("--choose", choices=("objective", "outcome"), default="objective",
                     help="ipopt: fly the start of least objective, or of least predicted contact depth plus "
                          "exit (the planner's own predictions of the movers; then the objective)")
    cli.add_argument("--ipopt-iterations", type=int, default=None, help="ipopt: at most this many iterations a "
                     "solve (default: the config's solver.ipopt_max_iterations)")
    cli.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                     help="a planner-config change on top of the run's, e.g. refuge.switch_gain_m=0.3 (repeatable)")
    cli.add_argument("--progress", action="store_true", help="a line on stderr every 10 periods")
    cli.add_argument("--at-s", type=float, default=None, help="replay around this moment (mission time [s]) instead "
                     "of the first contact or exit, e.g. a close approach of a run that had neither")
    a = cli.parse_args()
    if a.starts < 1:
        cli.error("--starts must be >= 1")
    for d in a.runs:
        print(replay_run(d, a.lookback_s, a.after_s, a.solver, a.starts, a.horizon_s, a.choose, a.ipopt_iterations,
                         a.progress, a.sets, a.sqp_iterations, a.at_s), flush=True)


if __name__ == "__main__":
    main()
