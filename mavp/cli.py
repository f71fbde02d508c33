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
"""

from __future__ import annotations

import typer

app = typer.Typer(help="MAVP: NMPC flight stack for a quadrotor with a swung payload among people.",
                  no_args_is_help=True, add_completion=False)
bench_app = typer.Typer(help="Benchmarks that print figures (medians, p99) and can write --json.",
                        no_args_is_help=True)
app.add_typer(bench_app, name="bench")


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
