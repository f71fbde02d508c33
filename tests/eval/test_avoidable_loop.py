"""``python -m tools.avoidable_loop``, the closed-loop replay of a run's last seconds before a miss with another
solver, on the synthetic run directories of ``test_avoidable``: a lone walker seen 2 s ahead is avoided by the
flown planner and by the converged one; a walker already at the vehicle at the mission start is not; a moment
asked for is scored by the distance to S_o; a moving goal moves as it did in flight."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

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


def test_a_moment_asked_for_is_replayed_and_scored_by_the_distance_to_s_o(tmp_path: Path) -> None:
    # a still walker level with the hover, 2 m east: the quadrotor's distance to its S_o (semi-axis sqrt(3)/2 x 0.5
    # + beta_o 0.2 = 0.633 m) is 2 - 0.633 = 1.367 m, in the flight and in a replay that holds the hover
    d = _run_dir(tmp_path, [0.0, 0.0, 1.0], [2.0, 0.0, 1.0], [0.0, 0.0, 0.0], t_contact=0.0)
    m = json.loads((d / "metrics.json").read_text())
    m["collision_events"] = []
    (d / "metrics.json").write_text(json.dumps(m))
    out = _replay(d, "--lookback-s", "1.0", "--after-s", "0.5", "--solver", "rti", "--at-s", "2.0")
    assert "the moment asked for at 2.00 s" in out and "from 1.00 s" in out and "30 periods" in out
    replayed = float(out.split("least distance to S_o ")[1].split(" cm")[0])
    flown = float(out.split(", flown ")[1].split(" cm")[0])
    assert flown == pytest.approx(136.7, abs=0.05)
    assert replayed == pytest.approx(136.7, abs=1.0)        # the hover held to a centimetre
    late = subprocess.run([sys.executable, "-m", "tools.avoidable_loop", str(d), "--at-s", "9.0"], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)
    assert late.returncode != 0 and "outside the recorded flight" in late.stderr and "Traceback" not in late.stderr


def test_a_moving_goal_moves_as_the_onboard_process_moved_it(tmp_path: Path) -> None:
    from groundstation.goals import EllipseProgram
    from tools.avoidable import load_run

    d = _run_dir(tmp_path, [1.6, 0.0, 1.4], [-2.0, 1.0, 0.9], [0.0, 0.0, 0.0], t_contact=0.0)
    ellipse = {"kind": "ellipse", "semi_axes_m": [1.6, 0.4], "height_m": 1.4, "period_s": 8.0}
    (d / "config" / "ground.yaml").write_text(yaml.safe_dump({"goal": ellipse}))
    run = load_run(d)
    orbit = EllipseProgram((0.0, 0.0), (1.6, 0.4), 1.4, 8.0).orbit
    assert run.orbit == orbit
    # it waits at its start until the first cycle after the mission start (t = 0, one 0.05 s period), then moves
    assert np.allclose(run.goal_at(0.0), [1.6, 0.0, 1.4]) and np.allclose(run.goal_at(0.05), [1.6, 0.0, 1.4])
    assert np.allclose(run.goal_at(2.05), orbit.position(2.0))
    assert np.allclose(run.goal_at(2.05), [0.0, 0.4, 1.4], atol=1e-9)   # a quarter lap, anticlockwise: north
    (d / "config" / "ground.yaml").unlink()
    assert load_run(d).orbit is None and np.allclose(load_run(d).goal_at(2.0), [1.6, 0.0, 1.4])


def test_a_trimmed_soak_run_keeps_the_goals_flown_and_where_each_flight_began(tmp_path: Path) -> None:
    # a run whose goal changed in flight (mavp soak): trim_run reads the goals and eq 28's p_start of each from the
    # onboard log (a real MCAP file), and the replay's goal and p_start follow them
    from mavp.flightlog import FlightLog
    from tools.avoidable import load_run
    from tools.trim_run import trim

    d = _run_dir(tmp_path, [0.0, 0.0, 1.0], [2.0, 0.0, 1.0], [0.0, 0.0, 0.0], t_contact=3.0)
    log = FlightLog(d / "onboard.mcap", "onboard")
    goals = {0.0: [1.0, 0.0, 1.0], 1.0: [-1.0, 0.5, 1.2], 2.5: [2.0, -0.5, 1.5]}
    g = None
    for k in range(80):                                   # 20 Hz over 4 s; the estimate drifts east 0.1 m/s
        t = k * 0.05
        g = goals.get(round(t, 2), g)
        x = [0.0] * 16
        x[6:9] = [0.1 * t, 0.0, 1.0]
        log.record("/onboard/cycle", {"t_s": t, "goal_enu_m": g, "estimate": {"x": x}})
    log.close()
    out = tmp_path / "cut"
    trim(d, out, before_s=1.5, after_s=0.5)              # keeps 1.5 .. 3.5 s: the goal of 1.0 s is in force at 1.5
    m = json.loads((out / "metrics.json").read_text())
    assert [[f[0], f[1]] for f in m["goals_flown"]] == [[1.0, goals[1.0]], [2.5, goals[2.5]]]
    np.testing.assert_allclose([f[2] for f in m["goals_flown"]], [[0.1, 0.0, 1.0], [0.25, 0.0, 1.0]])
    run = load_run(out)
    assert np.allclose(run.goal_at(2.0), goals[1.0]) and np.allclose(run.start_at(2.0), [0.1, 0.0, 1.0])
    assert np.allclose(run.goal_at(3.0), goals[2.5]) and np.allclose(run.start_at(3.0), [0.25, 0.0, 1.0])
    plain = load_run(d)                                  # untrimmed, no goals_flown: the run's goal, the mission start
    assert plain.goals_flown == () and np.allclose(plain.goal_at(3.0), [0.0, 0.0, 1.0])
    assert np.allclose(plain.start_at(3.0), [0.0, 0.0, 1.0])
