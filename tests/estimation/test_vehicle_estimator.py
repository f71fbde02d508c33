"""The cascaded LKF + UKF: convergence, NIS consistency, dropouts, outliers and rejected frames."""

from __future__ import annotations

import ast
import dataclasses
import inspect
import math

import numpy as np
import pytest
from scipy.stats import chi2

from mavp.wire import MocapPose
from onboard.estimation import lkf as lkf_module
from onboard.estimation import measurement as measurement_module
from onboard.estimation import ukf as ukf_module
from onboard.estimation import vehicle as vehicle_module
from onboard.estimation.config import EstimatorConfig, load_estimator_config
from onboard.estimation.vehicle import EstimatorInputError, EstimatorNotReady, VehicleEstimator
from onboard.model.layout import POS, QD, SWING_RATE, VEL
from onboard.model.params import default_vehicle

from ._flights import fly

DEFAULT = load_estimator_config("default")


def _with_disturbance(cfg: EstimatorConfig, **update) -> EstimatorConfig:
    d = cfg.ukf.disturbance.model_copy(update=update)
    return cfg.model_copy(update={"ukf": cfg.ukf.model_copy(update={"disturbance": d})})


def test_on_a_noiseless_flight_the_estimate_converges_to_the_truth_from_a_random_start() -> None:
    run = fly(DEFAULT, noise="none", pos_std_m=1e-6, att_std_rad=1e-6, duration_s=6.0)
    err = run.x - run.flight.x
    late = run.flight.t_s >= 3.0
    assert np.max(np.abs(err[late][:, POS])) < 2e-4
    assert np.max(np.abs(err[late][:, VEL])) < 5e-3
    assert np.max(np.abs(err[late][:, SWING_RATE])) < 1e-2
    assert np.max(np.abs(err[0, QD])) > 0.1  # it did start wrong


def test_the_nis_is_chi_square_consistent_on_a_noisy_flight() -> None:
    nis = []
    for seed in range(3):
        run = fly(DEFAULT, seed=seed, noise="all", duration_s=8.0)
        nis += [e.nis for e, t in zip(run.estimates, run.flight.t_s, strict=True) if t >= 1.0]
    n = len(nis)
    lo, hi = chi2.ppf([0.0005, 0.9995], 5 * n) / n  # two-sided 99.9 % band of the mean of n chi2(5)
    assert lo < np.mean(nis) < hi


def test_a_one_second_dropout_degrades_gracefully_and_recovers() -> None:
    run = fly(DEFAULT, seed=4, duration_s=9.0, drop_windows_s=((5.0, 6.0),))
    t = run.flight.t_s
    during = (t >= 5.0) & (t < 6.0)
    pos_var = np.array([e.cov_diag[POS].max() for e in run.estimates])
    assert np.all(np.diff(pos_var[during]) > 0)               # covariance grows while blind
    assert all(e.healthy for e, tt in zip(run.estimates, t, strict=True) if 2.0 <= tt < 5.2)
    assert not any(e.healthy for e, tt in zip(run.estimates, t, strict=True) if 5.3 <= tt < 6.0)
    ages = [e.age_s for e in run.estimates]
    assert max(ages) == pytest.approx(1.0, abs=1e-9)  # last frame 4.95 s, blind until 6.0 s
    err = np.abs(run.x - run.flight.x)
    assert err[during][:, POS].max() < 0.3                    # predicted, not lost
    after = t >= 6.5
    assert all(e.healthy for e, tt in zip(run.estimates, t, strict=True) if tt >= 6.0)
    base = err[(t >= 2.0) & (t < 5.0)]
    assert err[after][:, VEL].mean() < 2.0 * base[:, VEL].mean()
    assert err[after][:, SWING_RATE].mean() < 2.0 * base[:, SWING_RATE].mean()
    assert run.estimator.counters.reinitialisations == 0


def _jump_payload(k: int, dz: float):
    def tamper(frames):
        v, p = frames[k]
        frames[k] = (v, MocapPose(p.body, p.stamp_s, p.frame_seq, (p.pos_enu_m[0], p.pos_enu_m[1] + dz,
                                                                   p.pos_enu_m[2])))
        return frames
    return tamper


def _drop_payload(k: int):
    def tamper(frames):
        frames[k] = (frames[k][0], None)
        return frames
    return tamper


def test_an_outlier_payload_marker_is_rejected_and_the_frame_used_as_if_the_payload_was_unseen() -> None:
    bad = fly(DEFAULT, seed=5, duration_s=7.0, tamper=_jump_payload(100, 0.15))
    ref = fly(DEFAULT, seed=5, duration_s=7.0, tamper=_drop_payload(100))
    assert bad.estimator.counters.rejected_outliers == 1
    assert ref.estimator.counters.rejected_outliers == 0
    np.testing.assert_allclose(bad.x, ref.x, atol=1e-9)


def _pose(t: float, seq: int, z: float = 1.0, body: str = "vehicle") -> MocapPose:
    return MocapPose(body, t, seq, (0.0, 0.0, z), (1.0, 0.0, 0.0, 0.0))


def _payload(t: float, seq: int, z: float = 0.23) -> MocapPose:
    return MocapPose("payload", t, seq, (0.0, 0.0, z))


def test_nan_out_of_order_and_duplicate_frames_are_rejected_counted_and_change_nothing() -> None:
    est = VehicleEstimator(DEFAULT, default_vehicle())
    with pytest.raises(EstimatorNotReady):
        est.estimate()
    for k in range(10):
        assert est.update_mocap(_pose(k / 120, k), _payload(k / 120, k))
    before = est.estimate()
    assert not est.update_mocap(_pose(0.2, 30, z=math.nan), _payload(0.2, 30))
    assert not est.update_mocap(_pose(0.01, 31), _payload(0.01, 31))      # older than the filter
    assert not est.update_mocap(_pose(9 / 120, 9), _payload(9 / 120, 9))  # the last frame again
    c = est.counters
    assert (c.rejected_nan, c.rejected_out_of_order, c.rejected_duplicate, c.accepted) == (1, 1, 1, 10)
    np.testing.assert_array_equal(est.estimate().x, before.x)


def test_a_look_ahead_estimate_commits_nothing_and_equals_an_explicit_prediction() -> None:
    est = VehicleEstimator(DEFAULT, default_vehicle())
    for k in range(20):
        est.record_command(k / 120, (0.1, -0.05, 0.2))
        est.update_mocap(_pose(k / 120, k), _payload(k / 120, k))
    t_last = 19 / 120
    ahead = est.estimate(t_last + 0.1)
    assert est.estimate().t_s == t_last
    est.predict_to(t_last + 0.1)
    np.testing.assert_allclose(est.estimate().x, ahead.x, atol=1e-12)
    assert ahead.vel_enu_m_s[0] > 0  # the held pitch command accelerates it east


def test_a_look_ahead_leaves_the_command_record_as_it_was() -> None:
    # enough commands that the record is pruned (it keeps the last 64 behind the filter time); the
    # look-ahead reaches past the next command, which is where a pruning look-ahead dropped the one active
    # at the filter time: the next frame was then predicted to under a zero command
    def run(look_ahead: bool) -> VehicleEstimator:
        est = VehicleEstimator(DEFAULT.model_copy(update={"command_latency_s": 0.05}), default_vehicle())
        k_frame = 0
        for k in range(100):
            est.record_command(k * 0.05, (0.05 * math.sin(k / 5), 0.02, 0.1 * math.cos(k / 7)))
            for _ in range(6):
                t = k_frame / 120
                est.update_mocap(_pose(t, k_frame), _payload(t, k_frame))
                k_frame += 1
            if look_ahead:
                est.estimate(est.estimate().t_s + 0.05)
        return est
    with_look, without = run(True), run(False)
    assert with_look._cmd_t == without._cmd_t and len(without._cmd_t) < 100   # it was pruned
    np.testing.assert_array_equal(with_look.estimate().x, without.estimate().x)


def test_commands_on_the_control_grid_are_all_kept_when_the_latency_equals_the_period() -> None:
    # the loop sends at k * 0.05 s; with a 50 ms latency the execution time of one command is the send time
    # of the next, where rounding once refused ~1 in 5 of them (mismatch runs: "older than the last one")
    est = VehicleEstimator(DEFAULT.model_copy(update={"command_latency_s": 0.05}), default_vehicle())
    for k in range(400):
        est.record_command(k * 0.05, (0.01 * (k % 7), 0.0, 0.0))
    assert len(est._cmd_t) == 400 and np.all(np.diff(est._cmd_t) > 0)
    with pytest.raises(EstimatorInputError, match="older than the last one"):
        est.record_command(399 * 0.05 - 1e-3, (0.0, 0.0, 0.0))


def test_the_gates_nis_is_the_innovation_filterpy_uses() -> None:
    run = fly(DEFAULT, seed=6, duration_s=2.0)
    k = run.estimator.ukf.ukf
    assert run.estimates[-1].nis == pytest.approx(float(k.y @ k.SI @ k.y), rel=1e-9)


def test_only_mocap_poses_and_commands_enter_the_estimator() -> None:
    allowed = {"MocapPose", "MocapPose | None", "float", "float | None",
               "np.ndarray | tuple[float, float, float]", "None", "EstimatorConfig", "VehicleParams",
               "InitialState | None"}
    for name, fn in inspect.getmembers(VehicleEstimator, inspect.isfunction):
        if name.startswith("_") and name != "__init__":
            continue
        for p in list(inspect.signature(fn).parameters.values())[1:]:
            assert p.annotation in allowed, f"{name}({p.name}: {p.annotation})"
    # and nothing that knows the truth is imported by the estimator's modules
    for mod in (vehicle_module, lkf_module, ukf_module, measurement_module):
        tree = ast.parse(inspect.getsource(mod))
        imported = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
        imported |= {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
        assert not {m for m in imported if m and ("harness" in m or "sim_bridge" in m or "bench" in m)}
    # the only initial-state channel is the thesis' random start, not the truth: it holds a vector only
    assert [f.name for f in dataclasses.fields(vehicle_module.InitialState)] == ["x"]


def test_the_climb_states_in_the_ukf_beat_the_prediction_only_vertical_channel() -> None:
    from onboard.estimation.harness import nrmse_fit
    # without the force state: f_z in the UKF is itself a measured vertical correction, with which the
    # prediction-only channel catches up (~79 % both, seed 7), so it would hide what this test is about
    fits = {}
    for mode in ("ukf", "predict"):
        cfg = _with_disturbance(DEFAULT, enabled=False).model_copy(update={"vertical_channel": mode})
        run = fly(cfg, seed=7, duration_s=10.0)
        m = run.flight.t_s >= 1.0
        fits[mode] = nrmse_fit(run.flight.x[m, VEL.start + 2], run.x[m, VEL.start + 2])
    assert fits["ukf"] > fits["predict"] + 5.0


def test_schema_defaults_are_table_11_2_and_a_misspelled_key_is_refused() -> None:
    assert load_estimator_config("thesis") == EstimatorConfig()
    assert EstimatorConfig().ukf.q_rate_diag == (10.0, 10.0, 1.0, 0.1, 0.1)
    with pytest.raises(ValueError, match="did you mean 'vertical_channel'"):
        EstimatorConfig.model_validate({"vertical_chanel": "ukf"})
