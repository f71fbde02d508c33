"""``python -m tools.avoidable``, the oracle that asks whether a run's first contact with a mover was avoidable,
on synthetic run directories: a vehicle that held still while a walker came at it from 2.5 m (a way out exists)
and one that a walker reached 0.1 s into the mission (none does)."""

from __future__ import annotations

import json
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[2]
WS = {"min_m": [-3.0, -1.5, 0.0], "max_m": [3.0, 1.5, 2.6]}
DT = 0.02


def _run_dir(root: Path, hover: list[float], mover_start: list[float], mover_vel: list[float], t_contact: float,
             t_end: float = 4.0, path: Callable[[float], list[float]] | None = None) -> Path:
    """A flight that hovered at ``hover`` from t = 0 (the mission start) while one mover walked at constant
    velocity (or along ``path(t)``); the contact event at ``t_contact`` as the simulator would have recorded it."""
    d = root / "run"
    (d / "config").mkdir(parents=True)
    t = np.arange(0.0, t_end, DT)
    c0, v = np.array(mover_start), np.array(mover_vel)
    traj = [{"t_s": float(ti), "pos_enu_m": hover, "vel_enu_m_s": [0.0, 0.0, 0.0],
             "payload_pos_enu_m": [hover[0], hover[1], hover[2] - 0.77], "u": [0.0, 0.0, 0.0],
             "obstacles": {"walker": path(float(ti)) if path else (c0 + v * ti).tolist()}} for ti in t]
    (d / "truth.json").write_text(json.dumps({"trajectory": traj}))
    (d / "metrics.json").write_text(json.dumps({
        "mission_start_s": 0.0, "mission_end_s": float(t[-1]), "goal_enu_m": hover,
        "collision_events": [{"t_s": t_contact, "body": "quad", "obstacle": "walker", "kind": "constant_velocity",
                              "min_clearance_m": -0.01}]}))
    walker = {"name": "walker", "kind": "constant_velocity", "size_m": [0.5, 0.5, 1.8]}
    (d / "config" / "bridge.yaml").write_text(yaml.safe_dump(
        {"vehicle": "bebop2", "fidelity": {}, "world": {"workspace": WS, "obstacles": [walker]}}))
    room = {"min_enu_m": WS["min_m"], "max_enu_m": WS["max_m"]}
    (d / "config" / "onboard.yaml").write_text(yaml.safe_dump(
        {"vehicle": "bebop2", "planner_overrides": {"horizon": 18, "dt_s": 0.05, "workspace": room}}))
    return d


def _oracle(d: Path, *args: str) -> str:
    return subprocess.run([sys.executable, "-m", "tools.avoidable", str(d), "--horizon-s", "2.0", *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=600, check=True).stdout


def test_a_walker_seen_coming_two_seconds_ahead_could_have_been_avoided(tmp_path: Path) -> None:
    # centres 0.4 m apart (half the cuboid, 0.25, plus the quadrotor's 0.15) 2.1 s after the walker set off
    d = _run_dir(tmp_path, [0.0, 0.0, 1.0], [2.5, 0.0, 0.9], [-1.0, 0.0, 0.0], t_contact=2.1)
    out = _oracle(d, "--lookback-s", "2.0")
    assert "quad touched walker at 2.10 s into the mission" in out
    line = next(s for s in out.splitlines() if "before" in s)
    assert "avoidable" in line and "no way found" not in line
    assert "prediction error 0.0 cm" in line          # constant velocity, far from the walls: predicted exactly


def test_a_walker_already_at_the_vehicle_leaves_no_way_out(tmp_path: Path) -> None:
    # the walker's centre 0.5 m away, coming at 1 m/s: 10 cm of clearance, gone after 0.1 s, while the tilt limit
    # moves the vehicle about a centimetre in that time
    d = _run_dir(tmp_path, [0.0, 0.0, 1.0], [0.5, 0.0, 0.9], [-1.0, 0.0, 0.0], t_contact=0.1)
    out = _oracle(d, "--lookback-s", "1.0", "2.0")
    lines = [s for s in out.splitlines() if "before" in s]
    assert len(lines) == 1                               # both look-backs clip to the mission start: one solve
    assert "no way found" in lines[0] and "0.02 s into the mission" in lines[0]   # the first sample after it
    assert "prediction error 0.0 cm" in lines[0]


def test_a_run_without_contact_or_exit_is_said_so(tmp_path: Path) -> None:
    d = _run_dir(tmp_path, [0.0, 0.0, 1.0], [2.5, 1.0, 0.9], [0.0, 0.0, 0.0], t_contact=0.0)
    m = json.loads((d / "metrics.json").read_text())
    m["collision_events"] = []
    (d / "metrics.json").write_text(json.dumps(m))
    assert "no contact with a mover and no workspace exit in the mission" in _oracle(d)


def test_a_movers_velocity_is_not_taken_across_its_turn_at_a_wall(tmp_path: Path) -> None:
    from tools.avoidable import load_run, mover_estimates

    # at 1 m/s into the west wall, its footprint meeting it (x = -2.75) at t = 0.51 s, between two samples
    d = _run_dir(tmp_path, [0.0, 0.0, 1.0], [0.0, 0.0, 0.9], [0.0, 0.0, 0.0], t_contact=3.0,
                 path=lambda t: [-2.75 + abs(t - 0.51), 0.0, 0.9])
    run = load_run(d)
    i = int(np.argmin(np.abs(run.t - 0.52)))      # the step back from here straddles the turn: 0 m in 0.02 s
    (ob,) = mover_estimates(run, i)
    assert ob.vel_enu_m_s == pytest.approx([1.0, 0.0, 0.0], abs=1e-6)   # walking back out, at its speed
