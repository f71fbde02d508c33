"""Hostile payloads for every decoder of the wire contract: :func:`mavp.wire.decode` (with and without
``expect``) and :class:`mavp.wire.MocapSubscriber`'s sample handler raise nothing but
:class:`~mavp.wire.WireError` (the subscriber counts it) on random bytes, mutated valid messages and
well-formed msgpack of the wrong shape; whatever does decode has only finite numbers."""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import Any

import msgspec
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mavp import wire
from mavp.wire import (
    CommandRequest,
    EventMsg,
    GoalRequest,
    MocapPose,
    MocapSubscriber,
    ObstacleInfo,
    ObstacleList,
    PlanMsg,
    Reply,
    StatusMsg,
    VehicleState,
    WireError,
)

FAST = settings(max_examples=300, deadline=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])

V3 = (1.0, 2.0, 0.5)
VALID: list[Any] = [
    MocapPose("quad", 1.0, 3, V3, (1.0, 0.0, 0.0, 0.0), capture_unix_s=1.7e9),
    MocapPose("payload", 1.0, 3, V3),
    GoalRequest(2.0, 7, V3),
    CommandRequest(2.0, "takeoff"),
    Reply(2.0, False, "no"),
    VehicleState(3.0, "hover", "GUIDED_NOGPS", True, V3, V3, V3, (0.1, -0.1), True, V3, 7),
    PlanMsg(3.0, 0.05, [V3, V3], [V3, V3], "ok"),
    StatusMsg(3.0, "hover", True, 0.01, 12.0, "ok", 0, 15.0, 0, 20.0, 1.5),
    EventMsg(3.0, "onboard", "hello"),
    ObstacleList(3.0, [ObstacleInfo("person1", (0.5, 0.5, 1.8))]),
]
ENCODED = [wire.encode(m) for m in VALID]
TYPES = [type(m) for m in VALID]

scalars = st.one_of(st.none(), st.booleans(), st.integers(-(2**63), 2**64 - 1), st.floats(), st.text(max_size=8),
                    st.binary(max_size=8))
msgpack_values = st.recursive(scalars, lambda inner: st.one_of(
    st.lists(inner, max_size=5), st.dictionaries(st.text(max_size=8), inner, max_size=5)), max_leaves=20)


def only_wire_errors(payload: bytes, expect: Any = None) -> Any:
    """Decode; return the message, or None after a WireError. Anything else propagates and fails the test."""
    try:
        msg = wire.decode(payload, expect)
    except WireError:
        return None
    assert all(math.isfinite(v) for v in wire._floats(msg)), msg
    return msg


@FAST
@given(st.binary(max_size=400), st.sampled_from([None, *TYPES]))
def test_random_bytes_decode_to_wire_error_only(payload, expect):
    only_wire_errors(payload, expect)


@st.composite
def mutated(draw: st.DrawFn) -> bytes:
    buf = bytearray(draw(st.sampled_from(ENCODED)))
    for _ in range(draw(st.integers(1, 6))):
        op = draw(st.sampled_from(["flip", "set", "cut", "insert", "delete"]))
        i = draw(st.integers(0, max(len(buf) - 1, 0)))
        if not buf:
            break
        if op == "flip":
            buf[i] ^= 1 << draw(st.integers(0, 7))
        elif op == "set":
            buf[i] = draw(st.sampled_from([0x00, 0xFF, 0xC0, 0xCB, 0xCA, 0xDC, 0xDE, 0x7F, 0x80]))
        elif op == "cut":
            del buf[i:]
        elif op == "insert":
            buf[i:i] = draw(st.binary(min_size=1, max_size=9))
        else:
            del buf[i]
    return bytes(buf)


@FAST
@given(mutated(), st.sampled_from([None, *TYPES]))
def test_mutated_valid_messages_decode_to_wire_error_or_a_finite_message(payload, expect):
    only_wire_errors(payload, expect)


@st.composite
def wrong_shapes(draw: st.DrawFn) -> bytes:
    """A message's own fields (and its tag) with values of any type, or arbitrary msgpack."""
    if draw(st.booleans()):
        return msgspec.msgpack.encode(draw(msgpack_values))
    template = msgspec.to_builtins(draw(st.sampled_from(VALID)))
    tag = draw(st.one_of(st.just(template["type"]), st.text(max_size=12)))
    fields = {k: draw(st.one_of(st.just(v), msgpack_values, st.sampled_from(
        [math.nan, math.inf, -math.inf, 1e308, -1, 2**64 - 1, [math.nan] * 3, [math.inf] * 4])))
        for k, v in template.items() if k != "type"}
    if draw(st.booleans()):
        fields.pop(draw(st.sampled_from(sorted(fields))), None)
    return msgspec.msgpack.encode({"type": tag, **fields})


@FAST
@given(wrong_shapes(), st.sampled_from([None, *TYPES]))
def test_msgpack_of_the_wrong_shape_decodes_to_wire_error_only(payload, expect):
    only_wire_errors(payload, expect)


class _Payload:
    def __init__(self, data: bytes) -> None:
        self._data = data

    def to_bytes(self) -> bytes:
        return self._data


class _Sample:
    def __init__(self, key: str, data: bytes) -> None:
        self.key_expr, self.payload = key, _Payload(data)


@pytest.fixture(scope="module")
def session() -> Iterator[Any]:
    import zenoh

    from mavp.zenoh_config import free_tcp_port, peer_config

    s = zenoh.open(peer_config(listen=[f"tcp/127.0.0.1:{free_tcp_port()}"]))
    yield s
    s.close()


@FAST
@given(st.lists(st.one_of(mutated(), wrong_shapes(), st.binary(max_size=100), st.sampled_from(ENCODED)),
                min_size=1, max_size=10),
       st.sampled_from(["quad", "payload", "person1"]))
def test_the_mocap_subscriber_counts_every_bad_sample_and_queues_only_valid_poses(session, payloads, body):
    sub = MocapSubscriber(session, "sim")
    for data in payloads:     # straight into its sample handler: the same bytes Zenoh would deliver
        sub._on_sample(_Sample(f"mavp/sim/mocap/{body}", data))
    sub.close()
    got = []
    while (pose := sub.get(timeout_s=0)) is not None:
        got.append(pose)
    assert sub.received + sub.malformed == len(payloads)
    assert len(got) == sub.received - sub.overflowed
    assert all(isinstance(p, MocapPose) and p.body == body for p in got)
