"""MAVLink 2 signing on the bridge, as a real process over loopback UDP: with a key it refuses unsigned,
wrongly signed and replayed commands, accepts correctly signed ones, signs what it sends, and the onboard
VehicleSession with the right key commands it; the strict signature check survives a forged frame that
would lock stock pymavlink out of a stream."""

from __future__ import annotations

import contextlib
import json
import os
import secrets
import subprocess
from pathlib import Path
from typing import Any

import pytest

os.environ.setdefault("MAVLINK20", "1")
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from onboard.link.session import (
    CommandResult,
    CopterMode,
    VehicleSession,
    enable_signing,
    load_signing_key_file,
    signing_timestamp_now,
    strict_check_signature,
)
from sim_bridge.demo import BridgeProcess, MavClient, free_udp_port, mav

GUIDED = 4
REPO = Path(__file__).resolve().parents[2]
KEYGEN = REPO / "deploy" / "mavlink-signing-key.sh"


def write_key(path: Path, key: bytes) -> Path:
    path.write_text(key.hex() + "\n")
    path.chmod(0o600)
    return path


class SignedBridge:
    """A lock-step bridge with signing on, sending to a pymavlink ground station on ``udpin``."""

    def __init__(self, tmp_path: Path, key: bytes, client_key: bytes | None) -> None:
        self.port = free_udp_port()
        self.truth = tmp_path / "truth.json"
        keyfile = write_key(tmp_path / "mavlink.key", key)
        self.proc = BridgeProcess(["--mavlink", f"udpout:127.0.0.1:{self.port}", "--lockstep",
                                   "--signing-key-file", str(keyfile), "--truth-out", str(self.truth)],
                                  tmp_path / "bridge.log")
        self.client: MavClient | None = None
        self.client_key = client_key

    def __enter__(self) -> SignedBridge:
        self.proc.__enter__()
        return self

    def connect(self) -> MavClient:
        self.client = MavClient(self.port)
        if self.client_key is not None:
            enable_signing(self.client.conn, self.client_key, link_id=7)
        self.client.connect(timeout_s=30)
        return self.client

    def __exit__(self, *exc: object) -> None:
        if self.client is not None:
            self.client.close()
        self.proc.__exit__(*exc)

    def report(self) -> dict[str, Any]:
        self.proc.stop()
        return dict(json.loads(self.truth.read_text()))


def raw_frame(mv: Any, cmd: int, *params: float) -> bytes:
    """One COMMAND_LONG frame to system 1, exactly as ``mv`` (signing or not) would put it on the wire."""
    p = [float(x) for x in params] + [0.0] * (7 - len(params))
    return bytes(mv.command_long_encode(1, 1, cmd, 0, *p).pack(mv))


def no_ack(c: MavClient, cmd: int, wait_s: float = 1.5) -> bool:
    try:
        c.wait(lambda m: m.get_type() == "COMMAND_ACK" and m.command == cmd, wait_s)
    except TimeoutError:
        return True
    return False


def test_signed_bridge_refuses_unsigned_wrong_key_and_replayed_commands_and_accepts_signed_ones(tmp_path):
    key = secrets.token_bytes(32)
    with SignedBridge(tmp_path, key, client_key=key) as b:
        c = b.connect()
        assert c.last["HEARTBEAT"]._signed, "the bridge signs what it sends"
        sock, peer = c.conn.port, next(iter(c.conn.clients))
        arm = mav.MAV_CMD_COMPONENT_ARM_DISARM

        assert c.set_mode(GUIDED) == mav.MAV_RESULT_ACCEPTED          # signed by the client's connection
        unsigned = mavlink2.MAVLink(None, srcSystem=255, srcComponent=190)
        sock.sendto(raw_frame(unsigned, arm, 1.0), peer)
        assert no_ack(c, arm)
        wrong = mavlink2.MAVLink(None, srcSystem=255, srcComponent=190)
        wrong.signing.secret_key, wrong.signing.sign_outgoing = secrets.token_bytes(32), True
        wrong.signing.timestamp, wrong.signing.link_id = signing_timestamp_now(), 3
        sock.sendto(raw_frame(wrong, arm, 1.0), peer)
        assert no_ack(c, arm)
        assert not c.is_armed(c.heartbeat_now())

        captured = raw_frame(c.conn.mav, arm, 1.0)                     # a correctly signed ARM
        sock.sendto(captured, peer)
        ack = c.wait(lambda m: m.get_type() == "COMMAND_ACK" and m.command == arm)
        assert ack.result == mav.MAV_RESULT_ACCEPTED and c.is_armed(c.heartbeat_now())
        assert c.arm(False) == mav.MAV_RESULT_ACCEPTED and not c.is_armed(c.heartbeat_now())

        sock.sendto(captured, peer)                                    # the same bytes again: a replay
        assert no_ack(c, arm)
        assert not c.is_armed(c.heartbeat_now()), "a replayed ARM must not arm the vehicle"
        with contextlib.suppress(TimeoutError):
            c.wait(lambda m: m.get_type() == "STATUSTEXT" and "3 total" in str(m.text), 3.0)
        reports = [t for t in c.statustexts if t.startswith("Signing: refused")]
        signing = b.report()["mavlink"]["signing"]
    assert signing == {"enabled": True, "unsigned": 1, "bad_signature": 1, "replay": 1}
    assert reports and reports[-1].endswith("(3 total)"), c.statustexts


def test_onboard_session_with_the_key_commands_the_signed_bridge_and_one_without_is_refused(tmp_path):
    key = secrets.token_bytes(32)
    with SignedBridge(tmp_path, key, client_key=None) as b:
        s = VehicleSession(f"udpin://127.0.0.1:{b.port}", signing_key=key)
        # the bridge process starts beside this test: on a loaded machine its first HEARTBEAT took longer than
        # the session's default 10 s wait (the other clients here wait 30 s too)
        s.open(timeout_s=30.0)
        try:
            assert s.set_mode(CopterMode.GUIDED) == CommandResult.ACCEPTED
            assert s.arm() == CommandResult.ACCEPTED
            assert s.read_param("WPNAV_SPEED_UP") > 0
            assert s.disarm() == CommandResult.ACCEPTED
        finally:
            s.close()
        assert s.rx_errors == 0, "every frame the bridge sent passed the session's signature check"
        with VehicleSession(f"udpin://127.0.0.1:{b.port}") as plain:   # hears the bridge, cannot command it
            assert plain.arm(timeout_s=1.5) == CommandResult.TIMEOUT
        signing = b.report()["mavlink"]["signing"]
    assert signing["unsigned"] >= 1 and signing["bad_signature"] == 0


def _signer(key: bytes, link_id: int = 0) -> tuple[Any, list[bytes]]:
    sent: list[bytes] = []

    class Sink:
        def write(self, b: bytes) -> None:
            sent.append(bytes(b))

    mv = mavlink2.MAVLink(Sink(), srcSystem=255, srcComponent=190)
    mv.signing.secret_key, mv.signing.sign_outgoing = key, True
    mv.signing.link_id, mv.signing.timestamp = link_id, signing_timestamp_now()
    return mv, sent


def _receiver(key: bytes, strict: bool) -> Any:
    r = mavlink2.MAVLink(None)
    r.robust_parsing = True
    r.signing.secret_key, r.signing.timestamp = key, signing_timestamp_now()
    if strict:
        r.check_signature = lambda buf, s, c: strict_check_signature(r, buf, s, c)
    return r


@pytest.mark.parametrize("strict", [False, True])
def test_a_replayed_signed_frame_is_refused_by_pymavlink_and_by_the_strict_check(strict):
    key = secrets.token_bytes(32)
    mv, sent = _signer(key)
    mv.command_long_send(1, 1, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
    r = _receiver(key, strict)
    assert r.parse_buffer(sent[-1])[0].get_type() == "COMMAND_LONG"
    replay = r.parse_buffer(sent[-1])[0]
    assert replay.get_type() == "BAD_DATA" and "signature" in replay.reason


def test_a_forged_future_timestamp_locks_stock_pymavlink_out_of_a_stream_but_not_the_strict_check():
    key = secrets.token_bytes(32)
    mv, sent = _signer(key)
    mv.command_long_send(1, 1, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
    forged = bytearray(sent[-1])
    forged[-12:-6] = (signing_timestamp_now() + 10**9).to_bytes(6, "little")   # ~3 h ahead
    forged[-6:] = b"\x00" * 6                                                  # and no valid signature
    mv.command_long_send(1, 1, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
    for strict, expected in ((False, "BAD_DATA"), (True, "COMMAND_LONG")):
        r = _receiver(key, strict)
        assert r.parse_buffer(bytes(forged))[0].get_type() == "BAD_DATA"
        assert r.parse_buffer(sent[-1])[0].get_type() == expected


def test_a_recording_older_than_a_minute_is_refused_even_as_a_new_stream():
    key = secrets.token_bytes(32)
    mv, sent = _signer(key)
    mv.signing.timestamp = signing_timestamp_now() - 120 * 100_000      # recorded two minutes ago
    mv.command_long_send(1, 1, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
    r = _receiver(key, strict=True)
    assert r.parse_buffer(sent[-1])[0].get_type() == "BAD_DATA" and r.signing.last_reject == "replay"


@pytest.mark.skipif(not KEYGEN.exists(), reason="deploy/mavlink-signing-key.sh not written yet")
def test_the_key_script_writes_a_private_32_byte_hex_key_the_loaders_accept(tmp_path):
    out = tmp_path / "keys" / "mavlink.key"
    res = subprocess.run(["sh", str(KEYGEN), str(out)], capture_output=True, text=True, timeout=30)
    assert res.returncode == 0, res.stderr
    assert out.stat().st_mode & 0o777 == 0o600
    key = load_signing_key_file(out)
    assert len(key) == 32 and key.hex() in res.stdout
    assert subprocess.run(["sh", str(KEYGEN), str(out)], capture_output=True, timeout=30).returncode != 0, \
        "it must not overwrite an existing key"
    out.chmod(0o644)
    with pytest.raises(ValueError, match="readable by group/others"):
        load_signing_key_file(out)
