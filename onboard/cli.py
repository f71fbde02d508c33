"""``mavp onboard``: run the companion-computer process."""

from __future__ import annotations

import signal
import threading
from pathlib import Path
from typing import Annotated, Any

import typer

from mavp.schema import ConfigError, load_model
from onboard.config import OnboardConfig, load_onboard_config


def onboard(
    config: Annotated[Path | None, typer.Option("--config", help="OnboardConfig YAML (see onboard/config.py)")] = None,
    link: Annotated[str | None, typer.Option(help="autopilot link URI, e.g. udpin://127.0.0.1:14550 or "
                                             "serial:///dev/ttyAMA0:921600")] = None,
    namespace: Annotated[str | None, typer.Option(help="Zenoh vehicle namespace mavp/<namespace>/...")] = None,
    connect: Annotated[list[str] | None, typer.Option(help="Zenoh endpoint to connect to (repeatable)")] = None,
    listen: Annotated[list[str] | None, typer.Option(help="Zenoh endpoint to listen on (repeatable)")] = None,
    lockstep: Annotated[bool | None, typer.Option(help="step a `mavp bridge --lockstep` simulator")] = None,
    log: Annotated[Path | None, typer.Option(help="flight log (MCAP) path")] = None,
    duration: Annotated[float | None, typer.Option(help="stop after this many seconds (mocap clock)")] = None,
) -> None:
    """Estimator + NMPC + failsafes: mocap in over Zenoh, attitude/climb-rate setpoints out over MAVLink."""
    try:
        cfg = load_onboard_config(config)
        over: dict[str, Any] = {}
        for name, value in (("link", link), ("namespace", namespace), ("lockstep", lockstep)):
            if value is not None:
                over[name] = value
        if connect:
            over["zenoh_connect"] = tuple(connect)
        if listen:
            over["zenoh_listen"] = tuple(listen)
        if log is not None:
            over["log"] = str(log)
        if over:
            cfg = load_model(OnboardConfig, {**cfg.model_dump(), **over}, "command line")
    except ConfigError as exc:
        typer.echo(f"error: {exc}", err=True)
        raise typer.Exit(2) from None
    from onboard.link.session import LinkError
    from onboard.loop import Onboard

    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    proc = Onboard(cfg)
    try:
        summary = proc.run(stop, duration_s=duration)
    except LinkError as exc:
        typer.echo(f"error: {exc}", err=True)
        raise typer.Exit(1) from None
    typer.echo(f"onboard done: {summary['cycles']} cycles, {summary['deadline_misses']} deadline misses, "
               f"solve median {summary['solve_ms']['median']} ms")
