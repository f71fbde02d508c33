"""The scout (``planner.scout``) on recorded misses among movers (``tests/eval/data/misses``), replayed closed-loop
by ``python -m tools.avoidable_loop``: from 2 s before, the planner without it misses again as flown, with it the
vehicle stays in the room and clear of every mover; and from 4 s before a contact in a corner, a scout that looks
3 s ahead misses again, today's (4.5 s) does not."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
MISSES = Path(__file__).parent / "data" / "misses"


def _replay(d: Path, *args: str) -> tuple[float, float]:
    """(least clearance to a mover [cm], how far out of the room [cm]) of the replay."""
    out = subprocess.run([sys.executable, "-m", "tools.avoidable_loop", str(d), "--solver", "rti", *args], cwd=ROOT,
                         capture_output=True, text=True, timeout=900, check=True).stdout
    m = re.search(r"least clearance ([+-][\d.]+) cm.*?; ([\d.]+) cm out", out)
    assert m is not None, out
    return float(m.group(1)), float(m.group(2))


@pytest.mark.parametrize(("case", "miss"), [("movers8_nominal_seed05", "exit"), ("movers6_mismatch_seed02", "contact")])
def test_the_scout_avoids_a_recorded_miss_the_planner_without_it_repeats(case: str, miss: str) -> None:
    d = MISSES / case
    clearance, out = _replay(d, "--set", "scout.enabled=false")   # the planner of then (bf1a18a)
    if miss == "exit":
        assert out > 10.0                 # as flown: 25.7 cm out of the room
    else:
        assert clearance < 0.0            # as flown: the quadrotor touched a mover
    clearance, out = _replay(d, "--set", "scout.enabled=true")
    assert clearance > 5.0 and out == 0.0


def test_the_scout_leaves_a_corner_a_mover_walks_into_where_a_3_s_search_waited() -> None:
    # 8 movers, nominal, seed 7 (flown on 9552739): the vehicle hovered in the south-west corner while mover5
    # walked into it at 0.36 m/s, then left along the south wall and met it (the quadrotor 3.8 cm into it).
    d = MISSES / "movers8_nominal_seed07"
    clearance, _ = _replay(d, "--lookback-s", "4", "--set", "scout.horizon=20")   # 20 x 0.15 s: 3 s ahead
    assert clearance < 0.0
    clearance, out = _replay(d, "--lookback-s", "4")                               # the default, 4.5 s ahead
    assert clearance > 5.0 and out == 0.0
