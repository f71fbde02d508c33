"""The documented numpy face of the model: onboard.model.derivative / step and friends."""

from __future__ import annotations

import numpy as np
import pytest

from mavp.schema import ConfigError
from onboard import model
from onboard.model import ModelInputError
from onboard.model.params import load_vehicle


def test_state_and_input_names_follow_the_thesis_order() -> None:
    assert len(model.STATE_NAMES) == 16 and len(model.INPUT_NAMES) == 3
    assert model.STATE_NAMES[:6] == ("x_theta_1", "x_theta_2", "x_phi_1", "x_phi_2", "x_z_1", "x_z_2")
    assert model.STATE_NAMES[6:11] == ("x_q_m", "y_q_m", "z_q_m", "theta_l_rad", "phi_l_rad")
    assert model.INPUT_NAMES == ("pitch_cmd_rad", "roll_cmd_rad", "climb_rate_cmd_m_s")


def test_rk4_converges_at_fourth_order_and_rk2_at_second() -> None:
    x0 = model.hover_state((0, 0, 1), swing_rad=(0.3, -0.2))
    u = np.array([0.2, -0.1, 0.5])
    ref = x0.copy()
    for _ in range(400):
        ref = model.step(ref, u, 0.5 / 400, "rk4")

    def err(method: str, n: int) -> float:
        x = x0.copy()
        for _ in range(n):
            x = model.step(x, u, 0.5 / n, method)
        return float(np.max(np.abs(x - ref)))

    assert err("rk4", 10) / err("rk4", 20) == pytest.approx(16, rel=0.25)
    assert err("rk2", 10) / err("rk2", 20) == pytest.approx(4, rel=0.25)


def test_step_agrees_with_the_derivative_for_a_tiny_step() -> None:
    x = model.hover_state((0, 0, 1), swing_rad=(0.1, 0.2), velocity_m_s=(0.5, 0, 0))
    u = np.array([0.1, 0.05, 0.2])
    h = 1e-6
    finite_difference = (model.step(x, u, h) - x) / h
    # forward difference: truncation error h x''/2 ~ 1e-6
    np.testing.assert_allclose(finite_difference, model.derivative(x, u), rtol=1e-4, atol=1e-5)


def test_bad_vectors_raise_a_clear_error() -> None:
    x = model.hover_state()
    with pytest.raises(ModelInputError, match="16"):
        model.derivative(x[:10], np.zeros(3))
    with pytest.raises(ModelInputError, match="NaN"):
        model.derivative(x, [np.nan, 0, 0])
    with pytest.raises(ModelInputError, match="dt"):
        model.step(x, np.zeros(3), -0.1)
    with pytest.raises(ValueError, match="rk4"):
        model.step(x, np.zeros(3), 0.1, method="euler")


def test_other_parameters_change_the_answer() -> None:
    x = model.hover_state(swing_rad=(0.3, 0.0))
    heavy = model.load_vehicle("bebop2").replace(mass_payload_kg=0.2)
    assert not np.allclose(model.derivative(x, np.zeros(3)), model.derivative(x, np.zeros(3), heavy))
    np.testing.assert_allclose(model.derivative(x, np.zeros(3), heavy),
                               model.derivative(x, np.zeros(3), heavy.to_vector()))


def test_a_misspelled_key_in_a_vehicle_file_names_the_legal_keys(tmp_path) -> None:
    text = (model.load_vehicle.__globals__["VEHICLE_DIR"] / "bebop2.yaml").read_text()
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("mass_payload_kg", "mass_paylaod_kg"))
    with pytest.raises(ConfigError) as err:
        load_vehicle(bad)
    msg = str(err.value)
    assert "mass_paylaod_kg" in msg and "did you mean 'mass_payload_kg'" in msg and "legal keys" in msg


def test_an_unstable_input_model_is_refused(tmp_path) -> None:
    text = (model.load_vehicle.__globals__["VEHICLE_DIR"] / "bebop2.yaml").read_text()
    bad = tmp_path / "unstable.yaml"
    bad.write_text(text.replace("[[-4.301, -2.877], [10.92, -10.37]]", "[[4.301, -2.877], [10.92, 10.37]]"))
    with pytest.raises(ConfigError, match="Hurwitz"):
        load_vehicle(bad)
