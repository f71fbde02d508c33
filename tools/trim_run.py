"""A run directory cut down to what ``tools.avoidable_loop`` replays: the seconds around its first miss::

    .venv/bin/python -m tools.trim_run RUN_DIR OUT_DIR [--before-s 4.6] [--after-s 1.2]

Keeps ``config/bridge.yaml`` and ``config/onboard.yaml``, the truth samples from ``--before-s`` before the first
contact with a mover (else the first workspace exit) to ``--after-s`` after it, plus the sample at the mission start
(eq 28's p_start), rounded to 10 um, and of ``metrics.json`` the fields the replay reads. From an onboard log
(``onboard.mcap``), the point goals flown from the last before the kept samples to their end, each with where
the flight for it began (the planner's eq 28 p_start), as ``goals_flown``: a ``mavp soak`` changes its goal.
A 2 s replay needs 2.1 s of samples before its start (the input model's states are rebuilt from the commands of
the 2 s before), so ``--before-s`` is at least the replay's ``--lookback-s`` plus 2.1 s. The logs, plots and reports
are left behind: the result is a regression case of a few hundred kB (``tests/eval/data/misses``).
"""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path
from typing import Any

from onboard.model.layout import POS
from tools.avoidable import first_event, load_run

METRICS_KEPT = ("scenario", "seed", "collision_events", "collisions", "workspace_breaches", "mission_start_s",
                "mission_end_s", "bridge_mission_start_s", "goal_enu_m")


def _rounded(v: Any) -> Any:
    if isinstance(v, float):
        return round(v, 5)
    if isinstance(v, list):
        return [_rounded(x) for x in v]
    if isinstance(v, dict):
        return {k: _rounded(x) for k, x in v.items()}
    return v


def trim(run_dir: Path, out_dir: Path, before_s: float, after_s: float) -> str:
    """Write the cut-down copy; returns what the first miss was and when (mission time)."""
    metrics = json.loads((run_dir / "metrics.json").read_text())
    run = load_run(run_dir)
    ev = first_event(run, metrics)
    if ev is None:
        raise SystemExit(f"{run_dir}: no contact with a mover and no workspace exit in the mission")
    t_e, what = ev
    samples = json.loads((run_dir / "truth.json").read_text())["trajectory"]
    t0 = run.mission_start_s
    first = next(r for r in samples if r["t_s"] >= t0)
    keep = [r for r in samples if r is first or t_e - before_s <= r["t_s"] <= t_e + after_s]
    (out_dir / "config").mkdir(parents=True, exist_ok=True)
    for name in ("bridge.yaml", "onboard.yaml"):
        shutil.copy(run_dir / "config" / name, out_dir / "config" / name)
    (out_dir / "truth.json").write_text(json.dumps({"trajectory": _rounded(keep)}, separators=(",", ":")))
    kept = {k: metrics.get(k) for k in METRICS_KEPT}
    flown = goals_flown(run_dir / "onboard.mcap", t_e - before_s, t_e + after_s)
    if flown:
        kept["goals_flown"] = flown
    (out_dir / "metrics.json").write_text(json.dumps(kept, indent=1) + "\n")
    return f"{what} at {t_e - t0:.2f} s; {len(keep)} samples kept"


def goals_flown(log_path: Path, t_from: float, t_to: float) -> list[list[Any]]:
    """[t_s, goal, start] of each point goal an onboard log's cycles flew from the one in force at ``t_from`` to
    ``t_to``: when it was first flown, and the estimated position then (where the planner's eq 28 p_start is
    taken); [] without a log."""
    if not log_path.is_file():
        return []
    from mavp.flightlog import read_records

    out: list[list[Any]] = []
    for rec in read_records(log_path, topics={"/onboard/cycle"}):
        d = rec.data or {}
        t, g, est = d.get("t_s"), d.get("goal_enu_m"), (d.get("estimate") or {}).get("x")
        if t is None or g is None or est is None:
            continue
        if t > t_to:
            break
        if not out or g != out[-1][1]:
            if t <= t_from:
                out.clear()  # only the one in force at t_from is kept of those before
            out.append([t, g, list(est[POS])])
    return out


def main() -> None:
    cli = argparse.ArgumentParser(prog="python -m tools.trim_run", description=__doc__.split("::")[0])
    cli.add_argument("run", type=Path)
    cli.add_argument("out", type=Path)
    cli.add_argument("--before-s", type=float, default=4.6)
    cli.add_argument("--after-s", type=float, default=1.2)
    a = cli.parse_args()
    print(f"{a.out}: {trim(a.run, a.out, a.before_s, a.after_s)}")


if __name__ == "__main__":
    main()
