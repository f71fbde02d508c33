"""The bridge publishes emulated mocap over Zenoh (loopback, explicit endpoints): the vehicle body at its
true position, with the orientation the plant has."""

from __future__ import annotations

import itertools
import time

import numpy as np
import zenoh

from mavp.wire import MocapPose, MocapSubscriber
from mavp.zenoh_config import free_tcp_port, peer_config
from sim_bridge.demo import BridgeProcess, MavClient, free_udp_port


def test_mocap_frames_reach_a_zenoh_subscriber_with_the_vehicle_where_it_is(tmp_path):
    zport, mport = free_tcp_port(), free_udp_port()
    cfg = tmp_path / "bridge.yaml"
    cfg.write_text(f"start_pos_enu_m: [0.5, -0.3, 0.0]\nvehicle_name: simtest\n"
                   f"zenoh_listen: ['tcp/127.0.0.1:{zport}']\nfidelity: {{mocap: {{rate_hz: 50}}}}\n")
    client = MavClient(mport)
    poses: list[MocapPose] = []
    try:
        with BridgeProcess(["--mavlink", f"udpout:127.0.0.1:{mport}", "--config", str(cfg)],
                           tmp_path / "bridge.log"):
            client.connect(timeout_s=30)
            with zenoh.open(peer_config(connect=[f"tcp/127.0.0.1:{zport}"])) as session, \
                    MocapSubscriber(session, "simtest", key_expr="mavp/**") as sub:
                end = time.monotonic() + 20
                while len(poses) < 20 and time.monotonic() < end:
                    p = sub.get(timeout_s=1.0)
                    if p is not None and p.body == "vehicle":
                        poses.append(p)
    finally:
        client.close()
    assert len(poses) >= 20
    assert np.allclose(poses[-1].pos_enu_m, [0.5, -0.3, 0.0], atol=1e-6)
    assert poses[-1].q_wxyz_body_to_enu is not None
    stamps = [p.stamp_s for p in poses]
    assert all(b > a for a, b in itertools.pairwise(stamps))
    assert abs(float(np.median(np.diff(stamps))) - 0.02) < 1e-6          # 50 Hz on the mocap clock
