"""The identified Bebop 2 input models (Appendix B with errata) against the thesis' Table 7-3."""

from __future__ import annotations

import numpy as np
import pytest

from onboard import model
from onboard.model.params import default_vehicle

# Table 7-3: zero, poles (re, im), damping ratio, natural frequency [Hz]
TABLE_7_3 = {
    "pitch_model": (54.1, (-7.34, 4.71), 0.841, 1.39),
    "roll_model": (32.6, (-8.25, 4.05), 0.898, 1.46),
    "climb_model": (93.0, (-3.54, 3.07), 0.755, 0.74),
}


@pytest.mark.parametrize("channel", sorted(TABLE_7_3))
def test_input_model_poles_zero_damping_and_frequency_match_table_7_3(channel: str) -> None:
    m = getattr(default_vehicle(), channel)
    zero, (re, im), zeta, fn = TABLE_7_3[channel]
    poles = m.poles()
    assert np.allclose(sorted(poles.real), [re, re], atol=0.02)
    assert np.allclose(sorted(np.abs(poles.imag)), [im, im], atol=0.02)
    wn = np.abs(poles[0])
    assert wn / (2 * np.pi) == pytest.approx(fn, abs=0.01)
    assert -poles[0].real / wn == pytest.approx(zeta, abs=0.005)
    assert m.zero() == pytest.approx(zero, abs=0.6)


def test_roll_and_pitch_dc_gains_are_just_below_one_after_the_roll_sign_erratum() -> None:
    v = default_vehicle()
    assert v.pitch_model.dc_gain() == pytest.approx(0.918, abs=0.002)
    assert v.roll_model.dc_gain() == pytest.approx(0.922, abs=0.002)  # printed sign gives -0.187
    assert v.climb_model.dc_gain() == pytest.approx(1.02, abs=0.005)


def _step_response(channel_index: int, output: str, t_end: float = 4.0, dt: float = 0.001) -> np.ndarray:
    x = model.hover_state((0.0, 0.0, 1.5))
    u = np.zeros(3)
    u[channel_index] = 0.1
    ys = []
    for _ in range(int(t_end / dt)):
        ys.append(model.outputs(x, u)[output])
        x = model.step(x, u, dt)
    return np.asarray(ys)


@pytest.mark.parametrize(
    ("index", "output", "rise_s"),
    [(0, "pitch_rad", 0.30), (1, "roll_rad", 0.31), (2, "climb_rate_m_s", 0.49)],
)
def test_step_rise_time_10_to_90_percent_of_final_value(index: int, output: str, rise_s: float) -> None:
    dt = 0.001
    y = _step_response(index, output, dt=dt)
    final = y[-1]
    t10 = np.argmax(y >= 0.1 * final) * dt
    t90 = np.argmax(y >= 0.9 * final) * dt
    assert t90 - t10 == pytest.approx(rise_s, abs=0.015)


def test_vertical_acceleration_is_the_derivative_of_the_climb_rate_model() -> None:
    """Erratum 2: the vertical force model is d/dt of eq 7-4's output, not eq 47 as printed."""
    x = model.hover_state()
    u = np.array([0.0, 0.0, 0.8])
    dt = 1e-4
    for _ in range(50):
        x = model.step(x, u, 0.01)
    o0 = model.outputs(x, u)
    o1 = model.outputs(model.step(x, u, dt), u)
    numeric = (o1["climb_rate_m_s"] - o0["climb_rate_m_s"]) / dt
    assert o0["vert_acc_m_s2"] == pytest.approx(numeric, rel=1e-3)
    # and C_z B_z is eq 7-5's printed feed-through D = -0.241
    _, B, C = default_vehicle().climb_model.matrices()
    assert float(C @ B) == pytest.approx(-0.2407, abs=1e-3)


def test_held_climb_command_is_held_with_drag_compensation_and_decays_without() -> None:
    """SEED-NOTES: with eq 3 and eq 4 literally, a 1 m/s command gives 0.74 / 0.24 / 0.05 m/s after 1/3/6 s."""
    literal = default_vehicle().replace(climb_drag_compensation=False)
    compensated = default_vehicle()
    u = np.array([0.0, 0.0, 1.0])
    for params, expected in ((literal, (0.74, 0.24, 0.05)), (compensated, (1.02, 1.02, 1.02))):
        x = model.hover_state((0.0, 0.0, 1.0))
        speeds = {}
        t = 0.0
        for _ in range(600):
            x = model.step(x, u, 0.01, params=params)
            t += 0.01
            for mark in (1.0, 3.0, 6.0):
                if abs(t - mark) < 1e-6:
                    speeds[mark] = x[model.STATE_NAMES.index("vz_q_m_s")]
        got = (speeds[1.0], speeds[3.0], speeds[6.0])
        assert got == pytest.approx(expected, abs=0.03), params.climb_drag_compensation
