"""The cable length measured online (onboard.estimation.cable) and what it buys the UKF."""

from __future__ import annotations

import math

import numpy as np
import pytest

from onboard import model
from onboard.estimation.cable import CableEstimateConfig, CableLengthEstimator
from onboard.estimation.config import EstimatorConfig, load_estimator_config
from onboard.estimation.harness import emulate_mocap, rmse, simulate, thesis_inputs
from onboard.estimation.vehicle import VehicleEstimator
from onboard.model.layout import SWING_RATE
from onboard.model.params import default_vehicle

VEHICLE = default_vehicle()
L = VEHICLE.cable_length_m
RATE_HZ = 120.0


def _on(**update) -> CableEstimateConfig:
    return CableEstimateConfig(enabled=True, **update)


def test_noisy_samples_of_a_shorter_cable_converge_to_it_and_the_configured_length_stands_until_then() -> None:
    est = CableLengthEstimator(_on(min_samples=60), L)
    rng = np.random.default_rng(0)
    true = 0.95 * L
    for k in range(240):  # 2 s at 120 Hz, 4 mm noise per sample (two markers at 3 mm)
        est.update(k / RATE_HZ, true + rng.normal(0.0, 4e-3), payload_height_m=0.5)
        if k < 59:
            assert est.value_m == L and not est.ready
    assert est.ready and abs(est.value_m - true) < 1.5e-3, est.value_m
    assert est.samples == 240 and est.ignored == 0


def test_the_payload_on_the_floor_a_slack_cable_and_a_far_marker_are_ignored() -> None:
    est = CableLengthEstimator(_on(min_samples=1, min_payload_height_m=0.1, max_relative_error=0.15), L)
    assert not est.update(0.0, 0.98 * L, payload_height_m=0.05)        # resting on the floor
    assert not est.update(0.1, 0.5 * L, payload_height_m=0.3)          # slack (or a ghost marker)
    assert not est.update(0.2, 1.3 * L, payload_height_m=0.3)          # a marker swap
    assert not est.update(0.3, math.nan, payload_height_m=0.3)
    assert not est.update(0.4, None, payload_height_m=0.3)             # payload unseen: not counted
    assert est.ignored == 4 and est.value_m == L
    assert est.update(0.5, 1.1 * L, payload_height_m=0.3)
    assert est.value_m == pytest.approx(1.1 * L)


def test_disabled_it_never_moves_and_a_bad_configured_length_is_refused() -> None:
    est = CableLengthEstimator(CableEstimateConfig(), L)
    for k in range(100):
        est.update(k / RATE_HZ, 0.9 * L, payload_height_m=0.5)
    assert est.value_m == L and est.samples == 0
    with pytest.raises(ValueError):
        CableLengthEstimator(_on(), 0.0)
    with pytest.raises(ValueError):
        CableEstimateConfig(enabled=True, max_relativ_error=0.1)  # misspelled key


def _fly(truth_scale: float, config: EstimatorConfig) -> tuple[VehicleEstimator, float]:
    """The thesis' swinging flight on a plant whose cable is truth_scale x the configured one; returns
    the estimator and its swing-rate RMSE after the first 2 s."""
    truth = VEHICLE.replace(cable_length_m=L * truth_scale)
    rng = np.random.default_rng(1)
    flight = simulate(truth, model.hover_state((0.0, 0.0, 2.0), (np.radians(20.0), np.radians(10.0))),
                      12.0, 1.0 / RATE_HZ, thesis_inputs, rng, noise="none")
    frames = emulate_mocap(flight, rng)
    est = VehicleEstimator(config, VEHICLE)
    xs = []
    for k, t in enumerate(flight.t_s):
        if frames[k] is not None:
            est.update_mocap(*frames[k])
        est.record_command(float(t), flight.u[k])
        xs.append(est.estimate(float(t)).x)
    cut = int(2 * RATE_HZ)
    return est, rmse(flight.x[cut:, SWING_RATE], np.array(xs)[cut:, SWING_RATE])


@pytest.mark.parametrize("scale", [0.95, 1.05])
def test_on_a_mismatched_cable_the_estimator_measures_it_and_its_swing_rates_improve(scale: float) -> None:
    cfg = load_estimator_config("default")
    assert cfg.cable.enabled
    off = cfg.model_copy(update={"cable": cfg.cable.model_copy(update={"enabled": False})})
    est_on, err_on = _fly(scale, cfg)
    est_off, err_off = _fly(scale, off)
    assert abs(est_on.estimate().cable_length_m - scale * L) < 1e-3
    assert est_off.estimate().cable_length_m == L
    assert err_on < 0.5 * err_off, (err_on, err_off)   # measured: 0.006 against 0.02 rad/s
