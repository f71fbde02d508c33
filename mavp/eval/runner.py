"""Run a campaign's runs: a small process pool of :class:`mavp.sim.run.SimRun` (lock-step), resumable.

Each run is exactly ``mavp sim`` (ground, bridge and onboard as separate processes on loopback) with the
run's scenario and seed, writing ``metrics.json`` and its logs into its own directory; the worker then
derives ``eval.json`` (:mod:`mavp.eval.derive`) from ``truth.json``. A run is *done* when its
``metrics.json`` parses with every key :data:`REQUIRED_KEYS`, its outcome is not "aborted" (a process of the
run failed: flown again on resume) and its ``eval.json`` exists; a directory of a run that is not done
(interrupted, aborted) is cleared and the run flown again. A run aborted because a process could not bind
its loopback port (another process took it between choice and bind: two campaigns at once) is flown again
at once on fresh ports, up to :data:`START_ATTEMPTS` times. With 2 cores, ``jobs = 2`` keeps
both busy (each run's three processes take turns under lock-step).
"""

from __future__ import annotations

import json
import multiprocessing as mp
import shutil
import time
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from pathlib import Path
from typing import Any

from mavp.eval.campaign import RunSpec
from mavp.eval.derive import derive
from mavp.sim.termination import exit_on_sigterm

REQUIRED_KEYS = ("scenario", "seed", "outcome", "reached_goal", "time_to_goal_s", "collisions",
                 "workspace_breaches", "min_clearance_m", "planner", "loop")


START_ATTEMPTS = 3  # a run whose process could not bind its loopback port is flown again, this often at most


def _port_race(metrics: dict[str, Any]) -> bool:
    outcome = str(metrics.get("outcome", ""))
    return outcome.startswith("aborted") and "Address already in use" in outcome


def run_done(run_dir: Path) -> bool:
    """metrics.json complete (parses, every required key) and eval.json written."""
    try:
        m = json.loads((run_dir / "metrics.json").read_text())
        json.loads((run_dir / "eval.json").read_text())
    except (OSError, ValueError):
        return False
    return isinstance(m, dict) and all(k in m for k in REQUIRED_KEYS) \
        and not str(m.get("outcome", "")).startswith("aborted")


def derive_run(run_dir: Path, pass_plane_x: float | None = None) -> dict[str, Any]:
    """(Re)compute eval.json of a finished run from its truth.json and metrics.json."""
    metrics = json.loads((run_dir / "metrics.json").read_text())
    truth_path = run_dir / "truth.json"
    truth = json.loads(truth_path.read_text()) if truth_path.exists() else {}
    spec = json.loads((run_dir / "run.json").read_text()) if (run_dir / "run.json").exists() else {}
    sc = spec.get("scenario", {})
    obstacles = (metrics.get("resolved") or {}).get("obstacles") or sc.get("obstacles") or []
    ws = sc.get("workspace") or {"min_m": (-3.0, -1.5, 0.0), "max_m": (3.0, 1.5, 2.6)}
    ev = derive(truth, metrics, obstacles, (ws["min_m"], ws["max_m"]), pass_plane_x)
    ev["series_loop"] = loop_series(run_dir / "onboard.mcap", metrics.get("mission_start_s"))
    (run_dir / "eval.json").write_text(json.dumps(ev, allow_nan=False, default=_none))
    return ev


def loop_series(log: Path, t0: float | None) -> dict[str, list[float | None]] | None:
    """Loop time and NMPC solve time of every cycle after ``t0`` (the onboard log's /onboard/cycle)."""
    if not log.exists() or t0 is None:
        return None
    from mavp.flightlog import read_records

    t, loop, solve = [], [], []
    for rec in read_records(log, topics={"/onboard/cycle"}):
        d = rec.data or {}
        if d.get("t_s") is None or d["t_s"] < t0 or d.get("loop_ms") is None:
            continue
        t.append(round(float(d["t_s"]) - t0, 3))
        loop.append(round(float(d["loop_ms"]), 3))
        plan = d.get("plan")
        solve.append(round(float(plan["solve_ms"]), 3) if plan else None)
    return {"t_s": t, "loop_ms": loop, "solve_ms": solve}  # type: ignore[dict-item]


def _none(o: Any) -> Any:
    return None


def execute(spec: RunSpec, out_dir: Path, pass_plane_x: float | None = None,
            keep_logs: bool = True) -> dict[str, Any]:
    """Fly one run (in this process' children) and derive its eval.json; returns a short summary."""
    from mavp.sim.run import SimRun

    run_dir = out_dir / spec.rel_dir
    t0 = time.monotonic()
    for _ in range(START_ATTEMPTS):
        # a clean directory each attempt: a port race (another process took the loopback port between
        # choosing and binding it) is not a result of the run, so it is flown again on fresh ports
        if run_dir.exists():
            shutil.rmtree(run_dir)
        run_dir.mkdir(parents=True)
        (run_dir / "run.json").write_text(json.dumps({
            "case": spec.case, "case_values": spec.case_values, "variant": spec.variant, "seed": spec.seed,
            "scenario": spec.scenario.model_dump(mode="json")}, indent=1))
        metrics = SimRun(spec.scenario, run_dir, spec.seed, lockstep=True, quiet=True).run()
        if not _port_race(metrics):
            break
    ev = derive_run(run_dir, pass_plane_x)
    if not keep_logs:
        for name in ("ground.mcap", "onboard.mcap"):
            (run_dir / name).unlink(missing_ok=True)
    return {"key": spec.key, "outcome": metrics.get("outcome"), "wall_s": time.monotonic() - t0,
            "collisions": metrics.get("collisions"), "time_to_goal_s": metrics.get("time_to_goal_s"),
            "swing_max_deg": ev.get("swing_max_deg")}


def run_all(specs: list[RunSpec], out_dir: Path, jobs: int = 2, pass_plane_x: float | None = None,
            progress: bool = True, on_done: Callable[[dict[str, Any]], None] | None = None) -> dict[str, Any]:
    """Fly every run not done yet, ``jobs`` at a time; returns counts and the wall time."""
    todo = [s for s in specs if not run_done(out_dir / s.rel_dir)]
    skipped = len(specs) - len(todo)
    t0 = time.monotonic()
    failed: list[str] = []
    if not todo:
        return {"runs": len(specs), "flown": 0, "skipped": skipped, "failed": failed, "wall_s": 0.0}
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    columns = (TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
               TextColumn("eta"), TimeRemainingColumn(), TextColumn("{task.fields[last]}"))
    with Progress(*columns, disable=not progress, transient=False) as bar, \
            ProcessPoolExecutor(max_workers=max(1, jobs), mp_context=mp.get_context("spawn"),
                                initializer=exit_on_sigterm) as pool:
        task = bar.add_task(f"{out_dir.name}", total=len(todo), completed=0, last=f"({skipped} done before)")
        pending: dict[Future[dict[str, Any]], RunSpec] = {}
        queue = list(todo)
        while queue or pending:
            while queue and len(pending) < max(1, jobs):
                s = queue.pop(0)
                pending[pool.submit(execute, s, out_dir, pass_plane_x)] = s
            done, _ = wait(list(pending), return_when=FIRST_COMPLETED)
            for f in done:
                s = pending.pop(f)
                try:
                    r = f.result()
                except Exception as exc:  # a run that could not be conducted: record it, go on
                    failed.append(f"{s.key}: {exc}")
                    r = {"key": s.key, "outcome": f"error: {exc}"}
                bar.update(task, advance=1, last=f"{s.key}: {str(r.get('outcome'))[:30]}")
                if on_done is not None:
                    on_done(r)
    return {"runs": len(specs), "flown": len(todo), "skipped": skipped, "failed": failed,
            "wall_s": time.monotonic() - t0}
