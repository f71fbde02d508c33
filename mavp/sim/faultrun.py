"""``mavp faults``: the fault campaign. Every scenario in ``configs/scenarios/faults/`` (SAFETY.md's rows) is
flown by the real three-process stack (lock-step, as ``mavp sim``), ``jobs`` at a time, and checked against
its ``expect:`` block (:mod:`mavp.sim.expect`). Writes, in ``--out``:

* ``<fault>/``: each run's logs, ``metrics.json`` and ``report.md`` (as ``mavp sim``);
* ``faults.md``: one row per fault (its description, verdict, the checks that failed) and every check;
* ``faults.json`` (stable keys): ``{"all_green": bool, "faults": [{"name", "description", "kinds",
  "green", "checks": [{"name", "expected", "observed", "ok"}], "wall_s"}]}``.

Exit code 0 only when every fault is green. A scenario without ``expect:`` is refused before anything flies.
"""

from __future__ import annotations

import json
import multiprocessing as mp
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict
from pathlib import Path
from typing import Annotated, Any

import typer

from mavp.schema import ConfigError
from mavp.sim.expect import check
from mavp.sim.scenario import SCENARIO_DIR, Scenario, load_scenario

FAULT_DIR = SCENARIO_DIR / "faults"


def fault_scenarios(names: list[str] | None = None) -> list[tuple[str, Scenario]]:
    """(name, scenario) of the named fault scenarios (all of ``configs/scenarios/faults`` by default)."""
    paths = sorted(FAULT_DIR.glob("*.yaml"))
    known = {p.stem: p for p in paths}
    if names:
        unknown = sorted(set(names) - set(known))
        if unknown:
            raise ConfigError(f"unknown fault scenario(s) {unknown}; known: {sorted(known)}")
        paths = [known[n] for n in names]
    out = []
    for p in paths:
        sc = load_scenario(p)
        if sc.expect is None:
            raise ConfigError(f"{p}: a fault scenario needs an expect: block (mavp.sim.expect)")
        out.append((p.stem, sc))
    return out


def fly_and_check(name: str, scenario: Scenario, out: Path) -> dict[str, Any]:
    """Fly one fault scenario into ``out/name`` and check its expectation (runs in a worker process)."""
    from mavp.sim.run import SimRun

    run_dir = out / name
    t0 = time.monotonic()
    try:
        metrics = SimRun(scenario, run_dir, scenario.seed, lockstep=True, quiet=True).run()
    except Exception as exc:  # a broken run is a red row, not a lost campaign
        metrics = {"outcome": f"aborted: {type(exc).__name__}: {exc}", "collisions": None}
    assert scenario.expect is not None
    checks = check(scenario.expect, run_dir, metrics)
    return {"name": name, "description": scenario.description, "kinds": [f.kind for f in scenario.faults],
            "green": all(c.ok for c in checks), "checks": [asdict(c) for c in checks],
            "wall_s": round(time.monotonic() - t0, 1)}


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def write_report(results: list[dict[str, Any]], out: Path) -> dict[str, Any]:
    """faults.json and faults.md from the per-fault results; returns the JSON document."""
    doc = {"all_green": all(r["green"] for r in results), "faults": results}
    (out / "faults.json").write_text(json.dumps(doc, indent=1))
    green = sum(r["green"] for r in results)
    lines = ["# Fault campaign (`mavp faults`)", "",
             f"**{green} of {len(results)} green.** Each fault is a row of SAFETY.md, flown by the three-process "
             "stack in lock-step; its scenario's `expect:` block says what the flight must show.", "",
             "| fault | injected | expected behaviour | verdict | failed checks |", "| --- | --- | --- | --- | --- |"]
    for r in results:
        failed = "; ".join(f"{c['name']}: wanted {c['expected']}, saw {c['observed']}" for c in r["checks"]
                           if not c["ok"]) or "—"
        lines.append(f"| `{r['name']}` | {', '.join(r['kinds'])} | {_cell(r['description'])} | "
                     f"{'green' if r['green'] else '**red**'} | {_cell(failed)} |")
    lines += ["", "## Every check", "", "| fault | check | expected | observed | ok |",
              "| --- | --- | --- | --- | --- |"]
    for r in results:
        for c in r["checks"]:
            lines.append(f"| `{r['name']}` | {c['name']} | {_cell(c['expected'])} | {_cell(c['observed'])} | "
                         f"{'yes' if c['ok'] else '**no**'} |")
    (out / "faults.md").write_text("\n".join(lines) + "\n")
    return doc


def run_faults(out: Path, names: list[str] | None = None, jobs: int = 2) -> dict[str, Any]:
    todo = fault_scenarios(names)
    out.mkdir(parents=True, exist_ok=True)
    # spawn, not fork: a forked child would inherit the parent's Zenoh runtime threads (as mavp eval)
    with ProcessPoolExecutor(max_workers=max(1, jobs), mp_context=mp.get_context("spawn")) as pool:
        futures = [(name, sc, pool.submit(fly_and_check, name, sc, out)) for name, sc in todo]
        results = []
        for name, sc, f in futures:
            try:
                results.append(f.result())
            except Exception as exc:  # the worker itself died: a red row, the others still reported
                results.append({"name": name, "description": sc.description, "kinds": [x.kind for x in sc.faults],
                                "green": False, "wall_s": None,
                                "checks": [{"name": "run", "expected": "completed", "ok": False,
                                            "observed": f"worker failed: {type(exc).__name__}: {exc}"}]})
    return write_report(results, out)


def faults(
    out: Annotated[Path, typer.Option("--out", help="output directory")],
    names: Annotated[list[str] | None, typer.Argument(
        help="fault scenarios to fly (names in configs/scenarios/faults); default: all")] = None,
    jobs: Annotated[int, typer.Option(min=1, help="flights at a time (each is three processes)")] = 2,
) -> None:
    """Fault campaign: fly every fault scenario (SAFETY.md) and check what each must show; faults.md/json."""
    doc = run_faults(out, names, jobs)
    for r in doc["faults"]:
        typer.echo(f"{'green' if r['green'] else 'RED  '}  {r['name']}")
    typer.echo(f"report: {out / 'faults.md'}")
    if not doc["all_green"]:
        raise typer.Exit(1)
