"""``mavp identify`` and ``mavp excite``: typer-compatible commands (registered in :mod:`mavp.cli`).

Also runnable before registration as ``python -m onboard.identify identify|excite ...``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer


def identify(
    log: Annotated[Path, typer.Argument(exists=True, dir_okay=False, help=(
        "Excitation flight log: an MCAP flight log (/onboard/cycle setpoints + /mocap/<body> poses, as "
        "written by `mavp onboard` or `mavp excite`) or a CSV with columns t_s, pitch_cmd_rad, roll_cmd_rad, "
        "climb_rate_cmd_m_s, pitch_rad, roll_rad, climb_rate_m_s [, channel, run, phase]."))],
    out: Annotated[Path, typer.Option("--out", "-o", dir_okay=False,
                                      help="Vehicle file to write, e.g. configs/vehicles/myquad.yaml.")],
    base: Annotated[str, typer.Option(
        "--base", help="Vehicle (name or path) whose physical parameters are copied.")] = "bebop2",
    name: Annotated[str | None, typer.Option("--name", help="Vehicle name (default: the --out file's stem).")
                    ] = None,
    channels: Annotated[str, typer.Option(
        "--channels", help="Comma-separated channels to identify (pitch, roll, climb); the others keep the "
                           "base vehicle's models.")] = "pitch,roll,climb",
    body: Annotated[str, typer.Option("--body", help="Mocap body of the vehicle in an MCAP log.")] = "vehicle",
    smooth_s: Annotated[float, typer.Option(
        "--smooth-s", min=0.02, max=1.0,
        help="Savitzky-Golay (quartic) window for the climb rate from mocap height [s].")] = 0.25,
    preroll_s: Annotated[float, typer.Option(
        "--preroll-s", min=0.0, max=10.0,
        help="Hover before each run simulated as a warm-up (not scored) and used for offsets [s].")] = 2.0,
    csv_out: Annotated[Path | None, typer.Option(
        "--csv-out", dir_okay=False, help="Also write the extracted commands/responses as CSV.")] = None,
    json_out: Annotated[Path | None, typer.Option(
        "--json-out", dir_okay=False, help="Also write the fits, poles and zeros as JSON.")] = None,
) -> None:
    """Identify the pitch, roll and climb-rate input models from an excitation flight; write a vehicle file.

    Output-error fit (simulation focus, zero initial state) of (b1 s + b0)/(s^2 + a1 s + a0) per channel,
    as the thesis (report Section 6-4-1, 7-1); the NRMSE fits are printed beside Table 7-2.
    """
    from mavp.flightlog import LogFormatError
    from mavp.schema import ConfigError
    from onboard.identify.data import read_log
    from onboard.identify.fit import IdentificationError
    from onboard.identify.pipeline import format_table, identified_vehicle, identify_data, write_vehicle_file
    from onboard.model.params import load_vehicle

    chans = [c.strip() for c in channels.split(",") if c.strip()]
    try:
        base_vehicle = load_vehicle(base)
        data = read_log(log, body=body, smooth_s=smooth_s)
        if csv_out is not None:
            data.write_csv(csv_out)
        results = identify_data(data, chans, preroll_s)
    except (LogFormatError, IdentificationError, ConfigError, OSError) as exc:
        typer.echo(f"identify: {exc}", err=True)
        raise typer.Exit(2) from None
    table = format_table(results)
    typer.echo(table)
    vehicle = identified_vehicle(base_vehicle, results, name or out.stem, log.name)
    write_vehicle_file(vehicle, out, base, table)
    typer.echo(f"wrote {out}")
    if json_out is not None:
        json_out.write_text(json.dumps({ch: r.summary() for ch, r in results.items()}, indent=1, default=str))


def excite(
    out: Annotated[Path, typer.Option("--out", "-o", dir_okay=False, help="MCAP log to write.")],
    link: Annotated[str, typer.Option(
        "--link", help="Autopilot link URI (udpin://127.0.0.1:14550, serial:///dev/ttyAMA0:921600, ...).")
    ] = "udpin://127.0.0.1:14550",
    zenoh_connect: Annotated[list[str] | None, typer.Option(
        "--zenoh-connect", help="Zenoh endpoint publishing the mocap (repeatable); default tcp/127.0.0.1:7447.")
    ] = None,
    vehicle_name: Annotated[str, typer.Option(
        "--vehicle-name", help="Zenoh namespace: mocap on mavp/<name>/mocap/<body>.")] = "sim",
    config: Annotated[Path | None, typer.Option(
        "--config", "-c", exists=True, dir_okay=False,
        help="ExcitationConfig YAML (onboard.identify.signals): channels, runs, amplitudes, safety box, gains."
    )] = None,
    lockstep: Annotated[bool, typer.Option(
        "--lockstep/--realtime", help="Drive a `mavp bridge --lockstep` simulator (fast, deterministic).")
    ] = False,
    channels: Annotated[str | None, typer.Option(
        "--channels", help="Override the config's channels, e.g. pitch,roll.")] = None,
    signing_key_file: Annotated[Path | None, typer.Option(
        "--signing-key-file", dir_okay=False, help="MAVLink 2 signing key (64 hex digits, mode 0600).")] = None,
) -> None:
    """Fly the identification excitation (square waves in pitch and roll, climb-rate pulses) in GUIDED.

    Takes off, holds, then per channel and run: hold, excite (the other channels hold position),
    recover; lands. Leaving the safety box, stale mocap, excessive tilt or a mode change aborts with LAND.
    Feed the log to `mavp identify`.
    """
    from mavp.schema import ConfigError, load_yaml
    from onboard.identify.excite import ExciteAborted, run_excitation
    from onboard.identify.signals import ExcitationConfig
    from onboard.link.session import LinkError, load_signing_key_file

    try:
        cfg = load_yaml(ExcitationConfig, config) if config is not None else ExcitationConfig()
        if channels:
            cfg = ExcitationConfig.model_validate(
                {**cfg.model_dump(), "channels": tuple(c.strip() for c in channels.split(",") if c.strip())})
        key = load_signing_key_file(signing_key_file) if signing_key_file is not None else None
    except (ConfigError, ValueError) as exc:
        typer.echo(f"excite: {exc}", err=True)
        raise typer.Exit(2) from None
    try:
        run_excitation(cfg, link, list(zenoh_connect or ["tcp/127.0.0.1:7447"]), vehicle_name, out,
                       lockstep=lockstep, signing_key=key, echo=typer.echo)
    except ExciteAborted as exc:
        typer.echo(f"excite: aborted: {exc} (log {out})", err=True)
        raise typer.Exit(1) from None
    except LinkError as exc:
        typer.echo(f"excite: {exc}", err=True)
        raise typer.Exit(1) from None
