"""Was a flown run's first contact with a mover (or its first workspace exit) avoidable? An oracle::

    .venv/bin/python -m tools.avoidable RUN_DIR [RUN_DIR ...] [--lookback-s 1 2] [--horizon-s 3]

For each look-back L it takes the simulator's true state L seconds before the event (``truth.json``; never before
the mission start) and solves, to convergence (IPOPT, the planner's reference method), one plan of ``--horizon-s``
seconds for the run's goal with everything known: the true plant's payload mass and cable length
(``config/bridge.yaml``'s fidelity), every mover in a slot whatever its distance, and their true motion (constant
velocity reflected at the walls, as the campaign's movers walk; the planner's own prediction, checked below). It
tries the hover guess and guesses that tilt at the limit in eight directions. Each plan is flown open-loop on the
true plant model against the movers' recorded centres and judged as the campaign judges a run: contact (metric
clearance of quadrotor, payload or cable to a true cuboid below 0) or exit (quadrotor or payload point more than
1 mm out of the workspace box); the plan that touches and leaves the room least is kept (then: the one that needs
the least slack). *Avoidable from L* means it has neither over its horizon (what would come after is not judged).
Not modelled: wind, actuation lag and mocap noise (the mismatched plant's other effects), so an avoidable verdict on
a mismatched run is one for its nominal counterpart with the true mass and cable. A local solver can miss a way
out, so *not found* is not a proof that none exists. Prints one line per look-back and the prediction's largest
error.
"""

from __future__ import annotations

import argparse
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from groundstation.config import GroundConfig
from groundstation.goals import EllipseProgram, make_program
from mavp.wire import GoalOrbit
from onboard.model import load_vehicle, payload_position, step
from onboard.model.kinematics import swing_from_positions
from onboard.model.layout import NX, POS, SWING, SWING_RATE, VEL, XC
from onboard.model.params import VehicleParams
from onboard.planner.config import load_planner_config
from onboard.planner.metrics import clearance_m
from onboard.planner.planner import Planner
from onboard.planner.scout import tilt_inputs
from onboard.planner.types import ObstacleEstimate
from sim_bridge.fidelity import FidelityConfig

EXIT_TOL_M = 1e-3       # as mavp.eval.derive's workspace exits
GUESS_DIRECTIONS = 8


@dataclass(frozen=True)
class Run:
    """What the oracle needs from a run directory."""

    t: np.ndarray                    # (n,) truth sample times [s]
    pq: np.ndarray                   # (n, 3) quadrotor position
    vq: np.ndarray                   # (n, 3) quadrotor velocity
    pl: np.ndarray                   # (n, 3) payload position
    u: np.ndarray                    # (n, 3) executed commands
    movers: dict[str, np.ndarray]    # name -> (n, 3) true centres
    sizes: dict[str, np.ndarray]     # name -> (3,) cuboid size
    goal: np.ndarray
    start: np.ndarray                # eq 28's p_start: where the mission began
    mission_start_s: float
    workspace: tuple[np.ndarray, np.ndarray]
    vehicle: VehicleParams           # the true plant's (mass, cable and drag scaled as flown)
    planner_overrides: dict[str, Any]
    orbit: GoalOrbit | None = None   # a moving goal (the ground's ellipse program)
    orbit_t0_s: float = 0.0          # when it began moving: the first cycle after the mission start
    # point goals that changed in flight (``mavp soak``; metrics' ``goals_flown``, written by tools.trim_run):
    # (t_s, goal, where the flight for it began) from the onboard log, the last before the kept samples first
    goals_flown: tuple[tuple[float, np.ndarray, np.ndarray], ...] = ()

    def _flown(self, t: float) -> tuple[float, np.ndarray, np.ndarray] | None:
        now = [g for g in self.goals_flown if g[0] <= t + 1e-9]
        return now[-1] if now else None

    def goal_at(self, t: float) -> np.ndarray:
        """The goal the onboard process flew for at simulated time t: the orbit's point ``t - orbit_t0_s`` after
        it began moving (``onboard.loop``'s ``_move_goal``; it waits at its start before), else the one of
        ``goals_flown`` in force, else ``goal``."""
        if self.orbit is None:
            flown = self._flown(t)
            return self.goal if flown is None else flown[1]
        return np.asarray(self.orbit.position(max(0.0, t - self.orbit_t0_s)), float)

    def start_at(self, t: float) -> np.ndarray | None:
        """Eq 28's p_start the flown planner used at time t: where the flight for the goal in force began
        (``goals_flown``), else ``start``; None for a moving goal (the planner keeps its own)."""
        if self.orbit is not None:
            return None
        flown = self._flown(t)
        return self.start if flown is None else flown[2]


def load_run(run_dir: Path) -> Run:
    metrics = json.loads((run_dir / "metrics.json").read_text())
    traj = json.loads((run_dir / "truth.json").read_text())["trajectory"]
    bridge = yaml.safe_load((run_dir / "config" / "bridge.yaml").read_text())
    onboard = yaml.safe_load((run_dir / "config" / "onboard.yaml").read_text())
    world = bridge["world"]
    sizes = {o["name"]: np.asarray(o["size_m"], float) for o in world["obstacles"]
             if o.get("kind", "static") != "static"}
    keep = [r for r in traj if all(n in (r.get("obstacles") or {}) for n in sizes)]
    nominal = load_vehicle(bridge.get("vehicle") or onboard.get("vehicle", "bebop2"))
    vehicle = FidelityConfig.model_validate(bridge.get("fidelity") or {}).true_vehicle(nominal)  # the plant's
    ws = world["workspace"]
    t0 = metrics.get("mission_start_s")
    if t0 is None:
        t0 = metrics.get("bridge_mission_start_s")
    if t0 is None:
        raise SystemExit(f"{run_dir}: no mission start in metrics.json")
    i0 = int(np.searchsorted([r["t_s"] for r in keep], t0))
    orbit = None
    ground = run_dir / "config" / "ground.yaml"
    if ground.is_file():   # absent in trimmed test data (tools.trim_run keeps bridge and onboard)
        program = make_program(GroundConfig.model_validate(yaml.safe_load(ground.read_text()) or {}).goal)
        orbit = program.orbit if isinstance(program, EllipseProgram) else None
    return Run(
        t=np.array([r["t_s"] for r in keep]), pq=np.array([r["pos_enu_m"] for r in keep]),
        vq=np.array([r["vel_enu_m_s"] for r in keep]), pl=np.array([r["payload_pos_enu_m"] for r in keep]),
        u=np.array([r["u"] for r in keep]),
        movers={n: np.array([r["obstacles"][n] for r in keep]) for n in sizes}, sizes=sizes,
        goal=np.asarray(metrics["goal_enu_m"], float), start=np.asarray(keep[i0]["pos_enu_m"], float),
        mission_start_s=float(t0), workspace=(np.asarray(ws["min_m"], float), np.asarray(ws["max_m"], float)),
        vehicle=vehicle, planner_overrides=onboard.get("planner_overrides") or {}, orbit=orbit,
        orbit_t0_s=float(t0) + load_planner_config().replace(**(onboard.get("planner_overrides") or {})).dt_s,
        goals_flown=tuple((float(t), np.asarray(g, float), np.asarray(s, float))
                          for t, g, s in metrics.get("goals_flown") or ()))


def first_event(run: Run, metrics: dict[str, Any]) -> tuple[float, str] | None:
    """The first contact with a mover, else the first workspace exit, within the mission; None: neither."""
    contacts = [e for e in metrics.get("collision_events") or []
                if e.get("obstacle") in run.sizes and e["t_s"] >= run.mission_start_s]
    if contacts:
        e = min(contacts, key=lambda e: e["t_s"])
        return float(e["t_s"]), f"{e['body']} touched {e['obstacle']}"
    lo, hi = run.workspace
    out = np.zeros(len(run.t), bool)
    for p in (run.pq, run.pl):
        out |= np.any(p < lo - EXIT_TOL_M, axis=1) | np.any(p > hi + EXIT_TOL_M, axis=1)
    end = metrics.get("mission_end_s")
    out &= (run.t >= run.mission_start_s) & (run.t <= (np.inf if end is None else end))
    if out.any():
        return float(run.t[np.argmax(out)]), "left the workspace"
    return None


def true_state(run: Run, i: int) -> np.ndarray:
    """The model state (16,) at truth sample i: position, velocity, swing and its rate from the recorded
    bodies (the rate by central difference), the input model's states from the recorded commands of the 2 s
    before (run through the one model from rest)."""
    x = np.zeros(NX)
    x[POS], x[VEL] = run.pq[i], run.vq[i]
    th, ph, _ = swing_from_positions(run.pq[i - 1:i + 2], run.pl[i - 1:i + 2])
    x[SWING] = [th[1], ph[1]]
    dt2 = float(run.t[i + 1] - run.t[i - 1])
    x[SWING_RATE] = [(th[2] - th[0]) / dt2, (ph[2] - ph[0]) / dt2]
    j = int(np.searchsorted(run.t, run.t[i] - 2.0))
    xc = np.zeros(NX)
    xc[POS] = run.pq[j]
    for k in range(j, i):
        xc = step(xc, run.u[k], float(run.t[k + 1] - run.t[k]), "rk4", run.vehicle)
    x[XC] = xc[XC]
    return x


def mover_estimates(run: Run, i: int) -> list[ObstacleEstimate]:
    """Each mover's true centre and velocity at sample i (velocity by the one-sided difference that does not
    straddle a reflection: the longer of the two, as a step that turns back at a wall is shortened)."""
    out = []
    for name, c in run.movers.items():
        back = (c[i] - c[i - 1]) / (run.t[i] - run.t[i - 1])
        fwd = (c[i + 1] - c[i]) / (run.t[i + 1] - run.t[i])
        v = back if np.linalg.norm(back) >= np.linalg.norm(fwd) else fwd
        out.append(ObstacleEstimate(name, c[i].copy(), v, run.sizes[name]))
    return out


def _planner(run: Run, horizon_s: float) -> Planner:
    base = load_planner_config().replace(**run.planner_overrides)
    n = max(2, round(horizon_s / base.dt_s))
    cfg = base.replace(horizon=n, refuge={"enabled": False}, deadlock={"enabled": False}, scout={"enabled": False},
                       obstacles={"slots": max(1, len(run.sizes)), "detection_range_m": 100.0},
                       solver={"method": "ipopt"})
    return Planner(cfg, run.vehicle, progress=False)


def _guesses(planner: Planner) -> list[np.ndarray | None]:
    """None (the planner's own hover guess) and input sequences tilting at the limit, eight directions."""
    return [None, *tilt_inputs(planner, GUESS_DIRECTIONS)]


def judge(run: Run, t: float, x: np.ndarray) -> tuple[float, float]:
    """(least metric clearance of state x to the movers' recorded cuboids at time t, how far its quadrotor or
    payload point is out of the workspace box; <= 0: inside)."""
    lo, hi = run.workspace
    pq, pl = x[POS], payload_position(x, run.vehicle)
    least = math.inf
    for name, c in run.movers.items():
        ci = np.array([np.interp(t, run.t, c[:, d]) for d in range(3)])
        least = min(least, min(clearance_m(pq, pl, ci, run.sizes[name], run.vehicle.quad_radius_m,
                                           run.vehicle.payload_radius_m).values()))
    return least, float(np.max(np.r_[lo - pq, pq - hi, lo - pl, pl - hi]))


def fly_open_loop(run: Run, i: int, x0: np.ndarray, U: np.ndarray, dt: float, substeps: int = 4
                  ) -> tuple[float, float]:
    """(least metric clearance to the movers' recorded cuboids, largest workspace excursion) of U from x0."""
    x, worst, out = x0.copy(), math.inf, 0.0
    for k in range(U.shape[1]):
        for _ in range(substeps):
            x = step(x, U[:, k], dt / substeps, "rk4", run.vehicle)
        t = run.t[i] + (k + 1) * dt
        if t > run.t[-1]:
            break
        clear, excursion = judge(run, t, x)
        worst, out = min(worst, clear), max(out, excursion)
    return worst, out


def prediction_error_m(planner: Planner, run: Run, i: int, obstacles: list[ObstacleEstimate]) -> float:
    """The largest distance between the prediction of each mover over the horizon and its recorded centre."""
    pr = planner.problem
    t = np.arange(pr.N + 1) * pr.dt
    err = 0.0
    for ob in obstacles:
        pred = pr.predict(ob, t)
        c = run.movers[ob.name]
        tt = np.minimum(run.t[i] + t, run.t[-1])
        rec = np.array([np.interp(tt, run.t, c[:, d]) for d in range(3)])
        err = max(err, float(np.max(np.linalg.norm(pred - rec, axis=0))))
    return err


def oracle(run_dir: Path, lookbacks_s: list[float], horizon_s: float) -> list[str]:
    metrics = json.loads((run_dir / "metrics.json").read_text())
    run = load_run(run_dir)
    ev = first_event(run, metrics)
    if ev is None:
        return [f"{run_dir}: no contact with a mover and no workspace exit in the mission"]
    t_e, what = ev
    lines = [f"{run_dir}: {what} at {t_e - run.mission_start_s:.2f} s into the mission"]
    planner = _planner(run, horizon_s)
    done: set[int] = set()
    for lb in sorted(lookbacks_s):
        t_s = max(run.mission_start_s, t_e - lb)
        i = max(1, min(int(np.searchsorted(run.t, t_s)), len(run.t) - 2))
        if i in done:       # clipped to the mission start, as an earlier look-back was
            continue
        done.add(i)
        x0, obs = true_state(run, i), mover_estimates(run, i)
        best: tuple[tuple[float, float], float, float, float, str] | None = None
        for U in _guesses(planner):
            planner.reset()
            if U is not None:
                planner.seed_trajectory(planner.rollout(x0, U).T, U.T)
            plan = planner.solve(x0, run.goal, obs, start_enu_m=run.start)
            clear, out = fly_open_loop(run, i, x0, np.asarray(plan.u_traj).T, planner.config.dt_s)
            key = (max(0.0, -clear) + max(0.0, out - EXIT_TOL_M), plan.max_slack)  # contact or exit first
            if best is None or key < best[0]:
                best = (key, plan.max_slack, clear, out, plan.status.name.lower())
        assert best is not None
        _, slack, clear, out, status = best
        ok = clear >= 0.0 and out <= EXIT_TOL_M
        lines.append(f"  from {lb:.1f} s before ({run.t[i] - run.mission_start_s:.2f} s into the mission): "
                     f"{'avoidable' if ok else 'no way found'} (plan: least clearance {clear * 100:+.1f} cm, "
                     f"{max(0.0, out) * 100:.1f} cm out of the room, slack {slack:.3f}, {status}; prediction "
                     f"error {prediction_error_m(planner, run, i, obs) * 100:.1f} cm)")
    return lines


def main() -> None:
    cli = argparse.ArgumentParser(prog="python -m tools.avoidable", description=__doc__.split("::")[0])
    cli.add_argument("runs", nargs="+", type=Path, help="run directories of mavp eval / mavp sim")
    cli.add_argument("--lookback-s", type=float, nargs="+", default=[1.0, 2.0])
    cli.add_argument("--horizon-s", type=float, default=3.0)
    a = cli.parse_args()
    for d in a.runs:
        for line in oracle(d, a.lookback_s, a.horizon_s):
            print(line, flush=True)


if __name__ == "__main__":
    main()
