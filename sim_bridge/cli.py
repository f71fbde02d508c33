"""``mavp bridge`` / ``python -m sim_bridge``: run the simulated vehicle as its own process."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

DEFAULT_MAVLINK = "udpout:127.0.0.1:14550"


def bridge(
    mavlink: Annotated[list[str] | None, typer.Option(
        "--mavlink", "-m",
        help="MAVLink link URI; repeat for several. udpout:HOST:PORT sends to a ground station that "
             "listens (SITL's default 127.0.0.1:14550; MAVSDK's udpin://127.0.0.1:14540 needs "
             "udpout:127.0.0.1:14540); udpin:HOST:PORT listens and answers the last sender; tcp:, tcpin: "
             "likewise. Default: udpout:127.0.0.1:14550.")] = None,
    config: Annotated[Path | None, typer.Option(
        "--config", "-c", exists=True, dir_okay=False,
        help="BridgeConfig YAML: vehicle, start position, fidelity, world obstacles, mocap, "
             "zenoh endpoints, geodetic origin, parameter overrides (see sim_bridge.config).")] = None,
    lockstep: Annotated[bool, typer.Option(
        "--lockstep/--realtime",
        help="Lock-step: simulated time advances one lockstep period per SET_ATTITUDE_TARGET, or n periods "
             "per COMMAND_LONG MAV_CMD_USER_1 (param1 = n, acknowledged when done); see sim_bridge.bridge."
    )] = False,
    lockstep_period: Annotated[float | None, typer.Option(
        "--lockstep-period", min=1e-4, max=1.0,
        help="Simulated seconds per lock-step period (default: the config's lockstep_period_s, 0.05).")] = None,
    speed: Annotated[float, typer.Option(
        "--speed", min=0.01, max=1000.0, help="Real-time factor of the real-time clock.")] = 1.0,
    duration: Annotated[float | None, typer.Option(
        "--duration", min=0.0, help="Stop after this many simulated seconds (default: run until killed).")
    ] = None,
    seed: Annotated[int, typer.Option("--seed", help="Seed of wind gusts, walkers and mocap noise.")] = 0,
    truth_out: Annotated[Path | None, typer.Option(
        "--truth-out", dir_okay=False,
        help="Write the ground truth (clearances, collisions, breaches, 10 Hz trajectory) here as JSON "
             "when the bridge stops.")] = None,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No event log on stdout.")] = False,
    signing_key_file: Annotated[Path | None, typer.Option(
        "--signing-key-file", dir_okay=False,
        help="MAVLink 2 signing key (64 hex digits, mode 0600; deploy/mavlink-signing-key.sh makes one). "
             "Then, like ArduPilot with signing on, unsigned, wrongly signed and replayed messages are "
             "refused (counted, STATUSTEXT at most 1/s) and every message sent is signed.")] = None,
) -> None:
    """Run the simulated vehicle: physics, people, emulated mocap and an ArduCopter-like MAVLink autopilot."""
    from mavp.schema import ConfigError, load_yaml
    from sim_bridge.bridge import run_bridge
    from sim_bridge.config import BridgeConfig

    try:
        cfg = load_yaml(BridgeConfig, config) if config is not None else BridgeConfig()
    except ConfigError as exc:
        typer.echo(str(exc), err=True)
        raise typer.Exit(2) from None
    if lockstep_period is not None:
        cfg = cfg.model_copy(update={"lockstep_period_s": lockstep_period})
    uris = list(mavlink) if mavlink else [DEFAULT_MAVLINK]
    key = None
    if signing_key_file is not None:
        from onboard.link.session import load_signing_key_file

        try:
            key = load_signing_key_file(signing_key_file)
        except ValueError as exc:
            typer.echo(f"bridge: {exc}", err=True)
            raise typer.Exit(2) from None
    try:
        run_bridge(cfg, uris, lockstep=lockstep, speed=speed, duration_s=duration, seed=seed,
                   truth_out=truth_out, quiet=quiet, signing_key=key)
    except ValueError as exc:
        typer.echo(f"bridge: {exc}", err=True)
        raise typer.Exit(2) from None
