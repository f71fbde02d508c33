"""The live status view renders a frame from the onboard's status, state and events."""

from __future__ import annotations

import threading
import time

from rich.console import Console

from groundstation.config import GroundConfig
from groundstation.ground import GroundStation
from groundstation.view import StatusView
from mavp.wire import EventMsg, StatusMsg, VehicleState, encode, key

from ._helpers import VEHICLE, StandInOnboard, wait_for


def render(view: StatusView) -> str:
    console = Console(record=True, width=140, color_system=None)
    console.print(view.render())
    return console.export_text()


def status(clearance: float = 0.42) -> StatusMsg:
    return StatusMsg(stamp_s=1.0, flight_state="FLYING", link_ok=True, mocap_age_s=0.008, solve_ms=12.5,
                     planner_status="solved", planner_failures=2, loop_ms=31.0, deadline_misses=1,
                     latency_ms=3.2, nearest_clearance_m=clearance)


def test_a_frame_shows_mode_flight_state_health_solve_time_clearance_and_events():
    view = StatusView("mavp1")
    view.on_state(VehicleState(1.0, "FLYING", "GUIDED", True, (0.5, -0.25, 1.2), (0.0, 0.0, 0.0),
                               (0.5, -0.25, 0.2), (0.0, 0.0), True, goal_enu_m=(1.0, 0.0, 1.2), goal_id=7))
    view.on_status(status())
    view.on_event(EventMsg(1.0, "onboard", "goal 7 accepted"))
    view.health.mocap_healthy = False
    view.health.source_kind, view.health.source_status = "vicon", "no answer from vicon at mocap-server.local"
    text = render(view)
    for needle in ["GUIDED", "FLYING", "ARMED", "UNHEALTHY", "no answer from vicon", "12.5 ms", "0.42 m",
                   "solved (2 failures)", "goal 7 accepted", "(+0.50, -0.25, +1.20)", "GONE", "3.2 ms"]:
        assert needle in text, needle


def test_an_empty_view_renders_without_telemetry():
    text = render(StatusView("v9"))
    assert "mavp ground: v9" in text and "(no events yet)" in text


def test_the_station_feeds_the_view_from_the_wire(hub, ground_session):
    cfg = GroundConfig.model_validate({"vehicle": VEHICLE, "log_path": None})
    onboard = StandInOnboard(hub)
    stop = threading.Event()
    with GroundStation(cfg, ground_session) as station:
        th = threading.Thread(target=station.run, kwargs={"stop": stop}, daemon=True)
        th.start()
        pub = hub.declare_publisher(key(VEHICLE, "status"))
        assert wait_for(lambda: (pub.put(encode(status(0.77))), station.view.status is not None)[1])
        hub.put(key(VEHICLE, "events"), encode(EventMsg(time.time(), "onboard", "planner warm")))
        assert wait_for(lambda: any(e.text == "planner warm" for e in station.view.events))
        assert wait_for(lambda: "onboard" in station.view.health.peers)
        text = render(station.view)
        assert "0.77 m" in text and "planner warm" in text and "alive" in text
        assert "waiting for mavp/sim/testv/mocap/*" in text
        stop.set()
        th.join(timeout=5)
        pub.undeclare()
    onboard.close()
