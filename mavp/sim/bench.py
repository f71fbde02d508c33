"""``mavp bench stack``: end-to-end latency and loop timing of the whole stack in real time.

Flies a real-time ``mavp sim`` (all three processes, real UDP MAVLink, real Zenoh through the ground
station) with people walking at random and a moving goal, and prints the onboard process's figures:
end-to-end latency (mocap frame delivered by the mocap system -> SET_ATTITUDE_TARGET written; the
frame's ``capture_unix_s`` is stamped by the simulator when it publishes, so the figure includes the
simulator -> ground -> onboard Zenoh hops), control-loop time, planner solve time, deadline misses.

``--json FILE`` keys (stable): ``people``, ``rate_hz``, ``duration_s``, ``latency_ms`` {median, p99},
``loop_ms`` {median, p99}, ``mocap_lag_ms`` {median, p99, max} (how late the newest vehicle pose reached the
onboard loop, onboard.safety.arrival_lag), ``solve_ms`` {median, p99, max}, ``deadline_misses``, ``cycles``,
``targets`` {name: {threshold, value, pass}}.
"""

from __future__ import annotations

import json
import tempfile
from pathlib import Path
from typing import Annotated, Any

import typer

from mavp.flightlog import jsonable
from mavp.sim.scenario import Scenario, load_scenario


def bench_scenario(people: int, duration_s: float, rate_hz: float) -> Scenario:
    """The thesis' two-people scene (configs/scenarios/two_people.yaml: walkers start clear of the vehicle and
    move from the mission start), with ``people`` walkers, ``duration_s`` long, no landing. Walkers past the
    file's two start on the rows y = +-1.1 m (the ellipse keeps within |y| <= 0.4 m). Before session 28 the
    bench's walkers started at the origin and moved from t = 0: one walked through the taking-off vehicle."""
    data = load_scenario("two_people").model_dump(mode="json", exclude_none=True)
    walkers = data["obstacles"]
    taken = {tuple(w["position_m"][:2]) for w in walkers}
    free = [xy for y in (1.1, -1.1) for xy in ((-1.5, y), (0.0, y), (1.5, y), (-0.75, y), (0.75, y))
            if xy not in taken]
    if people > len(walkers) + len(free):
        raise ValueError(f"the bench has start points for {len(walkers) + len(free)} people, not {people}")
    for i in range(len(walkers), people):
        x, y = free[i - 2]
        walkers.append({**walkers[i % 2], "name": f"person{i + 1}", "position_m": [x, y, 0.9]})
    data.update({"name": f"bench_stack_{people}_people", "duration_s": duration_s, "rate_hz": rate_hz,
                 "obstacles": walkers[:people], "end": {**data["end"], "land": False}})
    return Scenario.model_validate(data)


def bench_stack(
    people: Annotated[int, typer.Option(min=0, max=10, help="people walking at random (thesis VI-B.2: 2)")] = 2,
    duration: Annotated[float, typer.Option(help="seconds of real-time flight")] = 30.0,
    rate_hz: Annotated[float, typer.Option(help="control rate")] = 20.0,
    json_path: Annotated[Path | None, typer.Option("--json", help="write the figures as JSON")] = None,
    out: Annotated[Path | None, typer.Option(help="keep the run's logs here (default: a temp dir)")] = None,
) -> None:
    """Real-time flight of the whole stack; prints end-to-end latency, loop and solve times."""
    from mavp.sim.run import run_scenario

    sc = bench_scenario(people, duration, rate_hz)
    tmp = None
    if out is None:
        tmp = tempfile.TemporaryDirectory(prefix="mavp-bench-stack-")
        out = Path(tmp.name)
    m = run_scenario(sc, out, lockstep=False, quiet=True)
    lat, loop, pl = m["latency_ms"], m["loop"], m["planner"]
    fig: dict[str, Any] = {
        "people": people, "rate_hz": rate_hz, "duration_s": duration,
        "latency_ms": lat, "mocap_lag_ms": m.get("mocap_lag_ms") or {},
        "loop_ms": {"median": loop.get("median_ms"), "p99": loop.get("p99_ms")},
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
    lag = fig["mocap_lag_ms"]
    print(f"| mocap arrival lag [ms] | {f(lag.get('median'))} | {f(lag.get('p99'))} | {f(lag.get('max'))} | "
          f"(in the mocap age: HOLD > 200) |")
    print(f"| control loop [ms] | {f(loop.get('median_ms'))} | {f(loop.get('p99_ms'))} | | "
          f"deadline misses {fig['deadline_misses']} |")
    print(f"| planner solve [ms] | {f(pl.get('median_ms'))} | {f(pl.get('p99_ms'))} | {f(pl.get('max_ms'))} | |")
    print("thesis: 66 ms mean loop, 44 ms NMPC, 22 ms overhead (Fig. 15d)")
    if json_path is not None:
        json_path.write_text(json.dumps(jsonable(fig), indent=2))
    if tmp is not None:
        tmp.cleanup()
