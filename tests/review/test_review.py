"""``mavp review``: a report from a real ``mavp sim`` log, and clear refusals of files that are not ours."""

from __future__ import annotations

import json
import re
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import typer
from typer.testing import CliRunner

from mavp.flightlog import read_records
from mavp.review.analysis import mocap
from mavp.review.cli import review
from mavp.review.figures import FIGURES

app = typer.Typer()
app.command("review")(review)


@app.command("version")
def _version() -> None:  # a second command keeps typer from collapsing the app into `review`
    pass


def run_review(*args: str) -> Any:
    return CliRunner().invoke(app, ["review", *args])


@pytest.fixture(scope="module")
def report(sim_dir: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("review_report")
    res = run_review(str(sim_dir), "--out", str(out))
    assert res.exit_code == 0, res.output
    return out


def test_the_report_of_a_sim_run_has_every_figure_as_a_png_it_links(report: Path) -> None:
    text = (report / "report.md").read_text()
    assert len(FIGURES) == 10
    for name, title in FIGURES:
        png = report / name
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
        assert png.stat().st_size > 5000, name   # a drawn figure, not an empty canvas
        assert f"![{title}]({name})" in text


def test_the_printed_solve_time_median_is_the_median_of_the_logged_solves(report: Path, sim_dir: Path) -> None:
    solves = [r.data["plan"]["solve_ms"] for r in read_records(sim_dir / "onboard.mcap", {"/onboard/cycle"})
              if r.data and r.data.get("plan")]
    text = (report / "report.md").read_text()
    m = re.search(r"solve time \[ms\]: median ([0-9.]+), p99 ([0-9.]+), max ([0-9.]+) \((\d+) solves\)", text)
    assert m is not None, "planner line missing"
    assert m.group(1) == f"{np.median(solves):.3f}"
    assert m.group(3) == f"{max(solves):.3f}"
    assert int(m.group(4)) == len(solves)


def test_time_to_goal_from_the_truth_agrees_with_the_sim_metrics(report: Path, sim_dir: Path) -> None:
    """Two computations of the thesis' time-to-goal (mavp.sim.metrics and the review) on the same truth."""
    summary = json.loads((report / "summary.json").read_text())
    metrics = json.loads((sim_dir / "metrics.json").read_text())
    assert summary["goal"]["time_to_goal_truth_s"] == pytest.approx(metrics["time_to_goal_s"], abs=1e-6)
    # the estimate's crossing of 0.2 m lies within a few control periods of the truth's
    assert summary["goal"]["time_to_goal_s"] == pytest.approx(metrics["time_to_goal_s"], abs=0.15)


def test_the_cable_length_is_reviewed_from_the_log(report: Path, sim_dir: Path) -> None:
    cycles = [r.data for r in read_records(sim_dir / "onboard.mcap", {"/onboard/cycle"}) if r.data]
    lengths = [c["estimate"]["cable_length_m"] for c in cycles if c.get("estimate")]
    s = json.loads((report / "summary.json").read_text())
    assert s["nis"]["cable_length_m"] == {"first_m": lengths[0], "last_m": lengths[-1]}
    # the simulator's cable is the configured one here (no mismatch): measured, it stays that to noise
    assert lengths[0] == pytest.approx(0.77) and lengths[-1] == pytest.approx(0.77, abs=1e-3)
    assert "cable length used: 0.7700 m at the start" in (report / "report.md").read_text()


def test_clearance_from_estimate_and_mocap_matches_the_simulators_truth(report: Path) -> None:
    """Metric clearance (cuboid distance minus body radius) from logged data vs sim_bridge.clearance truth."""
    s = json.loads((report / "summary.json").read_text())["clearance"]
    person = s["people"]["person1"]
    assert person["size_m"] == [0.5, 0.5, 1.8]          # from the ground log's /ground/people
    for body in ("quad", "payload"):
        assert person[body]["min_m"] == pytest.approx(s["truth_min_m"][body], abs=0.03)


def test_mocap_dropouts_are_found_from_stamp_gaps_and_frame_seq(flight: Any) -> None:
    ms = flight.mocap["vehicle"]
    keep = np.ones(ms.stamp_s.size, bool)
    keep[500:506] = False                                 # six frames lost
    cut = replace(ms, log_time_ns=ms.log_time_ns[keep], stamp_s=ms.stamp_s[keep], frame_seq=ms.frame_seq[keep],
                  pos_enu_m=ms.pos_enu_m[keep], q_wxyz=ms.q_wxyz[keep])
    before = mocap(flight)["summary"]
    after = mocap(replace(flight, mocap={**flight.mocap, "vehicle": cut}))["summary"]
    nominal_ms = 1e3 / after["nominal_rate_hz"]
    assert after["dropouts"] == before["dropouts"] + 1
    assert after["missing_frames_by_seq"] == before["missing_frames_by_seq"] + 6
    assert after["longest_gap_ms"] == pytest.approx(7 * nominal_ms, rel=1e-6)


def test_a_file_that_is_not_mcap_is_refused_with_exit_code_2(tmp_path: Path) -> None:
    p = tmp_path / "notes.mcap"
    p.write_text("not a log\n")
    res = run_review(str(p), "--out", str(tmp_path / "out"))
    assert res.exit_code == 2
    assert "is not an MCAP file" in res.output
    assert not (tmp_path / "out").exists()


def test_a_foreign_mcap_is_refused_with_exit_code_2(tmp_path: Path) -> None:
    from mcap.writer import Writer

    p = tmp_path / "foreign.mcap"
    with p.open("wb") as f:
        w = Writer(f)
        w.start(profile="", library="someone-else")
        sid = w.register_schema(name="Pose", encoding="jsonschema", data=b"{}")
        cid = w.register_channel(topic="/pose", message_encoding="json", schema_id=sid)
        w.add_message(channel_id=cid, log_time=1, publish_time=1, data=b'{"x": 1}')
        w.finish()
    res = run_review(str(p), "--out", str(tmp_path / "out"))
    assert res.exit_code == 2
    assert "is an MCAP file but not a MAVP flight log" in res.output


def test_the_ground_log_is_refused_with_a_pointer_to_the_onboard_log(sim_dir: Path, tmp_path: Path) -> None:
    res = run_review(str(sim_dir / "ground.mcap"), "--out", str(tmp_path / "out"))
    assert res.exit_code == 2
    assert "'ground' process" in res.output and "onboard.mcap" in res.output


def test_an_autopilot_attitude_in_the_log_is_mapped_to_the_models_tilt(flight: Any) -> None:
    """With the nose east (NED yaw 90 deg) a nose-up NED pitch is a negative model pitch, a right roll a
    positive model roll (mavp.frames); climb is minus the NED down velocity."""
    from mavp.review.analysis import attitude

    c = flight.cycles
    att = np.zeros((c.n, 3))
    att[:, 2] = np.pi / 2
    att[0::2, 1] = 0.1      # even cycles: pitch only
    att[1::2, 0] = -0.05    # odd cycles: roll only
    vel = np.zeros((c.n, 3))
    vel[:, 2] = -0.3
    a = attitude(replace(flight, cycles=replace(c, autopilot_attitude_ned_rad=att, autopilot_vel_ned_m_s=vel)))
    assert a["has_autopilot"] and a["summary"]["autopilot_attitude_logged"]
    assert np.allclose(a["autopilot"][0::2, 0], -0.1) and np.allclose(a["autopilot"][0::2, 1], 0.0, atol=1e-12)
    assert np.allclose(a["autopilot"][1::2, 1], -0.05) and np.allclose(a["autopilot"][1::2, 0], 0.0, atol=1e-12)
    assert np.allclose(a["autopilot"][:, 2], 0.3)
    # the onboard process logs the autopilot's attitude: a sim flight has it, and it follows the commands
    real = attitude(flight)
    assert real["has_autopilot"]
