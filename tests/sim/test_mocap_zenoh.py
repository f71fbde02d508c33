"""Mocap over Zenoh: two real peer sessions on loopback, the publisher and the shared subscriber."""

from __future__ import annotations

import time
from collections.abc import Iterator

import msgspec
import pytest
import zenoh

from mavp.wire import MocapPose, MocapSubscriber, encode, mocap_key
from mavp.zenoh_config import free_tcp_port, peer_config
from sim_bridge.mocap import MocapPublisher

VEHICLE = "bebop"


@pytest.fixture
def sessions() -> Iterator[tuple[zenoh.Session, zenoh.Session]]:
    port = free_tcp_port()
    ep = f"tcp/127.0.0.1:{port}"
    with zenoh.open(peer_config(listen=[ep])) as sim, zenoh.open(peer_config(connect=[ep])) as onboard:
        yield sim, onboard


def frame(seq: int) -> list[MocapPose]:
    t = seq / 120.0
    return [MocapPose("vehicle", t, seq, (0.1 * seq, 0.0, 1.0), (1.0, 0.0, 0.0, 0.0)),
            MocapPose("payload", t, seq, (0.1 * seq, 0.0, 0.23)),
            MocapPose("person1", t, seq, (1.0, 1.0, 0.9), (1.0, 0.0, 0.0, 0.0))]


def drain(sub: MocapSubscriber, quiet_s: float = 0.0) -> list[MocapPose]:
    out = []
    while (p := sub.get(timeout_s=quiet_s)) is not None:
        out.append(p)
    return out


def probe_until_connected(pub: MocapPublisher, arrived) -> bool:
    """Routes take a moment to establish: publish frame 0 until something arrives."""
    def once() -> bool:
        pub.publish(frame(0))
        return bool(arrived())
    return wait_for(once)


def wait_for(cond, timeout_s: float = 10.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if cond():
            return True
        time.sleep(0.01)
    return cond()


def test_published_frames_arrive_decoded_and_malformed_messages_are_counted_and_dropped(sessions):
    sim, onboard = sessions
    with MocapSubscriber(onboard, VEHICLE) as sub, MocapPublisher(sim, VEHICLE) as pub:
        assert probe_until_connected(pub, lambda: sub.received)
        drain(sub, quiet_s=0.2)
        for seq in range(1, 21):
            pub.publish(frame(seq))
        assert wait_for(lambda: sub.queue.qsize() >= 60)
        got = drain(sub)
        # in order, the vehicle last in its frame (with it, the frame's other bodies are in: lock-step)
        assert [(p.body, p.frame_seq) for p in got] == [(b, s) for s in range(1, 21)
                                                       for b in ("payload", "person1", "vehicle")]
        before = time.time()
        assert msgspec.structs.replace(got[3], capture_unix_s=None) == frame(2)[1]   # frame 2 payload
        assert got[3].capture_unix_s is not None and got[3].capture_unix_s <= before  # stamped on publish
        n_good, n_bad = sub.received, sub.malformed
        sim.put(mocap_key(VEHICLE, "vehicle"), b"\x93not msgpack of a pose")
        sim.put(mocap_key(VEHICLE, "payload"), encode(MocapPose("vehicle", 0.0, 1, (0.0, 0.0, 0.0))))
        sim.put(mocap_key(VEHICLE, "vehicle"), encode(MocapPose("vehicle", 0.0, 1, (0.0, 0.0, 0.0),
                                                                 (2.0, 0.0, 0.0, 0.0))))
        pub.publish(frame(99))
        assert wait_for(lambda: sub.received >= n_good + 3)
        assert wait_for(lambda: sub.malformed == n_bad + 3)
        assert "quaternion" in (sub.last_error or "")
        assert [p.frame_seq for p in drain(sub)] == [99, 99, 99]


def test_a_subscriber_with_a_callback_sees_only_its_own_vehicle(sessions):
    sim, onboard = sessions
    seen: list[MocapPose] = []
    with MocapSubscriber(onboard, VEHICLE, callback=seen.append) as sub, \
            MocapPublisher(sim, VEHICLE) as pub, MocapPublisher(sim, "other") as other:
        assert probe_until_connected(pub, lambda: seen)
        n = len(seen)
        other.publish(frame(5))
        pub.publish(frame(6))
        assert wait_for(lambda: len(seen) >= n + 3)
        assert all(p.frame_seq != 5 for p in seen)
        assert sub.queue.empty()


def test_keep_latest_drops_the_oldest_poses_for_a_slow_consumer_and_stays_current(sessions):
    """A consumer slower than the stream: on Zenoh's thread it works through every pose, falling further
    behind; with ``keep_latest`` it loses the oldest and the last pose it sees is the last one sent."""
    sim, onboard = sessions

    def flood(keep_latest: int | None) -> tuple[list[int], float, int]:
        seen: list[int] = []

        def slow(p: MocapPose) -> None:
            time.sleep(0.002)  # 2 ms a pose: 500 poses/s at best
            seen.append(p.frame_seq)

        with MocapSubscriber(onboard, VEHICLE, callback=slow, keep_latest=keep_latest) as sub, \
                MocapPublisher(sim, VEHICLE) as pub:
            assert probe_until_connected(pub, lambda: seen)
            n = -1
            while n != len(seen):  # the probes worked through
                n = len(seen)
                time.sleep(0.3)
            seen.clear()
            for seq in range(1, 401):  # 1200 poses at once: 2.4 s of work for the slow consumer
                pub.publish(frame(seq))
            t0 = time.monotonic()
            assert wait_for(lambda: 400 in seen, 30.0)
            took = time.monotonic() - t0
            assert sub.callback_errors == 0
        return [q for q in seen if q > 0], took, sub.superseded

    every, slow_s, _ = flood(None)
    latest, fast_s, superseded = flood(16)
    assert sorted(every) == every and len(every) > 1100           # all (one lost under the flood, seen once), ...
    assert slow_s > 2.0                                            # ... and seconds late
    assert latest[-3:] == [400] * 3 and len(latest) < 200         # the newest of each body, most old ones dropped
    assert superseded > 0                                          # (some for a newer pose in the same batch)
    assert sorted(latest) == latest                                # (still in order)
    assert fast_s < slow_s / 3


def test_keep_latest_needs_a_callback(sessions):
    _, onboard = sessions
    with pytest.raises(ValueError, match="callback"):
        MocapSubscriber(onboard, VEHICLE, keep_latest=8)
