"""The ground station republishes the simulator's raw mocap as the vehicle stream, over real Zenoh peers."""

from __future__ import annotations

from typing import Any

import numpy as np
import zenoh

from groundstation.config import GroundConfig
from groundstation.ground import GroundStation
from mavp.wire import MocapPose, MocapSubscriber, ObstacleList, alive_key, decode, encode, key, sim_mocap_key

from ._helpers import VEHICLE, StandInOnboard, running, wait_for

CONFIG = GroundConfig.model_validate({
    "vehicle": VEHICLE, "log_path": None,
    "mocap": {"kind": "sim"},
    "frame": {"rotation": "y_up", "translation_m": [0.0, 0.0, 0.1]},
    "bodies": {"vehicle": "bebop", "payload": "load", "rename": {"helmet1": "alice"}},
    "obstacles": [{"name": "alice", "size_m": [0.4, 0.4, 1.7]}],
    "people_rate_hz": 5.0,
})


def raw_frame(seq: int) -> list[MocapPose]:
    """What a Y-up mocap system would say: up is +Y, mocap +Z is ENU -y."""
    t = seq / 100.0
    return [MocapPose("bebop", t, seq, (0.01 * seq, 1.0, -0.5), (1.0, 0.0, 0.0, 0.0)),
            MocapPose("load", t, seq, (0.01 * seq, 0.2, -0.5)),
            MocapPose("helmet1", t, seq, (2.0, 1.7, 1.0), (1.0, 0.0, 0.0, 0.0)),
            MocapPose("stranger", t, seq, (-2.0, 0.9, 0.0), (1.0, 0.0, 0.0, 0.0))]


def put_frame(sim: Any, frame: list[MocapPose]) -> None:
    for p in frame:
        sim.put(sim_mocap_key(VEHICLE, p.body), encode(p))


def test_raw_sim_mocap_comes_out_on_the_vehicle_stream_mapped_and_transformed(hub, ground_session):
    people: list[ObstacleList] = []

    def on_people(sample: Any) -> None:
        msg = decode(bytes(sample.payload.to_bytes()), ObstacleList)
        if isinstance(msg, ObstacleList):
            people.append(msg)
    people_sub = hub.declare_subscriber(key(VEHICLE, "people"), on_people)
    alive: list[str] = []
    live_sub = hub.liveliness().declare_subscriber(
        alive_key(VEHICLE), lambda s: alive.append(f"{s.kind}:{str(s.key_expr).rsplit('/', 1)[-1]}"),
        history=True)
    station = GroundStation(CONFIG, ground_session)
    with MocapSubscriber(hub, VEHICLE) as out, running(station):
        assert wait_for(lambda: f"{zenoh.SampleKind.PUT}:ground" in alive)

        def probe() -> bool:
            put_frame(hub, raw_frame(0))
            return out.received > 0
        assert wait_for(probe)
        while out.get(timeout_s=0.3) is not None:
            pass
        for seq in range(1, 11):
            put_frame(hub, raw_frame(seq))
        assert wait_for(lambda: out.queue.qsize() >= 40)
        got: list[MocapPose] = []
        while (p := out.get(timeout_s=0.2)) is not None:
            got.append(p)
        assert [(p.body, p.frame_seq) for p in got[:4]] == [("vehicle", 1), ("payload", 1), ("alice", 1),
                                                             ("stranger", 1)]
        assert [p.frame_seq for p in got if p.body == "vehicle"] == list(range(1, 11))
        veh = [p for p in got if p.body == "vehicle"][4]   # seq 5: mocap (0.05, 1.0, -0.5)
        assert np.allclose(veh.pos_enu_m, (0.05, 0.5, 1.1))   # ENU = (x, -z, y) + (0, 0, 0.1)
        assert veh.stamp_s == 0.05 and veh.q_wxyz_body_to_enu is not None
        assert np.allclose(veh.q_wxyz_body_to_enu, (1, 0, 0, 0))
        alice = next(p for p in got if p.body == "alice")
        assert np.allclose(alice.pos_enu_m, (2.0, -1.0, 1.8))
        assert next(p for p in got if p.body == "payload").q_wxyz_body_to_enu is None

        assert wait_for(lambda: any(len(m.obstacles) == 2 for m in people))
        listed = {o.name: o for o in next(m for m in people if len(m.obstacles) == 2).obstacles}
        assert listed["alice"].size_m == (0.4, 0.4, 1.7)
        assert listed["stranger"].kind == "person" and listed["stranger"].size_m == (0.5, 0.5, 1.8)
    assert wait_for(lambda: f"{zenoh.SampleKind.DELETE}:ground" in alive)
    people_sub.undeclare()
    live_sub.undeclare()


def test_malformed_sim_messages_are_counted_and_dropped_and_the_stream_goes_on(hub, ground_session):
    station = GroundStation(CONFIG, ground_session)
    with MocapSubscriber(hub, VEHICLE) as out, running(station):
        def probe() -> bool:
            put_frame(hub, raw_frame(0))
            return out.received > 0
        assert wait_for(probe)
        before = station.malformed()
        hub.put(sim_mocap_key(VEHICLE, "bebop"), b"\x01\x02 not a pose")
        hub.put(sim_mocap_key(VEHICLE, "bebop"), encode(MocapPose("load", 0.0, 1, (0.0, 0.0, 0.0))))
        hub.put(key(VEHICLE, "state"), b"garbage state")
        assert wait_for(lambda: station.malformed() >= before + 3)
        n = out.received
        put_frame(hub, raw_frame(50))
        assert wait_for(lambda: out.received >= n + 4)


def test_a_vanished_onboard_process_is_reported_as_an_event(hub, ground_session):
    station = GroundStation(CONFIG, ground_session)
    with running(station):
        onboard = StandInOnboard(hub)
        assert wait_for(lambda: "onboard" in station.client.peers)
        onboard.close()
        assert wait_for(lambda: any("onboard process vanished" in e.text for e in station.view.events))
        assert "onboard" not in station.client.peers
