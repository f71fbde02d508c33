"""``mavp sim``: fly a scenario with the whole stack and write metrics.json, logs and a report."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from mavp.schema import ConfigError


def sim(
    scenario: Annotated[Path, typer.Argument(help="scenario YAML (configs/scenarios/*.yaml, or your own)")],
    out: Annotated[Path, typer.Option("--out", help="output directory (metrics.json, logs, report.md)")],
    seed: Annotated[int | None, typer.Option(help="random seed (default: the scenario's)")] = None,
    lockstep: Annotated[bool, typer.Option("--lockstep/--realtime",
                                           help="lock-step (deterministic, fast) or real time")] = True,
    quiet: Annotated[bool, typer.Option(help="print nothing but the summary")] = False,
) -> None:
    """Start bridge, onboard and ground as separate processes, fly SCENARIO, stop them, write DIR/metrics.json."""
    from mavp.sim.run import run_scenario
    from mavp.sim.scenario import load_scenario
    from mavp.sim.termination import sigterm_as_exit

    try:
        sc = load_scenario(scenario)
    except ConfigError as exc:
        typer.echo(f"error: {exc}", err=True)
        raise typer.Exit(2) from None
    with sigterm_as_exit():  # a SIGTERM stops the run's three processes too (mavp.sim.termination)
        m = run_scenario(sc, out, seed=seed, lockstep=lockstep, quiet=quiet)
    summary = {k: m[k] for k in ("scenario", "seed", "outcome", "reached_goal", "time_to_goal_s", "collisions",
                                 "workspace_breaches", "min_clearance_m")}
    typer.echo(json.dumps(summary, indent=1))
    typer.echo(f"report: {out / 'report.md'}")
    if str(m.get("outcome", "")).startswith("aborted"):
        raise typer.Exit(1)
