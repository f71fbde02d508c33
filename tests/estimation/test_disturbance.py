"""Offset-free estimation: the external force on the quadrotor as a random-walk state of the UKF."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mavp.wire import MocapPose
from onboard import model
from onboard.estimation.config import EstimatorConfig, load_estimator_config
from onboard.estimation.harness import Flight, emulate_mocap, simulate
from onboard.estimation.lkf import input_model_matrices
from onboard.estimation.vehicle import Estimate, VehicleEstimator
from onboard.model.layout import NU, VEL, XC
from onboard.model.params import default_vehicle

from ._flights import fly

DEFAULT = load_estimator_config("default")
VEHICLE = default_vehicle()
F_TRUE = np.array([0.1, -0.05, 0.0])  # N on the quadrotor, ENU: ~a 0.3 m/s wind on k_Dq = 0.28
RATE_HZ = 120.0


def _with_disturbance(cfg: EstimatorConfig, **update) -> EstimatorConfig:
    d = cfg.ukf.disturbance.model_copy(update=update)
    return cfg.model_copy(update={"ukf": cfg.ukf.model_copy(update={"disturbance": d})})


def _steady(u: np.ndarray) -> np.ndarray:
    """Hover at (0, 0, 1) m with the input model at its steady state for the held command u."""
    A, B, _ = input_model_matrices(VEHICLE)
    x = model.hover_state((0.0, 0.0, 1.0))
    x[XC] = -np.linalg.solve(A, B @ u)
    return x


def _balancing_command(f: np.ndarray) -> np.ndarray:
    """The held [pitch, roll, 0] command whose control force cancels f horizontally (Newton on F_u)."""
    u = np.zeros(NU)
    for _ in range(3):
        F0 = model.outputs(_steady(u), u, VEHICLE)["force_enu_n"][:2]
        J = np.zeros((2, 2))
        for j in range(2):
            du = np.zeros(NU)
            du[j] = 1e-5
            J[:, j] = (model.outputs(_steady(u + du), u + du, VEHICLE)["force_enu_n"][:2] - F0) / 1e-5
        u[:2] -= np.linalg.solve(J, F0 + f[:2])
    return u


def _hover_against_a_force(seed: int, duration_s: float) -> tuple[Flight, np.ndarray, list]:
    """The truth hovers, tilted against a constant force on the quadrotor: it stands still while the
    model without the force believes the tilt accelerates it (the wind-near-the-goal case)."""
    u = _balancing_command(F_TRUE)
    rng = np.random.default_rng(seed)
    flight = simulate(VEHICLE, _steady(u), duration_s, 1.0 / RATE_HZ, lambda t: u, rng, noise="none",
                      substep_s=1.0 / RATE_HZ, disturbance_n=np.r_[F_TRUE, 0.0, 0.0, 0.0])
    return flight, u, emulate_mocap(flight, rng)  # marker noise 3 mm, attitude 3 mrad


def _run(cfg: EstimatorConfig, flight: Flight, u: np.ndarray, frames: list) -> list[Estimate]:
    est = VehicleEstimator(cfg, VEHICLE)  # started from the first frame, as onboard
    out = []
    for k, t in enumerate(flight.t_s):
        est.record_command(float(t), u)
        est.update_mocap(*frames[k])
        out.append(est.estimate(float(t)))
    return out


@pytest.mark.parametrize("seed", [0, 1])
def test_a_constant_force_on_the_quadrotor_is_estimated_and_removes_the_velocity_bias(seed: int) -> None:
    flight, u, frames = _hover_against_a_force(seed, duration_s=6.0)
    assert np.abs(flight.x[:, VEL]).max() < 1e-9  # the truth stands still: the command balances F_TRUE
    late = flight.t_s >= 4.5
    on = _run(DEFAULT, flight, u, frames)
    assert DEFAULT.ukf.disturbance.enabled
    f_est = np.array([e.disturbance_n for e in on])[late]
    v_err = (np.array([e.vel_enu_m_s for e in on]) - flight.x[:, VEL])[late]
    np.testing.assert_allclose(f_est.mean(axis=0), F_TRUE, atol=0.01)
    assert np.all(np.abs(v_err.mean(axis=0)) < 0.02), v_err.mean(axis=0)  # off: ~0.2 m/s
    f_std = np.sqrt(on[-1].disturbance_cov_diag)
    assert np.all((f_std > 0) & (f_std < 0.05))

    off = _run(_with_disturbance(DEFAULT, enabled=False), flight, u, frames)
    v_err_off = (np.array([e.vel_enu_m_s for e in off]) - flight.x[:, VEL])[late]
    bias_off = v_err_off.mean(axis=0)
    # the model believes the tilt accelerates it against F_TRUE: a bias of ~-F/k_Dq, held
    assert bias_off[0] < -0.15 and bias_off[1] > 0.07, bias_off
    assert all(np.all(e.disturbance_n == 0) and np.all(e.disturbance_cov_diag == 0) for e in off)


def test_the_force_estimate_is_clipped_to_max_abs_n() -> None:
    flight, u, frames = _hover_against_a_force(0, duration_s=4.0)
    cfg = _with_disturbance(DEFAULT, max_abs_n=0.03, q_force_diag=(1e-3, 1e-3, 1e-3))
    est = _run(cfg, flight, u, frames)
    f = np.array([e.disturbance_n for e in est])
    assert np.abs(f).max() <= 0.03 + 1e-12
    assert f[-1, 0] == pytest.approx(0.03)  # it wants 0.1 N and sits at the limit


def test_the_process_model_applies_the_force_state_to_the_quadrotor_as_the_simulator_does() -> None:
    est = VehicleEstimator(DEFAULT, VEHICLE)
    ukf = est.ukf
    assert ukf.n == 15 and list(ukf.iforce) == [12, 13, 14]  # appended: [x_z, q, q_dot, f_q]
    x = model.hover_state((1.0, 2.0, 1.5), (0.2, -0.1), (0.3, -0.2, 0.1))
    x[XC] = [0.01, -0.02, 0.03, 0.01, 0.05, -0.02]
    u, dt = np.array([0.1, -0.05, 0.3]), 0.02
    s = np.concatenate([x[4:6], x[6:16], F_TRUE])
    s_next = ukf.propagate_mean(s, dt, x[XC], u)
    truth = model.step(x, u, dt, "rk4", VEHICLE, disturbance=np.r_[F_TRUE, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(s_next[0:12], np.concatenate([truth[4:6], truth[6:16]]), atol=1e-12)
    np.testing.assert_array_equal(s_next[12:15], F_TRUE)  # a random walk: the mean is held
    unforced = model.step(x, u, dt, "rk4", VEHICLE)
    assert np.abs(truth[11:14] - unforced[11:14]).max() > 1e-4  # the force did act
    # disabled, the state is the thesis' (12 here) and Estimate.x keeps the model's 16-state layout
    off = VehicleEstimator(_with_disturbance(DEFAULT, enabled=False), VEHICLE)
    assert off.ukf.n == 12 and off.ukf.iforce.size == 0


def test_a_real_jump_reinitialises_the_augmented_filter_with_a_zero_force() -> None:
    def shift(frames):
        out = list(frames)
        for k in range(100, len(out)):
            v, p = out[k]
            out[k] = (MocapPose(v.body, v.stamp_s, v.frame_seq,
                                (v.pos_enu_m[0] + 0.5, v.pos_enu_m[1], v.pos_enu_m[2]), v.q_wxyz_body_to_enu),
                      MocapPose(p.body, p.stamp_s, p.frame_seq,
                                (p.pos_enu_m[0] + 0.5, p.pos_enu_m[1], p.pos_enu_m[2])))
        return out

    run = fly(DEFAULT, seed=3, duration_s=8.0, tamper=shift)
    assert run.estimator.counters.reinitialisations >= 1
    assert np.all(np.isfinite(run.x)) and run.estimates[-1].healthy
    assert np.all(np.abs(run.estimates[-1].disturbance_n) <= DEFAULT.ukf.disturbance.max_abs_n)


def test_a_misspelled_key_in_the_disturbance_block_is_refused_naming_the_legal_keys(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match=r"'q_force_dia' \(did you mean 'q_force_diag'\?\).*"
                                         r"legal keys: enabled, max_abs_n, p0_force_diag, q_force_diag"):
        EstimatorConfig.model_validate({"ukf": {"disturbance": {"q_force_dia": [1e-5, 1e-5, 1e-5]}}})
    bad = tmp_path / "bad.yaml"
    bad.write_text("ukf:\n  disturbance:\n    enable: true\n")
    with pytest.raises(ValueError, match=r"ukf\.disturbance.*'enable' \(did you mean 'enabled'\?\)"):
        load_estimator_config(bad)
    with pytest.raises(ValueError):
        EstimatorConfig.model_validate({"ukf": {"disturbance": {"q_force_diag": [-1.0, 0.0, 0.0]}}})
    assert EstimatorConfig().ukf.disturbance.enabled is False  # the thesis' model: no external force
    assert load_estimator_config("thesis").ukf.disturbance.enabled is False


def test_the_kinematic_config_is_the_default_but_for_the_positions_process_noise() -> None:
    """configs/estimator/kinematic.yaml copies default.yaml (no inheritance in the schema): they must not drift."""
    default, kinematic = load_estimator_config("default"), load_estimator_config("kinematic")
    q = list(default.ukf.q_config_diag)
    assert list(kinematic.ukf.q_config_diag) == [1.0e-6] * 3 + q[3:]
    same = kinematic.model_copy(update={"name": default.name, "ukf": kinematic.ukf.model_copy(
        update={"q_config_diag": default.ukf.q_config_diag})})
    assert same.model_dump() == default.model_dump()
