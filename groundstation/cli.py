"""Typer commands of the ground station, registered by ``mavp/cli.py``::

    mavp ground [--config F] [--vehicle V] [--connect EP] [--listen EP] [--no-view] [--log F | --no-log]
                [--replay LOG] [--duration S] [--web-port N]
    mavp goal X Y Z [--vehicle V] [--connect EP] [--timeout S]     (exit 0 accepted, 1 rejected/no answer,
                                                                     2 invalid goal)
    mavp arm | takeoff | hold | resume | land [--vehicle V] [--connect EP] [--timeout S]

Negative coordinates: register ``goal`` with ``context_settings=GOAL_CONTEXT_SETTINGS`` so that
``mavp goal -1 0 1`` is not read as an option (``mavp goal -- -1 0 1`` works either way).
``python -m groundstation ...`` runs ``ground``; ``python -m groundstation.cli <command>`` all of them.
"""

from __future__ import annotations

import signal
import threading
from pathlib import Path
from typing import Annotated, Any

import typer

from groundstation.config import DEFAULT_CONNECT

GOAL_CONTEXT_SETTINGS = {"ignore_unknown_options": True}

VehicleOpt = Annotated[str | None, typer.Option("--vehicle", "-v", help="Vehicle namespace (default: mavp1, "
                                                "or the config's).")]
ConnectOpt = Annotated[list[str] | None, typer.Option(
    "--connect", "-e", help=f"Zenoh endpoint to connect to; repeat for several (default {DEFAULT_CONNECT}).")]
ListenOpt = Annotated[list[str] | None, typer.Option(
    "--listen", "-l", help="Zenoh endpoint to listen on, e.g. tcp/127.0.0.1:7448; repeat for several.")]
TimeoutOpt = Annotated[float, typer.Option("--timeout", "-t", min=0.05, help="Seconds to wait for the reply.")]


def _open_session(listen: list[str], connect: list[str]) -> Any:
    import zenoh

    from mavp.zenoh_config import peer_config

    try:
        return zenoh.open(peer_config(listen=listen, connect=connect))
    except ValueError as exc:
        typer.echo(f"bad zenoh endpoint: {exc}", err=True)
        raise typer.Exit(2) from None
    except Exception as exc:   # zenoh.ZError: e.g. the listen port is taken
        typer.echo(f"cannot open a zenoh session (listen {listen}, connect {connect}): {exc}", err=True)
        raise typer.Exit(2) from None


def ground(
    config: Annotated[Path | None, typer.Option("--config", "-c", exists=True, dir_okay=False,
                                                help="GroundConfig YAML (see configs/ground/example.yaml).")] = None,
    vehicle: VehicleOpt = None,
    connect: ConnectOpt = None,
    listen: ListenOpt = None,
    view: Annotated[bool, typer.Option("--view/--no-view", help="Live terminal status view; --no-view prints "
                                       "events as lines (headless runs).")] = True,
    log: Annotated[Path | None, typer.Option("--log", dir_okay=False, help="MCAP flight log path "
                                             "(default: the config's log_path).")] = None,
    no_log: Annotated[bool, typer.Option("--no-log", help="Write no flight log.")] = False,
    replay: Annotated[Path | None, typer.Option("--replay", exists=True, dir_okay=False,
                                                help="Replay the mocap of this MCAP log instead of the "
                                                     "configured source.")] = None,
    duration: Annotated[float | None, typer.Option("--duration", min=0.0,
                                                   help="Stop after this many seconds.")] = None,
    foxglove_port: Annotated[int | None, typer.Option("--foxglove-port", help="Live Foxglove 3D scene on "
                                                      "ws://127.0.0.1:PORT (0: a free port).")] = None,
    web_port: Annotated[int | None, typer.Option("--web-port", min=0, max=65535,
                                                 help="Serve the operator's browser page on http://127.0.0.1:N/ "
                                                      "(0: a free port; default: the config's web section, "
                                                      "off).")] = None,
) -> None:
    """Run the ground station: mocap -> vehicle stream, people list, goal program, status view, log."""
    from rich.console import Console
    from rich.live import Live

    from groundstation.config import GroundConfig
    from groundstation.ground import GroundStation
    from groundstation.web import WebServerError
    from mavp.flightlog import FlightLog
    from mavp.schema import ConfigError, load_yaml

    try:
        cfg = load_yaml(GroundConfig, config) if config is not None else GroundConfig()
        update: dict[str, Any] = {}
        if vehicle is not None:
            update["vehicle"] = vehicle
        if connect or listen:
            update["zenoh"] = {"listen": list(listen or cfg.zenoh.listen),
                               "connect": list(connect) if connect else ([] if listen else list(cfg.zenoh.connect))}
        if replay is not None:
            update["mocap"] = {**cfg.mocap.model_dump(), "kind": "replay", "log_path": replay}
        if web_port is not None:
            update["web"] = {**cfg.web.model_dump(), "enabled": True, "port": web_port}
        if update:
            cfg = GroundConfig.model_validate({**cfg.model_dump(), **update})
    except (ConfigError, ValueError) as exc:
        typer.echo(str(exc), err=True)
        raise typer.Exit(2) from None
    log_path = None if no_log else (log if log is not None else cfg.resolved_log_path())
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    session = _open_session(list(cfg.zenoh.listen), list(cfg.zenoh.connect))
    flog = FlightLog(log_path, "ground") if log_path is not None else None
    console = Console()
    live_scene = None
    try:
        station = GroundStation(cfg, session, log=flog, echo=None if view else typer.echo)
        if foxglove_port is not None:
            from groundstation.live import LiveScene

            live_scene = LiveScene(port=foxglove_port)
            live_scene.start()
            live_scene.attach(session, cfg.vehicle)
            typer.echo(f"foxglove: {live_scene.url}")
        with station:
            if station.web is not None:
                typer.echo(f"web: {station.web.url}")
            if view:
                with Live(station.view.render(), console=console, auto_refresh=False, transient=False) as live:
                    station.run(duration, stop, on_tick=lambda: live.update(station.view.render(), refresh=True))
            else:
                station.run(duration, stop)
    except KeyboardInterrupt:
        pass
    except (ValueError, FileNotFoundError, WebServerError) as exc:
        typer.echo(f"ground: {exc}", err=True)
        raise typer.Exit(2) from None
    finally:
        if live_scene is not None:
            live_scene.stop()
        if flog is not None:
            flog.close()
        session.close()
    if log_path is not None:
        typer.echo(f"ground: log written to {log_path}")


def _request(vehicle: str | None, connect: list[str] | None, listen: list[str] | None, timeout: float,
             what: str, send: Any) -> None:
    from groundstation.client import GroundClient, NoAnswerError

    session = _open_session(list(listen or []), list(connect) if connect else ([] if listen else [DEFAULT_CONNECT]))
    try:
        client = GroundClient(session, vehicle or "mavp1", timeout_s=timeout, source="cli")
        try:
            reply = send(client)
        except NoAnswerError as exc:
            typer.echo(f"{what}: {exc}", err=True)
            raise typer.Exit(1) from None
    finally:
        session.close()
    if reply.accepted:
        typer.echo(f"{what}: accepted" + (f" ({reply.reason})" if reply.reason else ""))
        return
    typer.echo(f"{what}: rejected: {reply.reason or '(no reason given)'}")
    raise typer.Exit(1)


def goal(
    x: Annotated[float, typer.Argument(help="ENU x (east) [m]")],
    y: Annotated[float, typer.Argument(help="ENU y (north) [m]")],
    z: Annotated[float, typer.Argument(help="ENU z (up) [m]")],
    vehicle: VehicleOpt = None,
    connect: ConnectOpt = None,
    listen: ListenOpt = None,
    timeout: TimeoutOpt = 2.0,
) -> None:
    """Send one goal to the onboard process and print its reply (exit 0 accepted, 1 otherwise)."""
    from groundstation.client import InvalidGoalError, check_goal

    try:
        pos = check_goal((x, y, z))
    except InvalidGoalError as exc:
        typer.echo(f"goal: {exc}", err=True)
        raise typer.Exit(2) from None
    text = ", ".join(f"{v:g}" for v in pos)
    _request(vehicle, connect, listen, timeout, f"goal ({text})", lambda c: c.send_goal(pos))


def _command(name: str) -> Any:
    def command(vehicle: VehicleOpt = None, connect: ConnectOpt = None, listen: ListenOpt = None,
                timeout: TimeoutOpt = 2.0) -> None:
        _request(vehicle, connect, listen, timeout, name, lambda c: c.send_command(name))

    command.__name__ = name
    command.__doc__ = f"Send the '{name}' command to the onboard process and print its reply."
    return command


arm = _command("arm")
takeoff = _command("takeoff")
hold = _command("hold")
resume = _command("resume")
land = _command("land")

COMMAND_FUNCTIONS = {"ground": ground, "goal": goal, "arm": arm, "takeoff": takeoff, "hold": hold,
                     "resume": resume, "land": land}


def build_app() -> typer.Typer:
    """A Typer app of these commands alone (``python -m groundstation.cli``; tests)."""
    app = typer.Typer(no_args_is_help=True, add_completion=False, help="MAVP ground station.")
    for name, fn in COMMAND_FUNCTIONS.items():
        settings = GOAL_CONTEXT_SETTINGS if name == "goal" else None
        app.command(name, help=fn.__doc__, context_settings=settings)(fn)
    return app


if __name__ == "__main__":
    build_app()()
