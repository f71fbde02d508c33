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


def _register() -> None:
    from groundstation.cli import GOAL_CONTEXT_SETTINGS, arm, goal, ground, hold, land, resume, takeoff
    from mavp.sim.cli import sim
    from onboard.cli import onboard
    from sim_bridge.cli import bridge
    from sim_bridge.demo import demo

    app.command("bridge", help=bridge.__doc__)(bridge)
    app.command("onboard", help=onboard.__doc__)(onboard)
    app.command("bridge-demo", help=demo.__doc__)(demo)
    app.command("ground", help=ground.__doc__)(ground)
    app.command("sim", help=sim.__doc__)(sim)
    app.command("goal", help=goal.__doc__, context_settings=GOAL_CONTEXT_SETTINGS)(goal)
    for fn in (arm, takeoff, hold, resume, land):
        app.command(fn.__name__, help=fn.__doc__)(fn)
    from mavp.eval.cli import eval_campaign
    from mavp.review.cli import review

    app.command("eval", help=eval_campaign.__doc__)(eval_campaign)
    from onboard.identify.cli import excite, identify

    app.command("identify", help=identify.__doc__)(identify)
    app.command("excite", help=excite.__doc__)(excite)
    from mavp.sim.bench import bench_stack

    app.command("review", help=review.__doc__)(review)
    from mavp.sim.soak import soak

    app.command("soak", help=soak.__doc__)(soak)
    from mavp.sim.faultrun import faults

    app.command("faults", help=faults.__doc__)(faults)

    bench_app.command("stack", help=bench_stack.__doc__)(bench_stack)
    try:
        from onboard.planner.bench import bench_planner
    except ImportError:  # pragma: no cover - planner package not installed yet
        pass
    else:
        bench_app.command("planner", help=bench_planner.__doc__)(bench_planner)
    try:
        from onboard.estimation.bench import bench_estimator
    except ImportError:  # pragma: no cover
        pass
    else:
        bench_app.command("estimator", help=bench_estimator.__doc__)(bench_estimator)


@app.command("version")
def version() -> None:
    """Print the package version."""
    from mavp import __version__

    typer.echo(__version__)


_register()


def main() -> None:
    app()


if __name__ == "__main__":
    main()
