"""``mavp review LOG.mcap --out DIR``: a flight report (markdown + PNGs) from an onboard log.

Register with ``app.command("review", help=review.__doc__)(review)`` in :mod:`mavp.cli`. Exit codes:
0 report written, 2 the input is not a MAVP onboard log (or a ``mavp sim`` directory holding one) or a
config could not be loaded.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer


def review(
    log: Annotated[Path, typer.Argument(help="onboard MCAP log, or a `mavp sim` output directory")],
    out: Annotated[Path, typer.Option("--out", help="report directory (report.md, PNGs, summary.json)")],
    planner: Annotated[str | None, typer.Option(help="planner config name or path for the limits "
                                                     "(default: the sim directory's, else 'default')")] = None,
    vehicle: Annotated[str | None, typer.Option(help="vehicle config name or path (default: bebop2)")] = None,
    truth: Annotated[bool, typer.Option("--truth/--no-truth", help="overlay truth.json when present")] = True,
    scene: Annotated[bool, typer.Option("--scene", help="also rebuild the Foxglove scene into DIR/scene.mcap "
                                                         "(open it with configs/foxglove/mavp-layout.json)")] = False,
) -> None:
    """Review a flight: paths, goal distance, swing, attitude, clearances, planner, loop, NIS, mocap, events."""
    from mavp.review.load import ReviewInputError, load_flight
    from mavp.review.report import write_review
    from mavp.schema import ConfigError

    try:
        data = load_flight(log, planner=planner, vehicle=vehicle, use_truth=truth)
    except (ReviewInputError, ConfigError) as exc:
        typer.echo(f"error: {exc}", err=True)
        raise typer.Exit(2) from None
    s = write_review(data, out)
    pl = s["planner"]["solve_ms"]
    typer.echo(f"{data.cycles.n} cycles, {s['planner']['solves']} solves, solve time median "
               f"{pl['median']:.3f} ms" if pl["median"] is not None else f"{data.cycles.n} cycles, no solves")
    typer.echo(f"report: {Path(out) / 'report.md'}")
    if scene:
        from mavp.review.scenelog import write_scene_log

        n = write_scene_log(data, Path(out) / "scene.mcap")
        typer.echo(f"scene: {Path(out) / 'scene.mcap'} ({n} scenes)")
