"""pymavlink, as a ground station, flies the bridge (a real process over UDP): GUIDED, arm, take off to
1 m, hold, land, auto-disarm; the demo's MCAP log and report come out of the same flight."""

from __future__ import annotations

import json

import pytest
from mcap.reader import make_reader

from sim_bridge.demo import run_demo


def _check_flight(f: dict) -> None:
    assert 0.95 <= f["max_altitude_m"] <= 1.15
    assert abs(f["hover_mean_alt_error_m"]) < 0.02
    assert f["hover_max_abs_alt_error_m"] < 0.05
    assert f["hover_samples"] > 20
    assert f["disarmed_after_landing"] and abs(f["final_altitude_m"]) < 0.01
    # 1 m at LAND_SPEED 0.5 m/s is 2 s, plus the 1 s land detector
    assert 2.5 <= f["landing_time_s"] <= 5.0


def test_pymavlink_flies_take_off_hover_land_in_lockstep_and_the_demo_logs_it(tmp_path):
    f = run_demo(tmp_path, lockstep=True, hover_s=5.0)
    _check_flight(f)
    assert f["truth_max_altitude_m"] == pytest.approx(f["max_altitude_m"], abs=1e-3)
    report = (tmp_path / "report.md").read_text()
    assert "max altitude" in report and "landing time" in report
    with open(tmp_path / "flight.mcap", "rb") as fh:
        reader = make_reader(fh)
        summary = reader.get_summary()
        assert summary is not None
        schemas = {s.name for s in summary.schemas.values()}
        assert {"mavlink.LOCAL_POSITION_NED", "mavlink.HEARTBEAT", "mavlink.COMMAND_ACK"} <= schemas
        downs = [json.loads(m.data)["z"] for _, ch, m in reader.iter_messages()
                 if ch.topic == "/mavlink/LOCAL_POSITION_NED"]
    assert min(downs) == pytest.approx(-f["max_altitude_m"], abs=1e-6)
    truth = json.loads((tmp_path / "truth.json").read_text())
    assert truth["final"]["armed"] is False and truth["final"]["mode"] == "LAND"


def test_pymavlink_flies_the_same_mission_in_real_time_at_four_times_speed(tmp_path):
    f = run_demo(tmp_path, lockstep=False, speed=4.0, hover_s=4.0)
    _check_flight(f)
