"""The bridge as a real process over UDP: garbage and bad values never crash it, lock-step is
deterministic and ends every period with its marker, a tilt on the wire moves the vehicle the MAVLink way,
and the ground truth is written at the end."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from mavp import frames
from sim_bridge.demo import BridgeProcess, MavClient, free_udp_port, mav

GUIDED, GUIDED_NOGPS = 4, 20


def start(tmp_path: Path, *extra: str, name: str = "bridge") -> tuple[BridgeProcess, MavClient, Path]:
    port = free_udp_port()
    truth = tmp_path / f"{name}_truth.json"
    client = MavClient(port)
    proc = BridgeProcess(["--mavlink", f"udpout:127.0.0.1:{port}", "--truth-out", str(truth), *extra],
                         tmp_path / f"{name}.log")
    proc.__enter__()
    client.connect(timeout_s=30)
    return proc, client, truth


def wait_marker(client: MavClient, t_ms: int) -> Any:
    return client.wait(lambda m: m.get_type() == "LOCAL_POSITION_NED" and m.time_boot_ms == t_ms, 10.0)


def test_garbage_bytes_and_bad_values_are_refused_with_statustext_and_never_crash(tmp_path):
    proc, c, truth = start(tmp_path, "--lockstep")
    try:
        sock, peer = c.conn.port, next(iter(c.conn.clients))
        rng = np.random.default_rng(1)
        for _ in range(20):
            sock.sendto(rng.integers(0, 256, rng.integers(1, 300)).astype(np.uint8).tobytes(), peer)
        sock.sendto(bytes([0xFD, 9, 0, 0, 0, 255, 190, 0, 0, 0]) + b"\x01" * 12, peer)   # bad CRC
        sock.sendto(b"\xfe" * 64, peer)
        assert c.set_mode(99) == mav.MAV_RESULT_FAILED
        assert c.command(12345, 1, 2, 3) == mav.MAV_RESULT_UNSUPPORTED
        assert c.command(mav.MAV_CMD_USER_1, -5) == mav.MAV_RESULT_DENIED
        assert c.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, math.nan) == mav.MAV_RESULT_DENIED
        c.conn.mav.param_set_send(1, 1, b"GUID_TIMEOUT", 99.0, mav.MAV_PARAM_TYPE_REAL32)
        pv = c.wait(lambda m: m.get_type() == "PARAM_VALUE" and m.param_id == "GUID_TIMEOUT")
        assert pv.param_value == pytest.approx(5.0)
        c.conn.mav.param_set_send(1, 1, b"ANGLE_MAX", math.nan, mav.MAV_PARAM_TYPE_INT16)
        pv = c.wait(lambda m: m.get_type() == "PARAM_VALUE" and m.param_id == "ANGLE_MAX")
        assert pv.param_value == pytest.approx(3000.0)
        assert c.set_mode(GUIDED) == mav.MAV_RESULT_ACCEPTED and c.arm() == mav.MAV_RESULT_ACCEPTED
        assert c.takeoff(math.nan) == mav.MAV_RESULT_DENIED
        c.conn.mav.set_attitude_target_send(0, 1, 1, 7, [math.nan, 0, 0, 0], 0, 0, 0, 0.5)
        c.conn.mav.set_attitude_target_send(0, 1, 1, 7, [2.0, 0, 0, 0], 0, 0, 0, 0.5)
        c.conn.mav.set_attitude_target_send(0, 1, 1, 7, [1.0, 0, 0, 0], 0, 0, 0, math.inf)
        c.conn.mav.set_position_target_local_ned_send(0, 1, 1, mav.MAV_FRAME_LOCAL_NED, 0b110111111000,
                                                      math.nan, 0, -1, 0, 0, 0, 0, 0, 0, 0, 0)
        assert c.step(3) == mav.MAV_RESULT_ACCEPTED           # still alive and stepping
        c.heartbeat_now()
        texts = " | ".join(c.statustexts)
        for expected in ("clamped", "NaN/inf", "not unit", "thrust NaN/inf", "Position target refused"):
            assert expected in texts
        assert proc.proc is not None and proc.proc.poll() is None
    finally:
        proc.__exit__(None, None, None)
        c.close()
    report = json.loads(truth.read_text())
    assert report["bad_packets"] > 0
    assert report["final"]["armed"] is True and report["clock"] == "lockstep"


def _lockstep_flight(tmp_path: Path, name: str) -> tuple[list[tuple[float, float, float]], dict]:
    proc, c, truth = start(tmp_path, "--lockstep", "--seed", "3", name=name)
    north_nose_down = frames.quat_from_euler(0.0, math.radians(-10.0), 0.0)
    seen = []
    try:
        assert c.set_mode(GUIDED_NOGPS) == 0 and c.arm() == 0
        for k in range(1, 41):
            c.conn.mav.set_attitude_target_send(0, 1, 1, 7, [float(x) for x in north_nose_down],
                                                0, 0, 0, 0.6)
            m = wait_marker(c, 50 * k)
            seen.append((m.x, m.y, m.z))
    finally:
        proc.__exit__(None, None, None)
        c.close()
    return seen, json.loads(truth.read_text())


def test_lockstep_advances_one_period_per_setpoint_deterministically_and_nose_down_goes_north(tmp_path):
    a, truth_a = _lockstep_flight(tmp_path, "a")
    b, truth_b = _lockstep_flight(tmp_path, "b")
    assert a == b                                             # bit-identical telemetry
    assert truth_a["trajectory"] == truth_b["trajectory"]
    assert truth_a["sim_time_s"] == pytest.approx(40 * 0.05)
    assert truth_a["lockstep_periods"] == 40
    north, east, down = a[-1]
    assert north > 0.3 and abs(east) < 0.05 * north           # NED +x = north, as MAVLink says
    assert down < -0.3                                         # thrust 0.6 climbs


def test_a_hold_stops_lockstep_time_at_its_instant_until_released_and_the_held_steps_then_go_on(tmp_path):
    """MAV_CMD_USER_2 (hold): no period ends after its time; it is acknowledged once a step waits there;
    released, the waiting step finishes (mavp sim's process faults act at an exact simulated time with it)."""
    proc, c, _ = start(tmp_path, "--lockstep")
    hold = mav.MAV_CMD_USER_2
    try:
        assert c.command(mav.MAV_CMD_USER_1, 2) == mav.MAV_RESULT_ACCEPTED            # t = 0.10 s
        c.conn.mav.command_long_send(*c.target, hold, 0, 0.25, 0, 0, 0, 0, 0, 0)     # no ack yet: no step waits
        c.conn.mav.command_long_send(*c.target, mav.MAV_CMD_USER_1, 0, 10, 0, 0, 0, 0, 0, 0)
        acks, times = [], []

        def seen(m: Any) -> bool:
            if m.get_type() == "LOCAL_POSITION_NED":
                times.append(m.time_boot_ms)
            if m.get_type() == "COMMAND_ACK":
                acks.append(m.command)
            return bool(m.get_type() == "COMMAND_ACK" and m.command == hold)

        ack = c.wait(seen)
        assert ack.result == mav.MAV_RESULT_ACCEPTED and ack.progress == 100 and ack.result_param2 == 250  # ms
        assert max(times) == 250 and mav.MAV_CMD_USER_1 not in acks                  # 3 of the 10 periods done
        assert c.command(mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_HEARTBEAT) == mav.MAV_RESULT_ACCEPTED
        with pytest.raises(TimeoutError):                                             # time stands at 0.25 s
            c.wait(lambda m: m.get_type() == "LOCAL_POSITION_NED" and m.time_boot_ms > 250, 1.0)
        c.conn.mav.command_long_send(*c.target, hold, 0, 0.25, 0, 0, 0, 0, 0, 0)     # sent again (a lost ack):
        assert c.wait(seen).result_param2 == 250                                      # acknowledged again
        assert c.command(hold, -1) == mav.MAV_RESULT_ACCEPTED                          # release
        times.clear()
        c.wait(lambda m: seen(m) or (m.get_type() == "COMMAND_ACK" and m.command == mav.MAV_CMD_USER_1))
        assert times[-1] == 600                                                        # 0.10 + 10 x 0.05 s
        assert c.command(hold, math.nan) == mav.MAV_RESULT_DENIED
    finally:
        proc.__exit__(None, None, None)
        c.close()


def test_streams_follow_simulated_time_and_truth_is_written_with_clearances(tmp_path):
    cfg = tmp_path / "bridge.yaml"
    cfg.write_text("start_pos_enu_m: [0.0, 0.0, 0.0]\n"
                   "world:\n  obstacles:\n    - {name: pillar, kind: static, position_m: [0.5, 0.0, 0.9]}\n")
    port = free_udp_port()
    truth = tmp_path / "truth.json"
    c = MavClient(port)
    t0 = time.monotonic()
    try:
        with BridgeProcess(["--mavlink", f"udpout:127.0.0.1:{port}", "--config", str(cfg), "--speed", "10",
                            "--duration", "3", "--truth-out", str(truth)], tmp_path / "b.log") as proc:
            c.connect()
            times: list[int] = []
            while len(times) < 10:
                times.append(c.wait_type("GLOBAL_POSITION_INT").time_boot_ms)
            assert proc.proc is not None
            proc.proc.wait(30)                                # --duration ends it by itself
    finally:
        c.close()
    assert time.monotonic() - t0 < 30
    report = json.loads(truth.read_text())
    assert report["sim_time_s"] == pytest.approx(3.0, abs=0.02)
    # the quad (radius 0.15 m) on the floor at the origin, the pillar's face at x = 0.25 m
    assert report["clearance"]["min_clearance_by_obstacle_m"]["quad"]["pillar"] == pytest.approx(0.10, abs=1e-6)
    g = c.last["GLOBAL_POSITION_INT"]
    assert g.lat == pytest.approx(51.9906e7, abs=2) and g.relative_alt == 0
    # 10 Hz of simulated time, every interval, also when the loop fell behind and stepped several periods
    # at once (streams go out after each step, stamped when due; the first interval may be shorter)
    assert np.all(np.diff(times)[1:] == 100), np.diff(times)


def test_after_falling_behind_real_time_the_bridge_drops_the_backlog_and_keeps_real_time(tmp_path):
    """The bridge stopped for 1 s (SIGSTOP: a loaded machine) drops the backlog and goes on at real time, not
    ahead of it: the drop-the-backlog step used to put its clock further ahead at every overrun, and once
    behind, the bridge then ran flat out for the rest of the run."""
    import signal

    proc, client, _ = start(tmp_path)
    seen: list[tuple[float, float]] = []               # (wall time received, simulated time) of each ATTITUDE

    def listen(seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            msg = client.wait_type("ATTITUDE")
            seen.append((time.monotonic(), msg.time_boot_ms / 1e3))

    try:
        assert proc.proc is not None
        listen(0.5)
        proc.proc.send_signal(signal.SIGSTOP)
        time.sleep(1.0)
        proc.proc.send_signal(signal.SIGCONT)
        t_cont = time.monotonic()
        listen(2.5)
    finally:
        client.close()
        proc.__exit__(None, None, None)
    after = np.array([p for p in seen if p[0] > t_cont + 0.3])  # past the one overrun
    assert len(after) > 20
    rate = (after[-1, 1] - after[0, 1]) / (after[-1, 0] - after[0, 0])
    # never ahead of real time (the old code: 1.7 x here); below it only if the machine is too loaded to keep up
    assert 0.3 < rate < 1.1, f"simulated time ran at {rate:.2f} x real time after the stall"


def test_a_misspelled_config_key_stops_the_bridge_with_the_legal_keys(tmp_path):
    cfg = tmp_path / "bad.yaml"
    cfg.write_text("start_pos_enu: [0, 0, 0]\n")
    r = subprocess.run([sys.executable, "-m", "sim_bridge", "--config", str(cfg), "--duration", "0.1"],
                       capture_output=True, text=True, timeout=60, env=dict(os.environ))
    assert r.returncode == 2
    assert "start_pos_enu_m" in r.stderr and "legal keys" in r.stderr


def test_the_cli_documents_its_options():
    r = subprocess.run([sys.executable, "-m", "sim_bridge", "--help"], capture_output=True, text=True,
                       timeout=60, env=dict(os.environ, COLUMNS="200"))
    for opt in ("--mavlink", "--config", "--lockstep", "--speed", "--duration", "--seed", "--truth-out"):
        assert opt in r.stdout
