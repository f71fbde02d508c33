"""The ground station's live Foxglove stream: a WebSocket server on loopback that a client can use."""

from __future__ import annotations

import base64
import json
import os
import socket
import struct
import time
from collections.abc import Iterator

import pytest

from groundstation.live import LiveScene
from mavp.wire import MocapPose, ObstacleInfo, ObstacleList, PlanMsg, VehicleState


class WsClient:
    """A minimal WebSocket client (RFC 6455) speaking Foxglove's protocol; no client library needed."""

    def __init__(self, port: int) -> None:
        self.sock = socket.create_connection(("127.0.0.1", port), timeout=5.0)
        key = base64.b64encode(os.urandom(16)).decode()
        self.sock.sendall((f"GET / HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\n"
                           f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n"
                           "Sec-WebSocket-Protocol: foxglove.sdk.v1\r\n\r\n").encode())
        self.buf = b""
        while b"\r\n\r\n" not in self.buf:
            self.buf += self.sock.recv(4096)
        head, self.buf = self.buf.split(b"\r\n\r\n", 1)
        self.status_line = head.split(b"\r\n")[0].decode()

    def _need(self, n: int) -> None:
        while len(self.buf) < n:
            chunk = self.sock.recv(65536)
            if not chunk:
                raise ConnectionError("server closed")
            self.buf += chunk

    def frames(self) -> Iterator[tuple[int, bytes]]:
        while True:
            self._need(2)
            op, n, off = self.buf[0] & 0x0F, self.buf[1] & 0x7F, 2
            if n in (126, 127):
                k = 2 if n == 126 else 8
                self._need(2 + k)
                n, off = int.from_bytes(self.buf[2:2 + k], "big"), 2 + k
            self._need(off + n)
            payload, self.buf = self.buf[off:off + n], self.buf[off + n:]
            yield op, payload

    def send_text(self, text: str) -> None:
        data, mask = text.encode(), os.urandom(4)
        n = len(data)
        head = bytes([0x81, 0x80 | n]) if n < 126 else bytes([0x81, 0x80 | 126]) + struct.pack(">H", n)
        self.sock.sendall(head + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(data)))

    def close(self) -> None:
        self.sock.close()


def state(t: float) -> VehicleState:
    return VehicleState(stamp_s=t, flight_state="nmpc", autopilot_mode="GUIDED", armed=True,
                        pos_enu_m=(0.0, 0.0, 1.9), vel_enu_m_s=(0.0, 0.0, 0.0), payload_pos_enu_m=(0.0, 0.0, 1.13),
                        swing_rad=(0.0, 0.0), estimator_healthy=True, goal_enu_m=(1.5, 0.0, 1.9), goal_id=1)


def test_the_live_scene_serves_the_scene_to_a_websocket_client_on_loopback() -> None:
    live = LiveScene(port=0, rate_hz=1000.0)
    port = live.start()
    try:
        assert live.url == f"ws://127.0.0.1:{port}" and port > 0
        ws = WsClient(port)
        assert ws.status_line.startswith("HTTP/1.1 101")
        frames = ws.frames()
        info = json.loads(next(frames)[1])
        assert info["op"] == "serverInfo" and info["name"] == "mavp ground"
        channels: dict[str, dict] = {}
        while "/scene" not in channels:
            op, payload = next(frames)
            msg = json.loads(payload)
            if msg["op"] == "advertise":
                channels.update({c["topic"]: c for c in msg["channels"]})
        assert channels["/scene"]["schemaName"] == "foxglove.SceneUpdate"
        assert {"/tf", "/scene/status", "/log"} <= set(channels)
        ws.send_text(json.dumps({"op": "subscribe", "subscriptions": [
            {"id": 7, "channelId": channels["/scene/status"]["id"]}]}))
        time.sleep(0.2)   # the subscription reaches the server
        live.on_people(ObstacleList(stamp_s=1.0, obstacles=[ObstacleInfo("walker", (0.4, 0.4, 1.7))]))
        live.on_pose(MocapPose(body="walker", stamp_s=1.0, frame_seq=1, pos_enu_m=(0.0, 1.0, 0.85)))
        live.on_plan(PlanMsg(stamp_s=1.0, dt_s=0.05, quad_enu_m=[(0.0, 0.0, 1.9)] * 19,
                             payload_enu_m=[(0.0, 0.0, 1.13)] * 19, status="ITERATE"))
        live.on_state(state(1.0))
        while True:   # binary "message data": opcode 1, subscription id, log time, then the JSON status
            op, payload = next(frames)
            if op == 2 and payload[0] == 1:
                sub_id = struct.unpack("<I", payload[1:5])[0]
                status = json.loads(payload[13:])
                break
        assert sub_id == 7
        assert status["goal_distance_m"] == pytest.approx(1.5)
        # the walker's cuboid face at y = 0.8; the quadrotor at y = 0 but 1.9 - 1.7 = 0.2 m above its top
        assert status["clearance_m"]["quad"] == pytest.approx(float((0.8**2 + 0.2**2) ** 0.5) - 0.15)
        scene = live.last_scene
        assert scene is not None and scene.people[0].size_m == (0.4, 0.4, 1.7)
        assert len(scene.plan_quad_enu_m) == 19
        ws.close()
    finally:
        live.stop()


def test_people_not_seen_recently_and_stale_plans_leave_the_live_scene() -> None:
    live = LiveScene(port=0, person_timeout_s=0.05, plan_timeout_s=0.05)
    live.on_pose(MocapPose(body="walker", stamp_s=1.0, frame_seq=1, pos_enu_m=(0.0, 1.0, 0.85)))
    live.on_plan(PlanMsg(stamp_s=1.0, dt_s=0.05, quad_enu_m=[(0.0, 0.0, 1.9)], payload_enu_m=[(0.0, 0.0, 1.1)],
                         status="ITERATE"))
    assert [p.name for p in live.scene_state().people] == ["walker"]
    assert live.scene_state().people[0].size_m == (0.5, 0.5, 1.8)   # no ObstacleList yet: the default size
    time.sleep(0.1)
    s = live.scene_state()
    assert s.people == () and s.plan_quad_enu_m == ()


def test_attach_feeds_the_scene_from_the_vehicles_zenoh_keys() -> None:
    import zenoh

    from mavp.wire import encode, key, mocap_key
    from mavp.zenoh_config import peer_config

    with zenoh.open(peer_config(listen=["tcp/127.0.0.1:0"], connect=[])) as session:
        live = LiveScene(port=0)
        live.start()
        try:
            live.attach(session, "mavp1")
            session.put(mocap_key("mavp1", "walker"), encode(MocapPose(body="walker", stamp_s=1.0, frame_seq=1,
                                                                       pos_enu_m=(0.0, 1.0, 0.85))))
            # the two callbacks may run in either order: re-send the state until the scene holds both
            deadline = time.monotonic() + 5.0
            while time.monotonic() < deadline:
                session.put(key("mavp1", "state"), encode(state(1.0)))
                time.sleep(0.05)
                if live.last_scene is not None and live.last_scene.people:
                    break
            assert live.last_scene is not None
            assert [p.name for p in live.last_scene.people] == ["walker"]
            assert live.last_scene.goal_enu_m == (1.5, 0.0, 1.9)
        finally:
            live.stop()
