"""MAVProxy, a real ground station, drives the bridge: ``mode GUIDED`` and ``arm throttle`` typed on its
console change the bridge's state, as seen by a second, independent pymavlink listener on another link."""

from __future__ import annotations

import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from sim_bridge.demo import BridgeProcess, MavClient, free_udp_port

MAVPROXY = Path(sys.executable).parent / "mavproxy.py"


def _wait_state(listener: MavClient, mode: int, armed: bool, timeout_s: float) -> bool:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        try:
            hb = listener.wait_type("HEARTBEAT", 2.0)
        except TimeoutError:
            continue
        if hb.custom_mode == mode and MavClient.is_armed(hb) == armed:
            return True
    return False


@pytest.mark.skipif(not MAVPROXY.exists() and shutil.which("mavproxy.py") is None, reason="no MAVProxy")
def test_mavproxy_switches_the_mode_to_guided_and_arms(tmp_path):
    exe = str(MAVPROXY) if MAVPROXY.exists() else str(shutil.which("mavproxy.py"))
    gcs_port, watch_port = free_udp_port(), free_udp_port()
    listener = MavClient(watch_port)
    mp = None
    try:
        with BridgeProcess(["--mavlink", f"udpout:127.0.0.1:{gcs_port}",
                            "--mavlink", f"udpout:127.0.0.1:{watch_port}"], tmp_path / "bridge.log") as bp:
            listener.connect(timeout_s=30)
            assert _wait_state(listener, 0, False, 5.0)          # boots in STABILIZE, disarmed
            with open(tmp_path / "mavproxy.log", "wb") as mplog:
                mp = subprocess.Popen(
                    [exe, f"--master=udp:127.0.0.1:{gcs_port}", f"--state-basedir={tmp_path}",
                     "--default-modules=mode,arm"],
                    stdin=subprocess.PIPE, stdout=mplog, stderr=subprocess.STDOUT, cwd=tmp_path)
                assert mp.stdin is not None
                deadline = time.monotonic() + 30
                while "online system 1" not in (tmp_path / "mavproxy.log").read_text(errors="replace"):
                    assert time.monotonic() < deadline, "MAVProxy never saw the vehicle"
                    time.sleep(0.2)
                mp.stdin.write(b"mode GUIDED\n")
                mp.stdin.flush()
                assert _wait_state(listener, 4, False, 15.0)
                mp.stdin.write(b"arm throttle\n")
                mp.stdin.flush()
                assert _wait_state(listener, 4, True, 15.0)
            log = bp.output()
    finally:
        if mp is not None:
            if mp.stdin is not None:
                mp.stdin.close()          # EOF on its console ends MAVProxy
            try:
                mp.wait(15)
            except subprocess.TimeoutExpired:
                mp.kill()
                mp.wait(5)
        listener.close()
    assert "MODE GUIDED" in log and "ARMED" in log
