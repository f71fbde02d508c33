"""Real mocap systems through ``motioncapture``, in a watched child process.

A Vicon connect to a port where nothing listens blocks inside the SDK holding the GIL (which is why the
client runs in a child process); the source must stay responsive, report the connect as overdue and
unhealthy, and kill the child on stop. Qualisys raises at once; the mock system delivers frames.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from groundstation.frames import RawBody
from groundstation.sources import MocapSource, MotionCaptureSource
from mavp.zenoh_config import free_tcp_port

from ._helpers import wait_for

pytest.importorskip("motioncapture")


def test_a_vicon_connect_that_blocks_is_reported_unhealthy_by_the_watchdog_and_never_hangs():
    src = MotionCaptureSource("vicon", f"127.0.0.1:{free_tcp_port()}", connect_timeout_s=0.5)
    assert isinstance(src, MocapSource)
    src.start()
    try:
        assert wait_for(lambda: src.connect_overdue, timeout_s=20.0)
        assert not src.healthy
        assert src.state == "connecting" and src.child_alive   # it indeed blocks (does not error)
        assert "no answer from vicon at 127.0.0.1" in src.status
        assert src.poll(timeout_s=0.05) == []                  # the caller is not blocked
    finally:
        src.stop()
    assert not src.child_alive and src.state == "stopped"


def test_a_qualisys_connect_that_raises_is_reported_and_retried():
    src = MotionCaptureSource("qualisys", "127.0.0.1", connect_timeout_s=5.0, reconnect_s=0.2)
    src.start()
    try:
        assert wait_for(lambda: src.state == "error" and src.connects >= 2, timeout_s=20.0)
        assert not src.healthy
        assert "qualisys at 127.0.0.1 failed" in src.status and "QTM" in src.status
    finally:
        src.stop()


def test_the_mock_system_delivers_stamped_frames_of_its_rigid_bodies():
    src = MotionCaptureSource("mock", options={"rigid_bodies": "cf1(1,2,3,1,0,0,0);hat(0,0.5,1.7,1,0,0,0)"},
                              frame_timeout_s=1.0)
    t_start = time.time()
    src.start()
    try:
        bodies: list[RawBody] = []

        def collect() -> bool:
            bodies.extend(src.poll(0.05))
            return len(bodies) >= 20
        assert wait_for(collect, timeout_s=20.0)
        assert src.healthy and "ok" in src.status
        cf1 = [b for b in bodies if b.name == "cf1"]
        assert cf1 and {b.name for b in bodies} == {"cf1", "hat"}
        assert np.allclose(cf1[0].pos_m, (1.0, 2.0, 3.0)) and cf1[0].q_wxyz == (1.0, 0.0, 0.0, 0.0)
        seqs = [b.frame_seq for b in cf1]
        assert seqs == sorted(seqs) and len(set(seqs)) == len(seqs)
        assert all(b.stamp_s >= t_start for b in cf1)           # stamped on receipt, wall clock
    finally:
        src.stop()


def test_every_mocap_source_implements_the_protocol_and_is_unhealthy_before_its_first_frame(tmp_path, hub):
    from groundstation.sources import ReplaySource, SimSource
    from mavp.flightlog import FlightLog

    log = tmp_path / "empty.mcap"
    FlightLog(log, "test").close()
    sources: list[MocapSource] = [MotionCaptureSource("mock"), SimSource(hub, "v1"), ReplaySource(log)]
    for src in sources:
        assert isinstance(src, MocapSource), type(src).__name__
        assert not src.healthy and src.last_frame_age_s == float("inf") and src.malformed == 0
        assert src.status
        assert src.poll(0.0) == []
