"""``python -m tools.avoidable_loop``, the closed-loop replay of a run's last seconds before a miss with another
solver, on the synthetic run directories of ``test_avoidable``: a lone walker seen 2 s ahead is avoided by the
flown planner and by the converged one; a walker already at the vehicle at the mission start is not."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from tests.eval.test_avoidable import ROOT, _run_dir


def _replay(d: Path, *args: str) -> str:
    return subprocess.run([sys.executable, "-m", "tools.avoidable_loop", str(d), *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=900, check=True).stdout


@pytest.mark.parametrize("solver", [["--solver", "rti"], ["--solver", "ipopt", "--starts", "2", "--choose", "outcome"]])
def test_a_walker_seen_two_seconds_ahead_is_flown_round(tmp_path: Path, solver: list[str]) -> None:
    d = _run_dir(tmp_path, [0.0, 0.0, 1.0], [2.5, 0.0, 0.9], [-1.0, 0.0, 0.0], t_contact=2.1)
    out = _replay(d, "--lookback-s", "2.0", "--after-s", "1.0", *solver)
    assert "quad touched walker at 2.10 s" in out
    assert "AVOIDED" in out and "first contact -" in out and "first exit -" in out
    assert "from 0.10 s" in out and "N = 18" in out
    assert "60 periods" in out or "59 periods" in out      # 3 s at 0.05 s, up to the recorded flight's end


def test_a_walker_at_the_vehicle_at_the_start_is_not(tmp_path: Path) -> None:
    d = _run_dir(tmp_path, [0.0, 0.0, 1.0], [0.5, 0.0, 0.9], [-1.0, 0.0, 0.0], t_contact=0.1)
    out = _replay(d, "--lookback-s", "2.0", "--after-s", "0.5", "--solver", "ipopt")
    assert "missed" in out and "AVOIDED" not in out
    first = float(out.split("first contact ")[1].split(" s")[0])
    assert 0.0 < first <= 0.15                             # clearance 10 cm, closing at 1 m/s


def test_a_planner_change_on_top_of_the_runs_is_flown_and_a_malformed_one_refused(tmp_path: Path) -> None:
    d = _run_dir(tmp_path, [0.0, 0.0, 1.0], [2.5, 0.0, 0.9], [-1.0, 0.0, 0.0], t_contact=2.1)
    out = _replay(d, "--lookback-s", "0.5", "--after-s", "0.2", "--solver", "rti", "--set", "horizon=10",
                  "--set", "refuge.enabled=false")
    assert "N = 10 " in out and "14 periods" in out       # 0.7 s at 0.05 s
    bad = subprocess.run([sys.executable, "-m", "tools.avoidable_loop", str(d), "--set", "horizon"], cwd=ROOT,
                         capture_output=True, text=True, timeout=300)
    assert bad.returncode != 0 and "expected SECTION.KEY=VALUE" in bad.stderr
    typo = subprocess.run([sys.executable, "-m", "tools.avoidable_loop", str(d), "--set", "refuge.enabeld=false"],
                          cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert typo.returncode != 0 and "--set:" in typo.stderr and "did you mean 'enabled'" in typo.stderr
    assert "Traceback" not in typo.stderr
