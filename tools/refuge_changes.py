"""How often the refuge (onboard/planner/refuge.py) changes its mind over a flight, from an onboard log::

    .venv/bin/python -m tools.refuge_changes RUN_DIR/onboard.mcap [...]

Reads ``/onboard/cycle``'s plan messages (the planner names the refuge it flies on every cycle:
", refuge (x, y) from <person>") and prints per log: the cycles with a plan, the share flown for a refuge, how
often a refuge began, how many of those began one cycle after the last was left, how often its spot moved
without a break, and how often by more than 1 m. Session 23 (``docs/evaluation.md``): among two people on the
mismatched plant a refuge began 96-136 times in 150 s, 30-51 of them one cycle after the last.
"""

from __future__ import annotations

import itertools
import math
import re
import sys
from pathlib import Path
from typing import Any

from mavp.flightlog import read_records

REFUGE_NOTE = re.compile(r"refuge \((-?[\d.]+), (-?[\d.]+)\) from ")


def refuge_changes(log_path: str | Path) -> dict[str, Any]:
    """The counts above for one onboard log (cycles without a plan are skipped)."""
    seq: list[tuple[float, float] | None] = []
    for rec in read_records(log_path, topics={"/onboard/cycle"}):
        plan = (rec.data or {}).get("plan")
        if not plan:
            continue
        m = REFUGE_NOTE.search(plan.get("message") or "")
        seq.append((float(m.group(1)), float(m.group(2))) if m else None)
    pairs = list(itertools.pairwise(seq))
    moves = [math.dist(a, b) for a, b in pairs if a is not None and b is not None and a != b]
    return {
        "cycles": len(seq),
        "refuge_share": sum(r is not None for r in seq) / len(seq) if seq else 0.0,
        "starts": sum(a is None and b is not None for a, b in pairs) + int(bool(seq) and seq[0] is not None),
        "restarts_after_one_cycle": sum(a is not None and b is None and c is not None
                                        for a, b, c in zip(seq, seq[1:], seq[2:], strict=False)),
        "moves": len(moves),
        "moves_over_1m": sum(d > 1.0 for d in moves),
    }


if __name__ == "__main__":
    for arg in sys.argv[1:]:
        c = refuge_changes(arg)
        print(f"{arg}: {c['cycles']} cycles, refuge {c['refuge_share']:.0%}, began {c['starts']} times "
              f"({c['restarts_after_one_cycle']} one cycle after the last), moved {c['moves']} times "
              f"({c['moves_over_1m']} by more than 1 m)")
