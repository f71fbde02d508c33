"""What a scenario expects of its flight (a fault scenario's ``expect:`` block, SAFETY.md), and the check.

A flight meets its expectation when every item holds; :func:`check` returns one :class:`Check` per item
(name, expected, observed, ok), so a report can show which failed and why. Items::

    expect:
      ends: landed          # landed | flying: the vehicle's last truth height below 5 cm, or not; null: either
      reached_goal: true    # metrics.json's reached_goal; null: either
      collisions: 0         # no contact (truth); always checked
      workspace_breach: false  # false: none allowed (truth); true: one must happen (the push fault's own);
                               # null: either
      events: [[->hold, mocap stale], [->land, mocap stale]]  # each: some onboard event holds all its words
      no_events: [[->land, geofence]]                          # each: no onboard event holds all its words
      in_order: true        # the ``events`` occur in the order given (their first occurrences)
      deadline_misses_at_least: 10   # the onboard loop's count; null: not checked

The onboard events are ``/events`` of every ``onboard*.mcap`` in the run (a restarted process writes
``onboard-restart1.mcap``), in time order.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from pydantic import Field

from mavp.schema import StrictModel

LANDED_BELOW_M = 0.05  # a last truth height below this is on the ground


class Expectation(StrictModel):
    ends: Literal["landed", "flying"] | None = Field(None, description="how the vehicle ends; null: either")
    reached_goal: bool | None = Field(None, description="metrics.json reached_goal; null: either")
    workspace_breach: bool | None = Field(
        False, description="false: no truth workspace breach; true: at least one (a fault that pushes the "
                           "vehicle out); null: either")
    events: tuple[tuple[str, ...], ...] = Field((), description="each: some onboard event contains all these words")
    no_events: tuple[tuple[str, ...], ...] = Field((), description="each: no onboard event contains all of these")
    in_order: bool = Field(False, description="the events' first occurrences come in the order listed")
    deadline_misses_at_least: int | None = Field(None, ge=0, description="onboard deadline misses at least this")


@dataclass(frozen=True)
class Check:
    name: str
    expected: str
    observed: str
    ok: bool


def onboard_events(run_dir: Path) -> list[str]:
    """The texts of ``/events`` in every onboard log of the run, in time order."""
    from mavp.flightlog import read_records

    timed: list[tuple[float, str]] = []
    for log in sorted(Path(run_dir).glob("onboard*.mcap")):
        for r in read_records(log, topics={"/events"}):
            if r.data and "text" in r.data:
                timed.append((float(r.data.get("t_s") or 0.0), str(r.data["text"])))
    return [t for _, t in sorted(timed, key=lambda e: e[0])]


def _first(texts: list[str], words: tuple[str, ...]) -> int | None:
    return next((i for i, t in enumerate(texts) if all(w in t for w in words)), None)


def check(exp: Expectation, run_dir: Path, metrics: dict[str, Any]) -> list[Check]:
    """Each item of ``exp`` checked against the run's metrics, truth record and onboard logs."""
    out: list[Check] = []
    outcome = str(metrics.get("outcome", ""))
    out.append(Check("run", "completed (no process failed)", outcome or "?", not outcome.startswith("aborted")))
    col = metrics.get("collisions")
    out.append(Check("collisions", "0", "unknown (no truth record)" if col is None else str(col), col == 0))
    breaches = metrics.get("workspace_breaches")
    if exp.workspace_breach is not None:
        want = "at least 1" if exp.workspace_breach else "0"
        ok = breaches is not None and (breaches >= 1 if exp.workspace_breach else breaches == 0)
        out.append(Check("workspace breaches", want, "unknown" if breaches is None else str(breaches), ok))
    if exp.ends is not None:
        truth_path = Path(run_dir) / "truth.json"
        z = None
        if truth_path.exists():
            final = json.loads(truth_path.read_text()).get("final") or {}
            pos = final.get("pos_enu_m")
            z = float(pos[2]) if pos is not None else None
        ends = None if z is None else ("landed" if z < LANDED_BELOW_M else "flying")
        out.append(Check("ends", exp.ends, "unknown" if z is None else f"{ends} (z = {z:.2f} m)", ends == exp.ends))
    if exp.reached_goal is not None:
        got = bool(metrics.get("reached_goal"))
        out.append(Check("reached goal", str(exp.reached_goal).lower(), str(got).lower(), got == exp.reached_goal))
    texts = onboard_events(run_dir) if exp.events or exp.no_events else []
    firsts: list[int] = []
    for words in exp.events:
        i = _first(texts, words)
        out.append(Check("event", " & ".join(words), texts[i] if i is not None else "none", i is not None))
        if i is not None:
            firsts.append(i)
    if exp.in_order and len(exp.events) > 1:
        ordered = len(firsts) == len(exp.events) and firsts == sorted(firsts)
        out.append(Check("event order", " then ".join(" & ".join(w) for w in exp.events),
                         "in order" if ordered else "not in order (or missing)", ordered))
    for words in exp.no_events:
        i = _first(texts, words)
        out.append(Check("no event", " & ".join(words), texts[i] if i is not None else "none", i is None))
    if exp.deadline_misses_at_least is not None:
        n = int((metrics.get("loop") or {}).get("deadline_misses") or 0)
        out.append(Check("deadline misses", f">= {exp.deadline_misses_at_least}", str(n),
                         n >= exp.deadline_misses_at_least))
    return out
