"""The ground station's web server over real HTTP and real Zenoh: goals and commands reach the onboard side,
its verdict comes back, invalid or cross-site requests send nothing, and the stream carries the scene."""

from __future__ import annotations

import http.client
import json
import math
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

import pytest
import zenoh

from groundstation.config import GroundConfig
from groundstation.ground import GroundStation
from groundstation.web import WebServerError
from mavp.flightlog import FlightLog, read_records
from mavp.schema import ConfigError, load_model
from mavp.wire import MocapPose, PlanMsg, encode, key, sim_mocap_key
from mavp.zenoh_config import free_tcp_port
from tests.ground._helpers import VEHICLE, StandInOnboard, running, wait_for

ALICE_SIZE_M = (0.4, 0.6, 1.7)


def config(port: int, **changes: Any) -> GroundConfig:
    return GroundConfig.model_validate({
        "vehicle": VEHICLE, "log_path": None, "mocap": {"kind": "sim"}, "query_timeout_s": 1.0,
        "obstacles": [{"name": "alice", "size_m": list(ALICE_SIZE_M)}], "people_rate_hz": 20.0,
        "web": {"enabled": True, "port": port, "obstacle_buffer_m": 0.2}, **changes})


def request(port: int, method: str, path: str, body: Any = None, headers: dict[str, str] | None = None,
            raw: bytes | None = None) -> tuple[int, Any]:
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
    try:
        data = raw if raw is not None else (None if body is None else json.dumps(body).encode())
        hdrs = {"Content-Type": "application/json"} if data is not None else {}
        hdrs.update(headers or {})
        conn.request(method, path, body=data, headers=hdrs)
        resp = conn.getresponse()
        payload = resp.read()
        ctype = resp.getheader("Content-Type") or ""
        return resp.status, json.loads(payload) if ctype.startswith("application/json") else payload
    finally:
        conn.close()


def in_workspace(req: Any) -> tuple[bool, str]:
    """The stand-in onboard rule: goals with |x| <= 3 m are accepted, others refused with a reason."""
    if hasattr(req, "pos_enu_m") and abs(req.pos_enu_m[0]) > 3.0:
        return False, f"goal {req.pos_enu_m} is outside the workspace"
    return True, ""


def test_a_goal_from_the_page_reaches_the_onboard_side_and_its_verdict_comes_back_and_is_logged(
        hub: zenoh.Session, ground_session: zenoh.Session, tmp_path: Path) -> None:
    port = free_tcp_port()
    onboard = StandInOnboard(hub, decide=in_workspace)
    flog = FlightLog(tmp_path / "ground.mcap", "ground")
    with running(GroundStation(config(port), ground_session, log=flog)):
        status, reply = request(port, "POST", "/api/goal", {"x": 1.25, "y": -0.5, "z": 1.2})
        assert status == 200 and reply["accepted"] and reply["answered"], reply
        assert onboard.goals[-1].pos_enu_m == (1.25, -0.5, 1.2)
        status, reply = request(port, "POST", "/api/goal", {"x": 3.5, "y": 0.0, "z": 1.2})
        assert status == 200 and not reply["accepted"] and "outside the workspace" in reply["reason"]
        status, reply = request(port, "POST", "/api/command", {"name": "land"})
        assert status == 200 and reply["accepted"] and onboard.commands[-1].command == "land"
        # every page sees the last verdict in its snapshot
        _, snap = request(port, "GET", "/api/snapshot")
        assert snap["last_reply"]["what"] == "land" and snap["last_reply"]["accepted"]
        goal_ids = [g.goal_id for g in onboard.goals]
        assert goal_ids == sorted(set(goal_ids)), "each click is a new goal (increasing goal_id)"
    onboard.close()
    flog.close()
    goals = [r.data for r in read_records(tmp_path / "ground.mcap", topics={"/ground/goal"}) if r.data is not None]
    cmds = [r.data for r in read_records(tmp_path / "ground.mcap", topics={"/ground/cmd"}) if r.data is not None]
    assert [(g["pos_enu_m"], g["accepted"]) for g in goals] == [([1.25, -0.5, 1.2], True), ([3.5, 0.0, 1.2], False)]
    assert cmds == [{"command": "land", "accepted": True, "reason": ""}]


def test_invalid_and_cross_site_requests_are_refused_and_send_nothing(
        hub: zenoh.Session, ground_session: zenoh.Session) -> None:
    port = free_tcp_port()
    onboard = StandInOnboard(hub)
    with running(GroundStation(config(port), ground_session)):
        refused = [
            request(port, "POST", "/api/goal", raw=b'{"x": NaN, "y": 0, "z": 1}'),        # non-finite
            request(port, "POST", "/api/goal", {"x": 1.0, "y": 0.0}),                      # no z
            request(port, "POST", "/api/goal", {"x": "1", "y": [0], "z": 1}),              # not numbers
            request(port, "POST", "/api/goal", raw=b"x=1&y=0&z=1"),                        # not JSON
            request(port, "POST", "/api/command", {"name": "selfdestruct"}),               # unknown command
            request(port, "POST", "/api/command", {"name": "land"},
                    headers={"Content-Type": "text/plain"}),                               # a form post
            request(port, "POST", "/api/command", {"name": "land"},
                    headers={"Origin": "http://evil.example"}),                            # another site
            request(port, "POST", "/api/command", {"name": "land"},
                    headers={"Host": "evil.example:80"}),                                  # DNS rebinding
        ]
        assert [code for code, _ in refused] == [400, 400, 400, 400, 400, 415, 403, 403]
        assert all(not body["accepted"] and body["reason"] for _, body in refused)
        assert "non-finite" in refused[0][1]["reason"] and "commands:" in refused[4][1]["reason"]
        time.sleep(0.2)
        assert onboard.goals == [] and onboard.commands == []
        code, page = request(port, "GET", "/")
        assert code == 200 and b'<canvas id="top"' in page and b'<canvas id="side"' in page
    onboard.close()


def test_a_command_nobody_answers_comes_back_as_no_answer(ground_session: zenoh.Session) -> None:
    port = free_tcp_port()
    with running(GroundStation(config(port, query_timeout_s=0.3), ground_session)):
        code, reply = request(port, "POST", "/api/command", {"name": "hold"})
    assert code == 200 and not reply["accepted"] and not reply["answered"]
    assert "no onboard process answered" in reply["reason"]


def read_stream(port: int, n: int, timeout_s: float = 10.0) -> list[dict[str, Any]]:
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=timeout_s)
    try:
        conn.request("GET", "/api/stream")
        resp = conn.getresponse()
        assert resp.getheader("Content-Type") == "text/event-stream"
        out: list[dict[str, Any]] = []
        while len(out) < n:
            line = resp.fp.readline()
            if line.startswith(b"data: "):
                out.append(json.loads(line[6:]))
        return out
    finally:
        conn.close()


def test_the_stream_carries_the_vehicle_the_plan_and_each_person_with_cuboid_and_ellipsoid(
        hub: zenoh.Session, ground_session: zenoh.Session) -> None:
    port = free_tcp_port()
    onboard = StandInOnboard(hub)
    plan_pub = hub.declare_publisher(key(VEHICLE, "plan"))
    plan = PlanMsg(stamp_s=1.0, dt_s=0.05, quad_enu_m=[(0.0, 0.0, 1.0), (0.1, 0.0, 1.0)],
                   payload_enu_m=[(0.0, 0.0, 0.0), (0.1, 0.0, 0.0)], status="ITERATE")
    with running(GroundStation(config(port), ground_session)):
        def feed() -> bool:   # the simulator's raw mocap of a person, the onboard's state and plan
            hub.put(sim_mocap_key(VEHICLE, "alice"), encode(MocapPose("alice", time.time(), 1, (1.0, -0.5, 0.85),
                                                                      (1.0, 0.0, 0.0, 0.0))))
            onboard.publish_state((0.5, 0.25, 1.1))
            plan_pub.put(encode(plan))
            _, s = request(port, "GET", "/api/snapshot")
            return bool(s["people"] and s["state"] and s["plan"] and s["people"][0]["size_m"] == list(ALICE_SIZE_M))
        assert wait_for(feed, 10.0)
        stop = threading.Event()
        feeder = threading.Thread(target=lambda: [feed() for _ in iter(lambda: stop.wait(0.05), True)], daemon=True)
        feeder.start()   # keep the plan fresh (it is dropped after 0.5 s) while the stream is read
        try:
            snaps = read_stream(port, 3)
        finally:
            stop.set()
            feeder.join(timeout=5)
    onboard.close()
    plan_pub.undeclare()
    s = snaps[-1]
    assert s["state"]["pos_enu_m"] == [0.5, 0.25, 1.1] and s["state"]["payload_pos_enu_m"] == [0.5, 0.25, 1.1 - 1.0]
    assert s["plan"]["quad_enu_m"] == [[0.0, 0.0, 1.0], [0.1, 0.0, 1.0]]
    assert s["onboard_alive"] and s["view"]["obstacle_buffer_m"] == 0.2
    alice = s["people"][0]
    assert alice["name"] == "alice" and alice["center_m"] == [1.0, -0.5, 0.85]
    # S_o passes through the cuboid's corners, grown by beta_o: the corner is on the shrunk ellipsoid
    corner = [d / 2 for d in alice["size_m"]]
    shrunk = [a - 0.2 for a in alice["axes_m"]]
    assert math.isclose(sum((c / a) ** 2 for c, a in zip(corner, shrunk, strict=True)), 1.0, rel_tol=1e-9)


def test_the_web_host_must_be_loopback_and_a_taken_port_is_a_clear_error(ground_session: zenoh.Session) -> None:
    with pytest.raises(ConfigError, match="not a loopback address"):
        load_model(GroundConfig, {"web": {"enabled": True, "host": "ground-pc.local"}})
    with pytest.raises(ConfigError, match="legal keys"):
        load_model(GroundConfig, {"web": {"enable": True}})
    assert load_model(GroundConfig, {"web": {"host": "::1"}}).web.host == "::1"
    port = free_tcp_port()
    with running(GroundStation(config(port), ground_session)) as first:
        assert first.web is not None and first.web.port == port
        second = GroundStation(config(port), ground_session)
        with pytest.raises(WebServerError, match=f"127.0.0.1:{port}"):
            second.start()
        second.close()


def test_mavp_ground_with_web_port_serves_the_page_until_it_stops(endpoint: str) -> None:
    port = free_tcp_port()
    proc = subprocess.Popen([sys.executable, "-m", "mavp.cli", "ground", "--listen", endpoint, "--no-view",
                             "--no-log", "--web-port", str(port), "--duration", "2"],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    try:
        def page() -> bool:
            try:
                return request(port, "GET", "/")[0] == 200
            except OSError:
                return False
        assert wait_for(page, 20.0)
        out, _ = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, out.decode()
    assert f"web: http://127.0.0.1:{port}/" in out.decode()
    with pytest.raises(OSError):
        request(port, "GET", "/")
