"""A simulated identification flight: `excite` flies the thesis' inputs through a real lock-step bridge
whose vehicle has a known input model unlike the Bebop's; `identify` finds that model (poles within 5 %,
fits of at least 90 % on estimation and validation runs) and writes a vehicle file that steps like it.
Leaving the safety box aborts the flight with LAND."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from mavp.flightlog import read_records
from onboard.identify.cli import identify
from onboard.identify.excite import ExciteAborted, run_excitation
from onboard.identify.fit import SecondOrderTF, simulate
from onboard.identify.signals import ExcitationConfig, SafetyBox
from onboard.model.params import load_vehicle
from tests.identify._known import TRUE, simulator

FIELDS = {"pitch": "pitch_model", "roll": "roll_model", "climb": "climb_model"}


@pytest.fixture(scope="module")
def flight(tmp_path_factory: pytest.TempPathFactory) -> dict:
    tmp = tmp_path_factory.mktemp("excite")
    log = tmp / "excite.mcap"
    with simulator(tmp) as (link, zen):
        run_excitation(ExcitationConfig(), link, [zen], "sim", log, lockstep=True, echo=lambda s: None)
    out = tmp / "identified.yaml"
    identify(log, out, json_out=tmp / "fit.json")   # prints the table (pytest -s shows it)
    return {"log": log, "out": out, "fit": json.loads((tmp / "fit.json").read_text()),
            "truth": json.loads((tmp / "truth.json").read_text())}


def test_identified_poles_are_within_five_percent_of_the_true_ones(flight: dict):
    for ch, r in flight["fit"].items():
        got = np.sort_complex(np.array([complex(*p) for p in r["poles"]]))
        true = np.sort_complex(TRUE[ch].poles())
        assert np.max(np.abs(got - true) / np.abs(true)) < 0.05, (ch, got, true)


def test_fits_are_at_least_ninety_percent_on_estimation_and_validation_runs(flight: dict):
    assert set(flight["fit"]) == {"pitch", "roll", "climb"}
    for ch, r in flight["fit"].items():
        assert r["est_fit_percent"] >= 90.0 and r["val_fit_percent"] >= 90.0, ch
        assert r["est_spans_s"][0][1] < r["val_spans_s"][0][0]   # two different runs


def test_the_written_vehicle_file_steps_like_the_simulated_vehicle(flight: dict):
    v = load_vehicle(flight["out"])
    t = np.arange(0.0, 3.0, 0.01)
    for ch, field in FIELDS.items():
        got = simulate(SecondOrderTF.from_state_space(*getattr(v, field).matrices()), t, np.ones_like(t))
        want = simulate(TRUE[ch], t, np.ones_like(t))
        assert np.max(np.abs(got - want)) < 0.03 * np.max(np.abs(want)), ch
    assert yaml.safe_load(flight["out"].read_text())["mass_quad_kg"] == load_vehicle("bebop2").mass_quad_kg


def test_the_flight_stayed_in_its_safety_box_and_landed(flight: dict):
    box = SafetyBox()
    cycles = [r.data for r in read_records(flight["log"], {"/onboard/cycle"}) if r.data]
    assert len(cycles) > 1000
    assert all(box.contains(c["pos_enu_m"]) for c in cycles)
    assert flight["truth"]["final"]["armed"] is False


def test_leaving_the_safety_box_aborts_the_excitation_and_lands(tmp_path: Path):
    # the 1 m/s climb pulse rises ~0.8 m above the 1.2 m hold: through the box's 1.6 m ceiling
    cfg = ExcitationConfig(channels=("climb",), runs=1, settle_s=1.0,
                           safety_box=SafetyBox(min_m=(-1.0, -1.0, 0.3), max_m=(1.0, 1.0, 1.6)))
    with simulator(tmp_path) as (link, zen), pytest.raises(ExciteAborted, match="safety box"):
        run_excitation(cfg, link, [zen], "sim", tmp_path / "abort.mcap", lockstep=True, echo=lambda s: None)
    texts = [r.data["text"] for r in read_records(tmp_path / "abort.mcap", {"/events"}) if r.data]
    assert any("ABORT" in t for t in texts) and texts[-1] == "landed"
    truth = json.loads((tmp_path / "truth.json").read_text())
    assert truth["final"]["mode"] == "LAND" and truth["final"]["armed"] is False
