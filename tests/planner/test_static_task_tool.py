"""``python -m tools.static_task`` (the in-process look at Table IV's tasks): timing a point goal between
control periods with ``--substeps`` agrees with timing it once a period, and ``--start-dz-m`` moves the start."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _time_to_goal(*args: str) -> tuple[float, str]:
    out = subprocess.run([sys.executable, "-m", "tools.static_task", "simple_task", *args], cwd=ROOT,
                         capture_output=True, text=True, timeout=300, check=True).stdout
    m = re.search(r"time to goal ([0-9.]+) s", out)
    assert m, out
    return float(m.group(1)), out


def test_substeps_time_the_goal_within_one_period_of_the_period_clock() -> None:
    coarse, _ = _time_to_goal()
    fine, out = _time_to_goal("--substeps", "10")
    assert "substeps 10" in out and re.search(r"time to goal \d\.\d{3} s", out)   # timed to 5 ms
    assert abs(fine - coarse) <= 0.05 + 1e-9            # the same flight, the crossing found within the period
    assert 2.0 < fine < 3.0                              # Table IV's simple task (thesis 2.65 s)
    higher, out = _time_to_goal("--substeps", "10", "--start-dz-m", "0.3")
    assert "start +0.3 m" in out and higher != fine      # a start 0.3 m up is another flight


def test_a_substep_count_below_one_is_refused() -> None:
    r = subprocess.run([sys.executable, "-m", "tools.static_task", "simple_task", "--substeps", "0"], cwd=ROOT,
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "--substeps must be at least 1" in r.stderr
