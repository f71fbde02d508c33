"""``mavp``: the one operator command of the MAVP stack.

Subcommands (each documents its options with ``--help``)::

    mavp sim         fly a scenario with the whole stack (ground, bridge, onboard): metrics.json, logs, report
    mavp onboard     the companion-computer process (estimator + NMPC + failsafes)
    mavp ground      the ground station (mocap sources, goals, live status, logs)
    mavp goal/arm/takeoff/hold/land   operator commands to a running onboard process
    mavp bridge      the simulated vehicle (SITL-style MAVLink autopilot + physics + emulated mocap)
    mavp bridge-demo the bridge alone, flown by a pymavlink client (take-off, hover, land)
    mavp eval        run a campaign of seeded `mavp sim` runs in parallel; tables, figures, report vs thesis
    mavp review      a flight report from an onboard log (or a `mavp sim` directory)
    mavp identify    fit a vehicle's input models from an excitation log and write a vehicle file
    mavp excite      fly the identification excitation (square waves, climb pulses) in GUIDED
    mavp soak        a long lock-step flight among people: memory, deadlines, log, safety
    mavp bench ...   benchmarks that print figures (planner, estimator, stack)
    mavp setup blasfeo   fetch the AVX2/FMA BLASFEO the QP solver uses when it can (./run does this once)
"""

from __future__ import annotations

import sys
from typing import Any

import typer

app = typer.Typer(help="MAVP: NMPC flight stack for a quadrotor with a swung payload among people.",
                  no_args_is_help=True, add_completion=False)
bench_app = typer.Typer(help="Benchmarks that print figures (medians, p99) and can write --json.",
                        no_args_is_help=True)
app.add_typer(bench_app, name="bench")
setup_app = typer.Typer(help="One-time set-up steps (./run runs them).", no_args_is_help=True)
app.add_typer(setup_app, name="setup")


@setup_app.command("blasfeo")
def setup_blasfeo(
    check: bool = typer.Option(False, "--check", help="only report what HPIPM would use; download nothing"),
) -> None:
    """Fetch the AVX2/FMA build of BLASFEO (pinned, SHA-256 checked) into the cache; HPIPM then uses it
    (planner solver.blasfeo: auto). Exit 1 when it cannot be had; the planner then uses the bundled one."""
    from onboard.planner import blasfeo

    if check:
        path = blasfeo.available()
        typer.echo(f"tuned BLASFEO ({blasfeo.TARGET}): {path}" if path else
                   f"bundled BLASFEO (generic): cpu {'ok' if blasfeo.cpu_supported() else 'lacks AVX2/FMA'}, "
                   f"{blasfeo.cache_path()} {'present' if blasfeo.cache_path().is_file() else 'missing'}")
        return
    try:
        path = blasfeo.fetch()
    except blasfeo.BlasfeoError as e:
        typer.echo(f"tuned BLASFEO not set up: {e}", err=True)
        raise typer.Exit(1) from e
    typer.echo(f"tuned BLASFEO ({blasfeo.TARGET}): {path}")


# Each subcommand lives in its own module; importing them all cost every `mavp` process about 2 s of CPU
# (SciPy's stats for the estimator's bench, pymavlink for the bridge demo, ...), and `mavp sim` starts three.
# So a process registers only the subcommand it was started for; `mavp`, `mavp --help` or an unknown name
# registers them all (the help lists them, typer says what is wrong). The order is the help's order.
_COMMANDS: tuple[tuple[str, str, str], ...] = (        # (name, module, function)
    ("bridge", "sim_bridge.cli", "bridge"),
    ("onboard", "onboard.cli", "onboard"),
    ("bridge-demo", "sim_bridge.demo", "demo"),
    ("ground", "groundstation.cli", "ground"),
    ("sim", "mavp.sim.cli", "sim"),
    ("goal", "groundstation.cli", "goal"),
    ("arm", "groundstation.cli", "arm"),
    ("takeoff", "groundstation.cli", "takeoff"),
    ("hold", "groundstation.cli", "hold"),
    ("resume", "groundstation.cli", "resume"),
    ("land", "groundstation.cli", "land"),
    ("eval", "mavp.eval.cli", "eval_campaign"),
    ("identify", "onboard.identify.cli", "identify"),
    ("excite", "onboard.identify.cli", "excite"),
    ("review", "mavp.review.cli", "review"),
    ("soak", "mavp.sim.soak", "soak"),
    ("faults", "mavp.sim.faultrun", "faults"),
)
_BENCHES: tuple[tuple[str, str, str], ...] = (
    ("stack", "mavp.sim.bench", "bench_stack"),
    ("planner", "onboard.planner.bench", "bench_planner"),
    ("estimator", "onboard.estimation.bench", "bench_estimator"),
)


def wanted(argv: list[str]) -> tuple[set[str], set[str]]:
    """The subcommands and benches a process started with ``argv`` (``sys.argv``) registers: the one named,
    else all of them."""
    names = {n for n, _, _ in _COMMANDS}
    benches = {n for n, _, _ in _BENCHES}
    first = argv[1] if len(argv) > 1 else ""
    if first == "version":
        return set(), set()
    if first in names:
        return {first}, set()
    if first == "bench" and len(argv) > 2 and argv[2] in benches:
        return set(), {argv[2]}
    return names, benches


def _register(argv: list[str]) -> None:
    import importlib

    commands, benches = wanted(argv)
    for name, module, attr in _COMMANDS:
        if name in commands:
            fn = getattr(importlib.import_module(module), attr)
            extra: dict[str, Any] = {}
            if name == "goal":
                extra["context_settings"] = importlib.import_module(module).GOAL_CONTEXT_SETTINGS
            app.command(name, help=fn.__doc__, **extra)(fn)
    for name, module, attr in _BENCHES:
        if name in benches:
            fn = getattr(importlib.import_module(module), attr)
            bench_app.command(name, help=fn.__doc__)(fn)


@app.command("version")
def version() -> None:
    """Print the package version."""
    from mavp import __version__

    typer.echo(__version__)


_register(sys.argv)


def main() -> None:
    app()


if __name__ == "__main__":
    main()
