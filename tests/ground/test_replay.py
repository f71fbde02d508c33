"""Replay of the mocap in an MCAP flight log: order, timing, loops, and a ground log that replays itself."""

from __future__ import annotations

import threading
from pathlib import Path

import pytest

from groundstation.config import GroundConfig
from groundstation.frames import RawBody
from groundstation.ground import GroundStation
from groundstation.sources import MocapSource, ReplaySource
from mavp.flightlog import FlightLog, read_records
from mavp.mocaplog import log_mocap, mocap_record, pose_from_record, read_mocap
from mavp.wire import MocapPose, MocapSubscriber, WireError

from ._helpers import VEHICLE, wait_for

STAMPS = [10.0, 10.01, 10.02, 10.05, 10.06]   # a 30 ms gap (a lost frame or two) in the middle


def poses() -> list[MocapPose]:
    out = []
    for k, t in enumerate(STAMPS):
        out.append(MocapPose("vehicle", t, 100 + k, (0.1 * k, 0.0, 1.0), (1.0, 0.0, 0.0, 0.0)))
        out.append(MocapPose("payload", t, 100 + k, (0.1 * k, 0.0, 0.2)))
    return out


def write_log(path: Path) -> None:
    with FlightLog(path, "onboard") as log:
        for p in poses():
            log_mocap(log, p)
            log.record("/onboard/cycle", {"solve_ms": 3.0})   # other topics are skipped
        log.record("/mocap/vehicle", {"body": "vehicle", "stamp_s": "soon"})   # malformed


class FakeClock:
    def __init__(self) -> None:
        self.t = 500.0

    def __call__(self) -> float:
        return self.t

    def sleep(self, dt: float) -> None:
        self.t += dt


def test_the_record_format_round_trips_a_pose_and_refuses_a_bad_one():
    p = poses()[2]
    assert pose_from_record(mocap_record(p)) == p
    assert pose_from_record({**mocap_record(p), "type": "mocap_pose"}) == p
    with pytest.raises(WireError):
        pose_from_record({**mocap_record(p), "pos_enu_m": [None, 0.0, 1.0]})


def test_replay_releases_the_poses_in_order_at_their_stamp_offsets(tmp_path: Path):
    path = tmp_path / "flight.mcap"
    write_log(path)
    clock = FakeClock()
    src = ReplaySource(path, clock=clock, sleep=clock.sleep)
    assert isinstance(src, MocapSource)
    src.start()
    released: list[tuple[float, str, float]] = []
    while not src.finished:
        for b in src.poll(timeout_s=1.0):
            released.append((clock.t - 500.0, b.name, b.stamp_s))
    assert [(n, s) for _, n, s in released] == [(p.body, p.stamp_s) for p in poses()]
    for t_rel, _, stamp in released:   # each pose released exactly when its offset came
        assert t_rel == pytest.approx(stamp - STAMPS[0], abs=1e-9)
    assert src.malformed == 1


def test_replay_at_double_speed_halves_the_offsets_and_a_loop_keeps_stamps_increasing(tmp_path: Path):
    path = tmp_path / "flight.mcap"
    write_log(path)
    clock = FakeClock()
    src = ReplaySource(path, speed=2.0, loop=True, clock=clock, sleep=clock.sleep)
    src.start()
    out: list[tuple[float, RawBody]] = []
    while len(out) < 2 * len(STAMPS) * 2:
        out += [(clock.t - 500.0, b) for b in src.poll(timeout_s=1.0)]
    vehicle = [(t, b.stamp_s) for t, b in out if b.name == "vehicle"]
    stamps = [s for _, s in vehicle]
    assert stamps == sorted(stamps) and len(set(stamps)) == len(stamps)
    assert stamps[len(STAMPS)] == pytest.approx(STAMPS[-1] + 0.01)   # next pass: one frame period later
    for t, s in vehicle:
        assert t == pytest.approx((s - STAMPS[0]) / 2.0, abs=1e-9)


def test_the_ground_station_replays_a_log_onto_the_wire_and_its_own_log_replays_the_same(
        tmp_path: Path, hub, ground_session):
    src_log, ground_log = tmp_path / "in.mcap", tmp_path / "ground.mcap"
    write_log(src_log)
    cfg = GroundConfig.model_validate({"vehicle": VEHICLE, "log_path": None,
                                       "mocap": {"kind": "replay", "log_path": str(src_log), "loop": True}})
    stop = threading.Event()
    with MocapSubscriber(hub, VEHICLE) as out:
        log = FlightLog(ground_log, "ground")
        with GroundStation(cfg, ground_session, log=log) as station:
            th = threading.Thread(target=station.run, kwargs={"stop": stop}, daemon=True)
            th.start()
            # the first pass may go out before the route to the subscriber exists; later passes arrive
            assert wait_for(lambda: out.queue.qsize() >= 3 * len(STAMPS) * 2)
            stop.set()
            th.join(timeout=5)
        log.close()
    got = []
    while (p := out.get(timeout_s=0.1)) is not None:
        got.append(p)
    stamps = [p.stamp_s for p in got if p.body == "vehicle"]
    assert stamps == sorted(stamps)
    one_pass = [(p.body, p.frame_seq, p.pos_enu_m) for p in poses()]
    first_full = next(i for i, p in enumerate(got) if p.body == "vehicle" and p.frame_seq == 100)
    assert [(p.body, p.frame_seq, p.pos_enu_m) for p in got[first_full:first_full + len(one_pass)]] == one_pass
    logged = [p for _, p in read_mocap(ground_log)]
    assert all(p is not None for p in logged)
    assert [(p.body, p.frame_seq, p.pos_enu_m) for p in logged[:len(one_pass)] if p] == one_pass
    topics = {r.topic for r in read_records(ground_log)}
    assert {"/mocap/vehicle", "/mocap/payload", "/events", "/ground/people", "/ground/health"} <= topics
