"""From a log to a vehicle file: the MCAP reader turns mocap poses into the model's tilt and climb rate,
runs are found with or without excitation tags, and `identify` writes a vehicle file that loads and
steps like the model that made the data."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from mavp import frames
from mavp.flightlog import FlightLog
from mavp.mocaplog import log_mocap
from mavp.wire import MocapPose
from onboard.identify.__main__ import app
from onboard.identify.data import CHANNELS, FlightData, Tag, channel_data, read_mcap
from onboard.identify.fit import SecondOrderTF, simulate
from onboard.identify.signals import ExcitationConfig
from onboard.model.params import load_vehicle
from tests.identify._known import TRUE

CFG = ExcitationConfig()
DT = 0.05


def synthetic_flight(tagged: bool, seed: int = 0) -> FlightData:
    """Two runs per channel of the excitation, each after a 3 s hover, the responses from one lsim."""
    rng = np.random.default_rng(seed)
    u_parts: list[np.ndarray] = []
    tags: list[Tag | None] = []
    for ci, ch in enumerate(CHANNELS):
        for run in range(2):
            n_hold, n_ex = int(3.0 / DT), int(CFG.excitation_duration_s(ch) / DT)
            u = np.zeros((n_hold + n_ex, 3))
            u[n_hold:, ci] = [CFG.excitation(ch, DT * k) for k in range(n_ex)]
            u_parts.append(u)
            tags += [Tag(ch, run, "settle")] * n_hold + [Tag(ch, run, "excite")] * n_ex
    u = np.vstack(u_parts)
    u += rng.normal(0.0, 2e-3, u.shape) * (u == 0.0)   # a hold loop's jitter on the channels not excited
    t = DT * np.arange(u.shape[0])
    y = np.column_stack([simulate(TRUE[c], t, u[:, j]) for j, c in enumerate(CHANNELS)])
    y += rng.normal(0.0, [1e-3, 1e-3, 1e-2], y.shape)
    return FlightData(t, u, y, tags if tagged else [])


def step_response(tf_or_model, t: np.ndarray) -> np.ndarray:
    if isinstance(tf_or_model, SecondOrderTF):
        tf = tf_or_model
    else:
        tf = SecondOrderTF.from_state_space(*tf_or_model.matrices())
    return simulate(tf, t, np.ones_like(t))


@pytest.mark.parametrize("tagged", [True, False], ids=["tagged", "untagged"])
def test_identify_writes_a_vehicle_file_that_loads_and_steps_like_the_true_model(tmp_path: Path, tagged: bool):
    data = synthetic_flight(tagged)
    csv = tmp_path / "flight.csv"
    data.write_csv(csv)
    out = tmp_path / "vehicles" / "myquad.yaml"
    res = CliRunner().invoke(app, ["identify", str(csv), "--out", str(out), "--base", "bebop2",
                                   "--json-out", str(tmp_path / "fit.json")])
    assert res.exit_code == 0, res.output
    assert "94.59" in res.output and "vertical velocity" in res.output   # beside Table 7-2
    v, base = load_vehicle(out), load_vehicle("bebop2")
    assert v.name == "myquad"
    assert (v.mass_quad_kg, v.cable_length_m, v.drag_quad_n_s_m) == (
        base.mass_quad_kg, base.cable_length_m, base.drag_quad_n_s_m)
    t = np.arange(0.0, 3.0, 0.01)
    for ch, field in zip(CHANNELS, ("pitch_model", "roll_model", "climb_model"), strict=True):
        model = getattr(v, field)
        assert getattr(v, f"{field}_source").startswith("mavp identify")
        got, want = step_response(model, t), step_response(TRUE[ch], t)
        assert np.max(np.abs(got - want)) < 0.03 * np.max(np.abs(want)), ch
        assert np.sort_complex(model.poles()) == pytest.approx(np.sort_complex(TRUE[ch].poles()), rel=0.03)


def test_a_tagged_log_splits_two_runs_into_estimation_and_validation():
    cd = channel_data(synthetic_flight(True), "roll")
    assert len(cd.estimation) == len(cd.validation) == 1
    est, val = cd.estimation[0], cd.validation[0]
    assert est.span_s[1] < val.span_s[0]
    assert est.span_s[1] - est.span_s[0] == pytest.approx(CFG.square_duration_s - DT, abs=1e-6)
    assert est.t_s[est.score_from] - est.t_s[0] == pytest.approx(2.0, abs=DT)   # the warm-up


def test_the_mcap_reader_turns_mocap_attitude_into_thrust_axis_tilt_and_height_into_climb_rate(tmp_path: Path):
    path = tmp_path / "flight.mcap"
    yaw = math.radians(30.0)          # any heading: the tilt is the thrust axis' (mavp.frames)
    h = 1.0 / 120.0
    tm = np.arange(0.0, 6.0, h)
    pitch, roll = 0.1 * np.sin(2.0 * tm), -0.07 * np.cos(3.0 * tm)
    z = 1.0 + 0.3 * np.sin(1.5 * tm)
    with FlightLog(path, "test") as log:
        for k, t in enumerate(tm):
            if k % 6 == 0:
                log.record("/onboard/cycle", {"t_s": t, "setpoint": {
                    "pitch_cmd_rad": 0.0, "roll_cmd_rad": 0.0, "climb_rate_cmd_m_s": 0.0}})
            q = frames.q_body_to_enu_from_model_tilt(pitch[k], roll[k], yaw)
            qt = (float(q[0]), float(q[1]), float(q[2]), float(q[3]))
            log_mocap(log, MocapPose("vehicle", float(t), k, (0.0, 0.0, float(z[k])), qt))
    data = read_mcap(path)
    assert data.t_s.size == 120
    inner = (data.t_s > 0.5) & (data.t_s < 5.5)
    tc = data.t_s[inner]
    assert data.y[inner, 0] == pytest.approx(0.1 * np.sin(2.0 * tc), abs=1e-9)
    assert data.y[inner, 1] == pytest.approx(-0.07 * np.cos(3.0 * tc), abs=1e-9)
    assert data.y[inner, 2] == pytest.approx(0.45 * np.cos(1.5 * tc), abs=1e-4)
