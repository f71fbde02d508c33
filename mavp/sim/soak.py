"""``mavp soak``: a long lock-step flight with people walking and the goal changing, watched for decay.

Four people walk at random (thesis VI-B.2 statistics); every ``goal_period_s`` of simulated time a new
seeded random goal is sent (one inside a person's bounding ellipsoid is rejected by the onboard process
and another is drawn) while the simulator stands at that time (the bridge's lock-step hold), so a seed's flight
repeats however loaded the machine is. The onboard process's resident memory is sampled throughout. Verdicts (issue 8):
no collision; memory flat (RSS growth < 5 % from the end of the warm-up to the end); deadline misses < 1 %
of the control cycles; the log complete (readable to the end, no gap longer than two control periods).

``--json FILE`` keys (stable): ``duration_s``, ``people``, ``wall_field`` (the ``--wall-field`` given, or null),
``planner`` (the planner changes flown: ``--planner FILE``'s mapping with ``--wall-field`` merged in, {} for none),
``walkers_keep_away_m`` (``--walkers-keep-away``: 0 = people never notice the vehicle),
``goals_sent``, ``goals_accepted``, ``collisions``,
``workspace_breaches``, ``min_clearance_m``, ``rss_mb`` {warm, end, growth_pct}, ``cycles``,
``deadline_misses``, ``deadline_miss_pct``, ``log`` {records, max_gap_s, complete}, ``verdicts`` {name: bool}.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import typer

from mavp.flightlog import jsonable, read_records


def rss_mb(pid: int) -> float | None:
    """A process's resident memory [MB] (``/proc/<pid>/status`` VmRSS); None if it is gone."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return float(line.split()[1]) / 1024.0
    except OSError:
        return None
    return None


def run_soak(out: Path, duration_s: float = 1800.0, people: int = 4, goal_period_s: float = 20.0,
             seed: int = 0, warmup_s: float = 60.0, quiet: bool = False,
             wall_field: float | None = None, planner_changes: dict[str, Any] | None = None,
             walkers_keep_away_m: float = 0.0) -> dict[str, Any]:
    import zenoh

    from groundstation.client import GroundClient
    from mavp.sim.run import SimRun
    from mavp.sim.scenario import Scenario
    from mavp.zenoh_config import peer_config
    from onboard.planner.config import load_planner_config

    planner: dict[str, Any] = {k: dict(v) if isinstance(v, dict) else v for k, v in (planner_changes or {}).items()}
    if wall_field is not None:  # the planner's side-wall field (weights.wall_field), e.g. 0.5 in a crowd
        planner["weights"] = {**planner.get("weights", {}), "wall_field": wall_field}
    load_planner_config().replace(**planner)  # a misspelt key fails here, before anything starts
    sc = Scenario.model_validate({
        "name": "soak", "planner": planner, "duration_s": duration_s, "seed": seed, "start_enu_m": [0.0, 0.0, 1.4],
        # people start at the room's edges, away from the take-off point in the middle, then walk at random
        "obstacles": [{"name": f"person{i + 1}", "kind": "random_walk", "keep_away_m": walkers_keep_away_m,
                       "position_m": [(-2.4, 2.4)[i % 2], (-0.9, 0.9)[(i // 2) % 2], 0.9]} for i in range(people)],
        "end": {"land": True}, "obstacles_start_with_mission": True,  # nobody walks into the take-off
    })
    run = SimRun(sc, Path(out), seed, lockstep=True, quiet=quiet, conductor=True)
    rng = np.random.default_rng(seed)
    lo, hi = np.array([-2.5, -1.1, 1.0]), np.array([2.5, 1.1, 1.8])
    rss: list[tuple[float, float]] = []
    sent = accepted = 0
    run.start()
    outcome = "completed"
    try:
        with zenoh.open(peer_config(listen=["tcp/127.0.0.1:0"], connect=[run.hub()])) as session:
            client = GroundClient(session, run.vehicle_ns, timeout_s=5.0, source="mavp-soak")
            client.subscribe()
            mav = run.conductor_link()
            t0 = run.take_off(client)
            # goals are sent while the simulator stands still at their time (the bridge's hold), so each
            # reaches the same control period however loaded the machine is and a seed repeats; the first on
            # the whole second after the mission start (this process sees the start a period or two late)
            next_goal: float | None = float(math.ceil(t0 + 0.5))
            next_rss = t0
            run.hold(mav, next_goal)
            wall_limit = time.monotonic() + max(300.0, 4 * duration_s)
            while True:
                run._check_procs()
                s = client.state
                t = s.stamp_s if s is not None else t0
                if next_goal is not None and run.at_hold(mav):
                    for _ in range(10):  # a goal inside a person is refused: draw another
                        sent += 1
                        reply = client.send_goal(tuple(float(v) for v in rng.uniform(lo, hi)), timeout_s=5.0)
                        if reply.accepted:
                            accepted += 1
                            break
                    next_goal += goal_period_s
                    if next_goal >= duration_s:
                        next_goal = None
                    run.hold(mav, next_goal)  # None: released to the end
                if t >= next_rss:
                    mb = rss_mb(run.procs["onboard"].popen.pid)
                    if mb is not None:
                        rss.append((t, mb))
                    next_rss += 5.0
                if t >= duration_s:
                    break
                if time.monotonic() > wall_limit:
                    outcome = "aborted: wall-clock limit"
                    break
                time.sleep(0.02)
            run.mission_end_s = client.state.stamp_s if client.state is not None else None
    except Exception as exc:  # the verdict must still be written for a broken run
        outcome = f"aborted: {type(exc).__name__}: {exc}"
    finally:
        run.stop()
    m = run.finish(outcome)
    recs = [r.data for r in read_records(run.out / "onboard.mcap", topics={"/onboard/cycle"}) if r.data]
    ts = np.array([r["t_s"] for r in recs if r.get("t_s") is not None], float)
    flying = ts[ts >= (m.get("mission_start_s") or 0.0)]
    max_gap = float(np.max(np.diff(flying))) if flying.size > 1 else math.inf
    warm = [mb for t, mb in rss if t - (m.get("mission_start_s") or 0.0) >= warmup_s]
    rss_warm = float(np.median(warm[: max(1, len(warm) // 10)])) if warm else None
    rss_end = float(np.median(warm[-max(1, len(warm) // 10):])) if warm else None
    growth = 100.0 * (rss_end - rss_warm) / rss_warm if rss_warm and rss_end else None
    cycles = int(m["loop"].get("cycles") or 0)
    misses = int(m["loop"].get("deadline_misses") or 0)
    period = 1.0 / sc.rate_hz
    result: dict[str, Any] = {
        "duration_s": duration_s, "people": people, "wall_field": wall_field, "planner": planner,
        "walkers_keep_away_m": walkers_keep_away_m,
        "goals_sent": sent, "goals_accepted": accepted,
        "collisions": m["collisions"], "workspace_breaches": m["workspace_breaches"],
        "min_clearance_m": m["min_clearance_m"], "outcome": m["outcome"],
        "rss_mb": {"warm": rss_warm, "end": rss_end, "growth_pct": growth, "samples": len(rss)},
        "cycles": cycles, "deadline_misses": misses,
        "deadline_miss_pct": 100.0 * misses / cycles if cycles else None,
        "log": {"records": len(recs), "max_gap_s": max_gap, "complete": bool(max_gap <= 2.5 * period
                                                                             and ts.size and ts[-1] >= duration_s - 1)},
        "wall_time_s": m.get("wall_time_s"),
    }
    result["verdicts"] = {
        "no_collision": result["collisions"] == 0,
        "memory_flat": growth is not None and growth < 5.0,
        "deadline_misses_below_1pct": result["deadline_miss_pct"] is not None and result["deadline_miss_pct"] < 1.0,
        "log_complete": result["log"]["complete"],
    }
    (run.out / "soak.json").write_text(json.dumps(jsonable(result), indent=2))
    return result


def soak(
    out: Annotated[Path, typer.Option("--out", help="output directory")],
    duration: Annotated[float, typer.Option(help="simulated seconds (issue 8: 1800)")] = 1800.0,
    people: Annotated[int, typer.Option(help="people walking at random")] = 4,
    goal_period: Annotated[float, typer.Option(help="a new goal every this many simulated seconds")] = 20.0,
    seed: Annotated[int, typer.Option()] = 0,
    json_path: Annotated[Path | None, typer.Option("--json", help="also write the figures here")] = None,
    wall_field: Annotated[float | None, typer.Option(
        help="planner weights.wall_field for this flight (default: the config's, 0); measured at 0.5: seed 0 "
             "had 1 contact in 30 min (10 at 0), seed 1 had 10")] = None,
    planner_file: Annotated[Path | None, typer.Option(
        "--planner", help="YAML mapping of planner config changes for this flight, as a scenario's planner: "
                          "block (e.g. configs/planner/people.yaml)")] = None,
    walkers_keep_away: Annotated[float, typer.Option(
        min=0.0, help="people turn away from and slow down for the vehicle nearer than this [m] (the world's "
                      "keep_away_m); 0: they never notice it, the hardest case")] = 0.0,
) -> None:
    """Soak: a long lock-step flight among people with changing goals; checks memory, deadlines, log, safety."""
    changes: dict[str, Any] | None = None
    if planner_file is not None:
        import yaml

        from mavp.schema import ConfigError
        try:
            changes = yaml.safe_load(planner_file.read_text()) or {}
        except (OSError, yaml.YAMLError) as exc:
            raise ConfigError(f"{planner_file}: {exc}") from exc
        if not isinstance(changes, dict):
            raise ConfigError(f"{planner_file}: expected a mapping of planner config fields")
    r = run_soak(out, duration, people, goal_period, seed, wall_field=wall_field, planner_changes=changes,
                 walkers_keep_away_m=walkers_keep_away)
    print(json.dumps(jsonable({k: r[k] for k in ("duration_s", "goals_accepted", "collisions", "rss_mb",
                                                  "deadline_miss_pct", "log", "verdicts", "wall_time_s")}),
                     indent=1))
    if json_path is not None:
        json_path.write_text(json.dumps(jsonable(r), indent=2))
    if not all(r["verdicts"].values()):
        raise typer.Exit(1)
