"""A two-run mini campaign through ``mavp eval`` (real processes: ground, bridge, onboard per run)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import typer
from typer.testing import CliRunner

from mavp.eval.cli import eval_campaign
from mavp.flightlog import read_records
from mavp.schema import CONFIG_DIR
from onboard.model.params import default_vehicle


def _app() -> typer.Typer:
    app = typer.Typer()
    app.command()(eval_campaign)
    return app


def test_a_two_run_campaign_flies_reports_and_resumes_without_flying_again(tmp_path: Path) -> None:
    out = tmp_path / "smoke"
    args = [str(CONFIG_DIR / "campaigns" / "smoke.yaml"), "--out", str(out), "--jobs", "2", "--no-progress"]
    res = CliRunner().invoke(_app(), args)
    assert res.exit_code == 0, res.output
    assert json.loads(res.output.splitlines()[0])["flown"] == 2
    report = (out / "report.md").read_text()
    assert "| base | nominal | 1 |" in report and "| base | mismatch | 1 |" in report
    for variant in ("nominal", "mismatch"):
        d = out / "runs" / "base" / variant / "seed00"
        m = json.loads((d / "metrics.json").read_text())
        assert m["outcome"] == "completed" and m["collisions"] == 0
        # the payload hangs at the drawn initial swing at the bridge's mission start (its first
        # attitude-controlled step); the planner's own start follows the goal's wall-clock arrival, so the
        # swing has already moved by then and is not compared
        truth = json.loads((d / "truth.json").read_text())
        t_start = m["bridge_mission_start_s"]
        first = next(r for r in truth["trajectory"] if r["t_s"] >= t_start - 1e-9)
        cable = np.asarray(first["payload_pos_enu_m"]) - np.asarray(first["pos_enu_m"])
        seen = np.degrees(np.arccos(-cable[2] / np.linalg.norm(cable)))
        theta, phi = m["resolved"]["initial_swing_rad"]
        drawn = np.degrees(np.arccos(np.cos(theta) * np.cos(phi)))
        assert abs(seen - drawn) < 1.0, (seen, drawn)
        assert drawn > 0.5
        ev = json.loads((d / "eval.json").read_text())
        assert len(ev["series"]["swing_theta_deg"]) > 10
    mm = json.loads((out / "runs" / "base" / "mismatch" / "seed00" / "run.json").read_text())
    assert mm["scenario"]["fidelity"]["payload_mass_scale"] in (0.8, 1.2)
    # the onboard process measured the mismatched cable (+-5 %) from mocap and planned with it
    scale = mm["scenario"]["fidelity"]["cable_length_scale"]
    assert scale in (0.95, 1.05)
    cycles = [r.data for r in read_records(out / "runs" / "base" / "mismatch" / "seed00" / "onboard.mcap",
                                           topics={"/onboard/cycle"}) if "estimate" in r.data]
    flown = default_vehicle().cable_length_m * scale
    assert abs(cycles[-1]["estimate"]["cable_length_m"] - flown) < 3e-3, (cycles[-1]["estimate"], flown)
    again = CliRunner().invoke(_app(), args)
    assert again.exit_code == 0, again.output
    assert json.loads(again.output.splitlines()[0]) == {"runs": 2, "flown": 0, "skipped": 2, "wall_s": 0.0}
    # an eval.json written before a figure existed gets it from the run's truth.json on --rederive
    ev_path = out / "runs" / "base" / "nominal" / "seed00" / "eval.json"
    ev = json.loads(ev_path.read_text())
    assert ev["command_reversals"] >= 0 and ev["longest_stall_s"] is not None
    ev_path.write_text(json.dumps({k: v for k, v in ev.items() if k not in ("command_reversals", "longest_stall_s")}))
    redone = CliRunner().invoke(_app(), [*args, "--report-only", "--rederive"])
    assert redone.exit_code == 0 and "rederived: 2 runs" in redone.output, redone.output
    back = json.loads(ev_path.read_text())
    assert back["command_reversals"] == ev["command_reversals"] and back["longest_stall_s"] == ev["longest_stall_s"]


def test_a_run_whose_loopback_port_was_taken_is_flown_again_on_a_fresh_port(tmp_path: Path, monkeypatch) -> None:
    import socket

    import mavp.sim.run as sim_run
    from mavp.eval.campaign import expand, load_campaign
    from mavp.eval.runner import execute

    taken = socket.socket(socket.AF_INET, socket.SOCK_STREAM)   # another process' listener on "our" port
    taken.bind(("127.0.0.1", 0))
    taken.listen()
    chosen: list[int] = []
    real = sim_run.free_tcp_port

    def first_taken() -> int:
        chosen.append(taken.getsockname()[1] if not chosen else real())
        return chosen[-1]

    monkeypatch.setattr(sim_run, "free_tcp_port", first_taken)
    campaign, path = load_campaign(CONFIG_DIR / "campaigns" / "smoke.yaml")
    spec = next(s for s in expand(campaign, path) if s.variant == "nominal")
    try:
        summary = execute(spec, tmp_path)
    finally:
        taken.close()
    assert len(chosen) == 2 and chosen[0] != chosen[1]                  # the ground could not bind, then did
    assert summary["outcome"] == "completed", summary
    d = tmp_path / spec.rel_dir
    assert "Address already in use" not in (d / "ground.out").read_text()
    assert json.loads((d / "metrics.json").read_text())["outcome"] == "completed"
