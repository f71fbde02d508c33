"""The ground-station commands: typer app in-process, and real subprocesses over loopback Zenoh."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

from typer.testing import CliRunner

from groundstation.cli import build_app
from mavp.mocaplog import read_mocap
from mavp.wire import GoalRequest, MocapPose, MocapSubscriber, encode, sim_mocap_key

from ._helpers import VEHICLE, StandInOnboard, wait_for

REPO = Path(__file__).resolve().parents[2]


def reject_high(req: object) -> tuple[bool, str]:
    if isinstance(req, GoalRequest) and req.pos_enu_m[2] > 2.0:
        return False, "above the ceiling"
    return True, ""


def test_goal_prints_accepted_or_rejected_and_sets_the_exit_code(hub, endpoint):
    onboard = StandInOnboard(hub, decide=reject_high)
    app, runner = build_app(), CliRunner()
    ok = runner.invoke(app, ["goal", "-1.5", "0", "1.2", "--vehicle", VEHICLE, "--connect", endpoint])
    assert ok.exit_code == 0, ok.output
    assert "goal (-1.5, 0, 1.2): accepted" in ok.output
    assert onboard.goals[-1].pos_enu_m == (-1.5, 0.0, 1.2)    # a negative coordinate is not an option
    bad = runner.invoke(app, ["goal", "0", "0", "2.5", "-v", VEHICLE, "-e", endpoint])
    assert bad.exit_code == 1 and "rejected: above the ceiling" in bad.output
    land = runner.invoke(app, ["land", "-v", VEHICLE, "-e", endpoint])
    assert land.exit_code == 0 and "land: accepted" in land.output
    assert onboard.commands[-1].command == "land"
    onboard.close()


def test_goal_with_nan_is_refused_and_a_goal_nobody_answers_times_out(endpoint):
    app, runner = build_app(), CliRunner()
    nan = runner.invoke(app, ["goal", "nan", "0", "1", "-e", endpoint])
    assert nan.exit_code == 2 and "non-finite" in nan.output
    lost = runner.invoke(app, ["takeoff", "-e", endpoint, "--timeout", "0.5"])
    assert lost.exit_code == 1 and "no onboard process answered mavp/mavp1/cmd" in lost.output


def _env() -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": str(REPO)}


def test_a_goal_from_a_real_subprocess_gets_the_onboard_reply(hub, endpoint):
    onboard = StandInOnboard(hub)
    proc = subprocess.run([sys.executable, "-m", "groundstation.cli", "goal", "0.5", "0.25", "1.0",
                           "--vehicle", VEHICLE, "--connect", endpoint, "--timeout", "10"],
                          capture_output=True, text=True, timeout=60, env=_env(), cwd=REPO)
    assert proc.returncode == 0, proc.stderr
    assert "accepted" in proc.stdout
    assert onboard.goals and onboard.goals[-1].pos_enu_m == (0.5, 0.25, 1.0)
    assert onboard.goals[-1].source == "cli"
    onboard.close()


def test_the_ground_process_republishes_sim_mocap_headless_and_writes_its_log(hub, endpoint, tmp_path):
    cfg = tmp_path / "ground.yaml"
    cfg.write_text(f"vehicle: {VEHICLE}\nzenoh: {{connect: [{endpoint}]}}\nmocap: {{kind: sim}}\n"
                   "bodies: {vehicle: quad}\n")
    log = tmp_path / "ground.mcap"
    proc = subprocess.Popen([sys.executable, "-m", "groundstation", "--no-view", "--config", str(cfg),
                             "--log", str(log), "--duration", "120"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=_env(), cwd=REPO)
    try:
        with MocapSubscriber(hub, VEHICLE) as out:
            def probe() -> bool:
                hub.put(sim_mocap_key(VEHICLE, "quad"), encode(MocapPose("quad", 1.0, 1, (0.0, 0.0, 1.0),
                                                                         (1.0, 0.0, 0.0, 0.0))))
                return out.received > 0 or proc.poll() is not None
            assert wait_for(probe, timeout_s=30.0) and proc.poll() is None
            pose = out.get(timeout_s=1.0)
            assert pose is not None and pose.body == "vehicle" and pose.pos_enu_m == (0.0, 0.0, 1.0)
        proc.send_signal(signal.SIGTERM)
        stdout, stderr = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, stderr
    assert "ground station up: mocap sim" in stdout and f"log written to {log}" in stdout
    logged = [p for _, p in read_mocap(log)]
    assert logged and all(p is not None and p.body == "vehicle" for p in logged)
