"""Aggregate a campaign's runs (``runs/<case>/<variant>/seed<NN>/{run,metrics,eval}.json``) into tables.

A *row* is one run, flattened (:func:`load_rows`); a *group* is one (case, variant) with its statistics
(:func:`summarise`). Missing numbers (a run that never reached its goal: ``time_to_goal_s`` null) are
skipped in means and medians and counted: ``reached`` says how many runs of a group got there.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np


def _num(v: Any) -> float | None:
    return float(v) if isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) else None


def _min_none(*vals: Any) -> float | None:
    xs = [x for x in (_num(v) for v in vals) if x is not None]
    return min(xs) if xs else None


def passes_succeeded(passes: Sequence[dict[str, Any]], asked: int | None = None) -> int:
    """Of the ``asked`` passes of a run (thesis.PASSES_PER_RUN), how many succeeded: a crossing of the pass
    plane is one pass, at most ``asked`` count (a vehicle that overshoots and crosses back flies no extra
    pass), and every crossing with a contact, extra or not, takes one away."""
    from mavp.eval import thesis

    n = thesis.PASSES_PER_RUN if asked is None else asked
    contacts = sum(not p.get("success") for p in passes)
    return max(0, min(len(passes), n) - contacts)


def flatten(run: dict[str, Any], metrics: dict[str, Any], ev: dict[str, Any]) -> dict[str, Any]:
    """One run as a flat row of the numbers the tables and figures use."""
    cl = metrics.get("min_clearance_m") or {}
    people = _min_none(*((cl.get(b) or {}).get("people") for b in ("quad", "payload", "cable")))
    static = _min_none(*((cl.get(b) or {}).get("static") for b in ("quad", "payload", "cable")))
    planner, loop = metrics.get("planner") or {}, metrics.get("loop") or {}
    passes = ev.get("passes")
    outcome = str(metrics.get("outcome", ""))
    return {
        "case": run.get("case", "base"), **dict(run.get("case_values") or {}),
        "variant": run.get("variant", "nominal"), "seed": run.get("seed", metrics.get("seed")),
        "outcome": outcome, "completed": outcome == "completed",
        "reached_goal": bool(metrics.get("reached_goal")), "time_to_goal_s": _num(metrics.get("time_to_goal_s")),
        "time_to_goal_from_start_s": _num(ev.get("time_to_goal_from_start_s")),
        # None: unknown (the run wrote no truth record); counted as collided by collided()
        "collisions": None if metrics.get("collisions") is None else int(metrics["collisions"]),
        "workspace_breaches": int(metrics.get("workspace_breaches") or 0),
        "workspace_exits": int(ev.get("workspace_exits") or 0),
        "min_clearance_people_m": people, "min_clearance_static_m": static,
        "min_ellipsoid_distance_m": _num(ev.get("min_ellipsoid_distance_m")),
        "solve_median_ms": _num(planner.get("median_ms")), "solve_p99_ms": _num(planner.get("p99_ms")),
        "solve_max_ms": _num(planner.get("max_ms")), "planner_failures": int(planner.get("failures") or 0),
        "loop_median_ms": _num(loop.get("median_ms")), "loop_p99_ms": _num(loop.get("p99_ms")),
        "swing_max_deg": _num(ev.get("swing_max_deg")), "pitch_max_deg": _num(ev.get("pitch_max_deg")),
        "roll_max_deg": _num(ev.get("roll_max_deg")), "final_distance_m": _num(ev.get("final_distance_m")),
        "longest_stall_s": _num(ev.get("longest_stall_s")),
        "command_reversals_per_s": _num(ev.get("command_reversals_per_s")),
        "close_approaches": ev.get("close_approaches"),
        "failsafes": len(metrics.get("failsafes") or []),
        "passes": passes, "series": ev.get("series"), "series_loop": ev.get("series_loop"),
        "passes_total": len(passes) if passes is not None else None,
        "passes_ok": sum(bool(p.get("success")) for p in passes) if passes is not None else None,
        "passes_succeeded": passes_succeeded(passes) if passes is not None else None,
        "wall_time_s": _num(metrics.get("wall_time_s")), "mission_s": _num(ev.get("mission_s")),
    }


def load_rows(out_dir: Path) -> list[dict[str, Any]]:
    """Every finished run under ``out_dir/runs`` as a row (runs without metrics.json are skipped)."""
    rows = []
    for mpath in sorted(Path(out_dir).glob("runs/*/*/seed*/metrics.json")):
        d = mpath.parent
        try:
            metrics = json.loads(mpath.read_text())
        except ValueError:
            continue
        run = json.loads((d / "run.json").read_text()) if (d / "run.json").exists() else {
            "case": d.parent.parent.name, "variant": d.parent.name, "seed": metrics.get("seed")}
        ev = json.loads((d / "eval.json").read_text()) if (d / "eval.json").exists() else {}
        rows.append(flatten(run, metrics, ev))
    return rows


@dataclass
class Group:
    case: str
    variant: str
    values: dict[str, Any]
    rows: list[dict[str, Any]] = field(default_factory=list)

    def col(self, key: str) -> list[float]:
        return [v for v in (_num(r.get(key)) for r in self.rows) if v is not None]

    def mean(self, key: str) -> float | None:
        c = self.col(key)
        return float(np.mean(c)) if c else None

    def median(self, key: str) -> float | None:
        c = self.col(key)
        return float(np.median(c)) if c else None

    def min(self, key: str) -> float | None:
        c = self.col(key)
        return float(np.min(c)) if c else None

    def max(self, key: str) -> float | None:
        c = self.col(key)
        return float(np.max(c)) if c else None

    def total(self, key: str) -> int:
        return int(sum(int(r.get(key) or 0) for r in self.rows))

    def count(self, key: str) -> int:
        return sum(bool(r.get(key)) for r in self.rows)

    @property
    def n(self) -> int:
        return len(self.rows)


def group_rows(rows: Iterable[dict[str, Any]], axis_names: Sequence[str] = ()) -> list[Group]:
    """Rows grouped by (case, variant), in first-seen order of the cases, nominal before mismatch."""
    groups: dict[tuple[str, str], Group] = {}
    for r in rows:
        k = (r["case"], r["variant"])
        if k not in groups:
            groups[k] = Group(r["case"], r["variant"], {a: r.get(a) for a in axis_names})
        groups[k].rows.append(r)
    order = {"nominal": 0, "mismatch": 1}
    return sorted(groups.values(), key=lambda g: (order.get(g.variant, 9), _sort_key(g.values), g.case))


def _sort_key(values: dict[str, Any]) -> tuple[Any, ...]:
    return tuple((0, v) if isinstance(v, int | float) and not isinstance(v, bool) else (1, str(v))
                 for v in values.values())


def collided(row: dict[str, Any]) -> bool:
    """The run touched something, or cannot say it did not (no truth record)."""
    return row.get("collisions") is None or row["collisions"] > 0


def summarise(g: Group) -> dict[str, Any]:
    """The standard statistics of one group (JSON-ready)."""
    return {
        "case": g.case, "variant": g.variant, **g.values, "runs": g.n,
        "completed": g.count("completed"), "reached": g.count("reached_goal"),
        "aborted": sum(str(r["outcome"]).startswith("aborted") for r in g.rows),
        "runs_with_collision": sum(collided(r) for r in g.rows),
        "collisions": g.total("collisions"),
        "runs_with_workspace_exit": sum(r["workspace_exits"] > 0 for r in g.rows),
        "workspace_breaches": g.total("workspace_breaches"),
        "time_to_goal_mean_s": g.mean("time_to_goal_s"), "time_to_goal_median_s": g.median("time_to_goal_s"),
        "time_to_goal_max_s": g.max("time_to_goal_s"),
        "solve_median_ms": g.median("solve_median_ms"), "solve_p99_ms": g.max("solve_p99_ms"),
        "loop_median_ms": g.median("loop_median_ms"),
        "min_clearance_people_m": g.min("min_clearance_people_m"),
        "min_clearance_static_m": g.min("min_clearance_static_m"),
        "min_ellipsoid_distance_m": g.min("min_ellipsoid_distance_m"),
        "swing_max_deg": g.max("swing_max_deg"), "pitch_max_deg": g.max("pitch_max_deg"),
        "roll_max_deg": g.max("roll_max_deg"), "final_distance_max_m": g.max("final_distance_m"),
        "planner_failures": g.total("planner_failures"),
        "passes_total": g.total("passes_total"), "passes_ok": g.total("passes_ok"),
        "passes_succeeded": g.total("passes_succeeded"),
        "wall_time_mean_s": g.mean("wall_time_s"),
    }


def fmt(v: Any, nd: int = 2) -> str:
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.{nd}f}"
    return str(v)


def markdown_table(rows: Sequence[dict[str, Any]], columns: Sequence[tuple[str, str]], nd: int = 2) -> str:
    """A markdown table: ``columns`` = (key, header)."""
    head = "| " + " | ".join(h for _, h in columns) + " |"
    sep = "| " + " | ".join("---" for _ in columns) + " |"
    body = ["| " + " | ".join(fmt(r.get(k), nd) for k, _ in columns) + " |" for r in rows]
    return "\n".join([head, sep, *body])
