"""Hostile input to the bridge's MAVLink server, in-process (fast) and once against the real process over
UDP: random bytes, valid-CRC frames of any message with NaN/inf/huge/negative fields and wrong target
ids never raise, never leave a non-finite number in the autopilot or its parameters, and every refusal is
counted by reason (none of them as an unforeseen handler error)."""

from __future__ import annotations

import json
import math
import time
from dataclasses import fields, is_dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sim_bridge.autopilot import Autopilot, CopterMode, Truth
from sim_bridge.demo import BridgeProcess, MavClient, free_udp_port
from sim_bridge.mavlink_server import MavlinkServer, Origin, Snapshot
from sim_bridge.params import ParamServer
from sim_bridge.signing import SigningGuard
from tests.fuzz.mavlink_strategies import BY_NAME, field_values, floats, frames, messages, pack

FAST = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
START_MODES = [(CopterMode.STABILIZE, False), (CopterMode.GUIDED, True), (CopterMode.GUIDED_NOGPS, True)]


class Rig:
    """A server on a listening loopback socket nobody writes to: input arrives through :meth:`feed`."""

    def __init__(self, mode: CopterMode = CopterMode.STABILIZE, armed: bool = False, flying: bool = False) -> None:
        self.params = ParamServer({})
        self.ap = Autopilot(self.params)
        self.server = MavlinkServer([f"udpin:127.0.0.1:{free_udp_port()}"], self.ap, self.params,
                                    Origin(51.99, 4.38, 0.0), lockstep=True)
        self.link = self.server.links[0]
        z = 1.0 if flying else 0.0
        self.truth = Truth(0.0, np.array([0.0, 0.0, z]), np.zeros(3), not flying)
        self.ap.update(self.truth, 0.01)
        self.ap.set_mode(int(mode))
        if armed:
            self.ap.arm()
        self.server.update_snapshot(Snapshot(0.0, self.truth.pos_enu_m, np.zeros(3), np.array([1.0, 0, 0, 0]),
                                             np.zeros(3)))

    def feed(self, data: bytes) -> None:
        self.server.feed(self.link, data, self.truth.t_s)

    def close(self) -> None:
        self.server.close()


def non_finite(obj: Any, path: str = "ap") -> list[str]:
    """Paths of the non-finite numbers held by ``obj`` (``-inf`` 'never' times ``*_t_s`` excepted)."""
    out: list[str] = []
    items = ([(f.name, getattr(obj, f.name)) for f in fields(obj)] if is_dataclass(obj)
             else list(vars(obj).items()))
    for name, v in items:
        if isinstance(v, bool | str) or v is None:
            continue
        if isinstance(v, float | int | np.floating | np.integer):
            if not math.isfinite(float(v)) and not (name.endswith("_t_s") and v == -math.inf):
                out.append(f"{path}.{name}")
        elif isinstance(v, np.ndarray) and v.dtype.kind == "f" and not np.all(np.isfinite(v)):
            out.append(f"{path}.{name}")
        elif is_dataclass(v) and not isinstance(v, type):
            out += non_finite(v, f"{path}.{name}")
    return out


def assert_sane(rig: Rig) -> None:
    assert non_finite(rig.ap) == []
    assert all(math.isfinite(rig.params[n]) for n in rig.params.names())
    assert rig.server.refused.get("handler_error", 0) == 0, "a refusal nobody designed: a handler raised"
    u = rig.ap.update(rig.truth, 0.01)
    assert np.all(np.isfinite(u)) and non_finite(rig.ap) == []


@FAST
@given(st.lists(st.binary(min_size=1, max_size=300), min_size=1, max_size=8), st.sampled_from(START_MODES))
def test_random_bytes_never_raise_and_are_counted_as_undecodable(datagrams, start):
    rig = Rig(*start)
    try:
        for d in datagrams:
            rig.feed(d)
        assert_sane(rig)
        assert rig.server.bad_packets == rig.server.refused.get("undecodable", 0)
    finally:
        rig.close()


@FAST
@given(st.lists(frames(), min_size=1, max_size=6), st.sampled_from(START_MODES), st.booleans())
def test_valid_crc_frames_with_hostile_fields_never_raise_or_leave_non_finite_state(batch, start, flying):
    rig = Rig(start[0], start[1], flying=flying)
    try:
        for d in batch:
            rig.feed(d)
        assert_sane(rig)
    finally:
        rig.close()


@FAST
@given(st.lists(frames(["SET_ATTITUDE_TARGET", "COMMAND_LONG", "COMMAND_INT", "PARAM_SET"]), min_size=1,
                max_size=4).map(b"".join), st.sampled_from(START_MODES))
def test_several_hostile_frames_in_one_datagram_are_each_handled(datagram, start):
    rig = Rig(start[0], start[1], flying=True)
    try:
        rig.feed(datagram)
        assert_sane(rig)
    finally:
        rig.close()


@FAST
@given(messages(["SET_ATTITUDE_TARGET"]), st.sampled_from(["q", "thrust"]), st.sampled_from(
    [math.nan, math.inf, -math.inf]))
def test_a_non_finite_attitude_target_is_refused_counted_and_leaves_a_finite_hold(msg, which, bad):
    rig = Rig(CopterMode.GUIDED_NOGPS, armed=True, flying=True)
    try:
        msg.target_system, msg.target_component, msg.type_mask = 1, 1, 0
        if which == "q":
            msg.q = [bad, 0.0, 0.0, 0.0]
        else:
            msg.q, msg.thrust = [1.0, 0.0, 0.0, 0.0], bad
        rig.feed(pack(msg))
        assert rig.server.refused["setpoint"] == 1
        assert_sane(rig)
    finally:
        rig.close()


@FAST
@given(st.sampled_from([b"GUID_TIMEOUT", b"ANGLE_MAX", b"WPNAV_SPEED_UP"]), st.sampled_from(
    [math.nan, math.inf, -math.inf]))
def test_a_non_finite_parameter_is_refused_counted_and_the_value_kept(name, value):
    rig = Rig()
    try:
        before = rig.params[name.decode()]
        rig.feed(pack(BY_NAME["PARAM_SET"](1, 1, name, value, 9)))
        assert rig.server.refused["param"] == 1 and rig.params[name.decode()] == before
        assert_sane(rig)
    finally:
        rig.close()


@FAST
@given(messages(["COMMAND_LONG", "SET_ATTITUDE_TARGET", "PARAM_SET", "SET_MODE"]), st.integers(2, 255))
def test_a_message_for_another_system_is_refused_as_wrong_target_and_changes_nothing(msg, other):
    rig = Rig(CopterMode.GUIDED_NOGPS, armed=True, flying=True)
    try:
        msg.target_system = other
        state = (rig.ap.mode, rig.ap.armed, {n: rig.params[n] for n in rig.params.names()})
        rig.feed(pack(msg))
        assert rig.server.refused["wrong_target"] == 1
        assert (rig.ap.mode, rig.ap.armed, {n: rig.params[n] for n in rig.params.names()}) == state
    finally:
        rig.close()


@FAST
@given(st.lists(st.tuples(floats(32), floats(32)), min_size=1, max_size=6))
def test_arm_and_mode_commands_with_any_parameters_never_raise(pairs):
    rig = Rig()
    try:
        for p1, p2 in pairs:
            for cmd in (400, 176):      # COMPONENT_ARM_DISARM, DO_SET_MODE
                rig.feed(pack(BY_NAME["COMMAND_LONG"](1, 1, cmd, 0, p1, p2, 0, 0, 0, 0, 0)))
        assert_sane(rig)
    finally:
        rig.close()


def test_signing_refusals_are_reported_at_most_once_per_second():
    guard = SigningGuard(bytes(32))
    texts = []
    for i in range(100):                        # 100 refusals over 2.5 s of wall time
        guard.refused["unsigned"] += 1
        text = guard.report_due(1000.0 + 0.025 * i)
        if text is not None:
            texts.append(text)
    assert 2 <= len(texts) <= 3
    assert texts[0] == "Signing: refused 1 msg (1 total)"


def test_the_real_bridge_survives_a_hostile_stream_over_udp_and_reports_its_refusals(tmp_path: Path):
    port = free_udp_port()
    truth = tmp_path / "truth.json"
    client = MavClient(port)
    rng = np.random.default_rng(7)
    sent = 0
    with BridgeProcess(["--mavlink", f"udpout:127.0.0.1:{port}", "--speed", "4", "--truth-out", str(truth)],
                       tmp_path / "bridge.log") as proc:
        try:
            client.connect(timeout_s=30)
            sock, peer = client.conn.port, next(iter(client.conn.clients))

            @settings(max_examples=40, deadline=None, database=None, suppress_health_check=list(HealthCheck))
            @given(st.lists(frames(), min_size=25, max_size=25))
            def throw(datagrams: list[bytes]) -> None:
                nonlocal sent
                for d in datagrams:
                    if rng.random() < 0.2:
                        d = bytes(rng.integers(0, 256, int(rng.integers(1, 280))).astype(np.uint8))
                    sock.sendto(d, peer)
                    sent += 1

            throw()
            time.sleep(0.5)
            assert proc.proc is not None and proc.proc.poll() is None, "the bridge died"
            hb = client.wait(lambda m: m.get_type() == "HEARTBEAT", 5.0)   # still talking
            assert hb is not None
        finally:
            client.close()
        assert proc.stop() == 0
    report = json.loads(truth.read_text())
    refused = report["mavlink"]["refused"]
    assert sent == 1000 and sum(refused.values()) > 0 and refused.get("handler_error", 0) == 0
    assert all(v is not None for v in report["final"]["pos_enu_m"]), "non-finite final state"


@pytest.mark.parametrize("name", sorted(BY_NAME))
def test_every_message_types_hostile_fields_stay_inside_their_wire_ranges(name: str):
    """The strategy itself must never fail to pack (an out-of-range favoured value once made generation
    raise inside hypothesis, which then replayed for minutes and timed the bridge test out)."""
    cls = BY_NAME[name]

    @settings(max_examples=8, deadline=None, database=None, suppress_health_check=list(HealthCheck))
    @given(field_values(cls))
    def packs(values: list) -> None:
        assert pack(cls(*values))

    packs()
