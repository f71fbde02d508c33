"""``mavp bench stack``: end-to-end latency and loop timing of the whole stack in real time.

Flies a real-time ``mavp sim`` (all three processes, real UDP MAVLink, real Zenoh through the ground
station) with people walking at random and a moving goal, and prints the onboard process's figures:
end-to-end latency (mocap frame delivered by the mocap system -> SET_ATTITUDE_TARGET written; the
frame's ``capture_unix_s`` is stamped by the simulator when it publishes, so the figure includes the
simulator -> ground -> onboard Zenoh hops), control-loop time, planner solve time, deadline misses.

``--json FILE`` keys (stable): ``people``, ``rate_hz``, ``duration_s``, ``latency_ms`` {median, p99},
``loop_ms`` {median, p99}, ``solve_ms`` {median, p99, max}, ``deadline_misses``, ``cycles``,
``targets`` {name: {threshold, value, pass}}.
"""

from __future__ import annotations

import json
import tempfile
from pathlib import Path
from typing import Annotated, Any

import typer

from mavp.flightlog import jsonable


def bench_stack(
    people: Annotated[int, typer.Option(help="people walking at random (thesis VI-B.2: 2)")] = 2,
    duration: Annotated[float, typer.Option(help="seconds of real-time flight")] = 30.0,
    rate_hz: Annotated[float, typer.Option(help="control rate")] = 20.0,
    json_path: Annotated[Path | None, typer.Option("--json", help="write the figures as JSON")] = None,
    out: Annotated[Path | None, typer.Option(help="keep the run's logs here (default: a temp dir)")] = None,
) -> None:
    """Real-time flight of the whole stack; prints end-to-end latency, loop and solve times."""
    from mavp.sim.run import run_scenario
    from mavp.sim.scenario import Scenario

    sc = Scenario.model_validate({
        "name": f"bench_stack_{people}_people", "duration_s": duration, "rate_hz": rate_hz,
        "start_enu_m": [1.6, 0.0, 1.4],
        "goal": {"kind": "ellipse", "semi_axes_m": [1.6, 0.4], "height_m": 1.4, "period_s": 8.0},
        "obstacles": [{"name": f"person{i + 1}", "kind": "random_walk"} for i in range(people)],
        "end": {"land": False},
    })
    tmp = None
    if out is None:
        tmp = tempfile.TemporaryDirectory(prefix="mavp-bench-stack-")
        out = Path(tmp.name)
    m = run_scenario(sc, out, lockstep=False, quiet=True)
    lat, loop, pl = m["latency_ms"], m["loop"], m["planner"]
    fig: dict[str, Any] = {
        "people": people, "rate_hz": rate_hz, "duration_s": duration,
        "latency_ms": lat, "loop_ms": {"median": loop.get("median_ms"), "p99": loop.get("p99_ms")},
        "solve_ms": {"median": pl.get("median_ms"), "p99": pl.get("p99_ms"), "max": pl.get("max_ms")},
        "deadline_misses": loop.get("deadline_misses"), "cycles": loop.get("cycles"),
        "collisions": m["collisions"], "outcome": m.get("outcome"),
    }
    targets = {"latency_median_ms<=10": (10.0, lat.get("median")), "latency_p99_ms<=25": (25.0, lat.get("p99"))}
    fig["targets"] = {k: {"threshold": thr, "value": v, "pass": v is not None and v <= thr}
                      for k, (thr, v) in targets.items()}

    def f(v: Any) -> str:
        return "—" if v is None else f"{v:.2f}"

    print(f"real-time stack, {people} people, {rate_hz:.0f} Hz, {duration:.0f} s ({fig['cycles']} cycles, "
          f"outcome {fig['outcome']}, collisions {fig['collisions']})")
    print("| figure | median | p99 | max | target |\n| --- | --- | --- | --- | --- |")
    print(f"| mocap -> setpoint latency [ms] | {f(lat.get('median'))} | {f(lat.get('p99'))} | | "
          f"median <= 10, p99 <= 25 |")
    print(f"| control loop [ms] | {f(loop.get('median_ms'))} | {f(loop.get('p99_ms'))} | | "
          f"deadline misses {fig['deadline_misses']} |")
    print(f"| planner solve [ms] | {f(pl.get('median_ms'))} | {f(pl.get('p99_ms'))} | {f(pl.get('max_ms'))} | |")
    print("thesis: 66 ms mean loop, 44 ms NMPC, 22 ms overhead (Fig. 15d)")
    if json_path is not None:
        json_path.write_text(json.dumps(jsonable(fig), indent=2))
    if tmp is not None:
        tmp.cleanup()
