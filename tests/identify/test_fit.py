"""The output-error fitter on synthetic data from scipy.signal.lsim: it recovers a known model through
noise, simulates exactly at uneven sample times, scores as MATLAB's goodnessOfFit and realises the model
without changing its input-output behaviour."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import integrate, linalg, signal

from onboard.identify.fit import (
    IdentificationError,
    SecondOrderTF,
    Segment,
    arx_initial_guess,
    balanced_realisation,
    fit_output_error,
    nrmse_fit_percent,
    segment_fit_percent,
    simulate,
)
from onboard.identify.signals import square_wave

BEBOP_PITCH = SecondOrderTF.from_poles_zero([-7.34 + 4.71j, -7.34 - 4.71j], 54.1, 0.918)  # Table 7-3


def lsim_run(tf: SecondOrderTF, noise_std: float, seed: int, dt: float = 0.05) -> Segment:
    """The thesis' pitch experiment: 1 s of hover, then a 5 deg 0.5 Hz square wave for 15 s."""
    t = np.arange(0.0, 16.0, dt)
    u = np.array([0.0 if tk < 1.0 else square_wave(tk - 1.0, np.radians(5.0), 0.5, centred=False) for tk in t])
    A, B, C = tf.observer_form()
    _, y, _ = signal.lsim((A, B.reshape(2, 1), C.reshape(1, 2), 0.0), u, t, interp=False)
    y = y + np.random.default_rng(seed).normal(0.0, noise_std, t.size)
    return Segment(t, u, y, score_from=int(1.0 / dt))


def test_the_fit_recovers_poles_zero_and_gain_of_a_known_model_through_mocap_like_noise():
    est, val = lsim_run(BEBOP_PITCH, 1e-3, seed=1), lsim_run(BEBOP_PITCH, 1e-3, seed=2)
    res = fit_output_error([est])
    got, true = res.model.poles(), BEBOP_PITCH.poles()
    assert np.max(np.abs(np.sort_complex(got) - np.sort_complex(true)) / np.abs(true)) < 0.02
    assert res.model.dc_gain() == pytest.approx(0.918, rel=0.01)
    assert res.model.zero() == pytest.approx(54.1, rel=0.25)   # a far zero is weakly identifiable
    # as good as the true model on both datasets (noise limits both alike)
    assert res.fit_percent >= segment_fit_percent(BEBOP_PITCH, [est]) - 0.05
    assert segment_fit_percent(res.model, [val]) > segment_fit_percent(BEBOP_PITCH, [val]) - 0.3
    assert segment_fit_percent(res.model, [val]) > 95.0


def test_simulation_is_the_exact_zero_order_hold_response_also_at_uneven_sample_times():
    rng = np.random.default_rng(3)
    t = np.cumsum(np.r_[0.0, rng.uniform(0.03, 0.07, 120)])
    u = rng.normal(0.0, 0.1, t.size)
    # the other path: integrate x' = A x + B u_k over each interval with an adaptive ODE solver
    A, B, C = BEBOP_PITCH.observer_form()
    x, ref = np.zeros(2), [0.0]
    for k in range(t.size - 1):
        sol = integrate.solve_ivp(lambda _t, xx, uk=u[k]: A @ xx + B * uk, (t[k], t[k + 1]), x,
                                  rtol=1e-10, atol=1e-12)
        x = sol.y[:, -1]
        ref.append(float(C @ x))
    assert simulate(BEBOP_PITCH, t, u) == pytest.approx(np.array(ref), abs=1e-8)


def test_nrmse_is_matlab_goodness_of_fit_a_percentage_of_the_spread_explained():
    y = np.array([0.0, 1.0, 2.0, 3.0])
    assert nrmse_fit_percent(y, y) == pytest.approx(100.0)
    assert nrmse_fit_percent(y, np.full(4, y.mean())) == pytest.approx(0.0)
    err = np.array([0.1, -0.1, 0.1, -0.1])
    assert nrmse_fit_percent(y, y + err) == pytest.approx(100.0 * (1.0 - 0.2 / np.sqrt(5.0)))


def test_arx_initial_guess_lands_near_the_truth_on_clean_data():
    guess = arx_initial_guess([lsim_run(BEBOP_PITCH, 0.0, seed=0)])
    assert guess is not None
    assert np.sort_complex(guess.poles()) == pytest.approx(np.sort_complex(BEBOP_PITCH.poles()), rel=1e-3)


def test_balanced_realisation_keeps_the_transfer_function_and_balances_the_gramians():
    A, B, C = balanced_realisation(BEBOP_PITCH)
    back = SecondOrderTF.from_state_space(A, B, C)
    assert back.theta == pytest.approx(BEBOP_PITCH.theta, rel=1e-9)
    assert float(C @ B) == pytest.approx(BEBOP_PITCH.b1, rel=1e-9)   # the climb model's d/dt y = CAx + CBu
    Wc = linalg.solve_continuous_lyapunov(A, -np.outer(B, B))
    Wo = linalg.solve_continuous_lyapunov(A.T, -np.outer(C, C))
    assert Wc == pytest.approx(Wo, abs=1e-9)
    assert abs(Wc[0, 1]) < 1e-9 and np.all(C >= 0)


def test_a_constant_input_cannot_identify_anything():
    t = np.arange(0.0, 5.0, 0.05)
    with pytest.raises(IdentificationError, match="constant"):
        fit_output_error([Segment(t, np.full(t.size, 0.1), np.zeros(t.size))])
