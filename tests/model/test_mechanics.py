"""Physics of the Lagrangian MAVP model (article eq 8-15) against closed-form oracles."""

from __future__ import annotations

import math

import numpy as np
import pytest

from onboard import model
from onboard.model.dynamics import casadi_functions
from onboard.model.integrators import rk4
from onboard.model.layout import IDX
from onboard.model.params import default_vehicle

V = default_vehicle()


def _mech(params, with_drag: bool = True):
    f = casadi_functions()["f_mech" if with_drag else "f_mech_nodrag"]
    p = params.to_vector()

    def deriv(xq, force):
        return np.asarray(f(xq, force, p), float).ravel()

    return deriv


def _swing_period(params, theta0: float, phi0: float, t_end: float = 8.0, dt: float = 1e-3) -> tuple:
    """Integrate the drag-free mechanical model with F = (0, 0, m g); period from upward zero crossings."""
    deriv = _mech(params, with_drag=False)
    force = np.array([0.0, 0.0, params.mass_total_kg * params.gravity_m_s2])
    xq = np.zeros(10)
    xq[2], xq[3], xq[4] = 1.0, theta0, phi0
    angle_index = 3 if theta0 else 4
    t, prev, crossings = 0.0, xq[angle_index], []
    while t < t_end:
        xq = rk4(lambda x, _u: deriv(x, force), xq, None, dt)
        t += dt
        cur = xq[angle_index]
        if prev < 0.0 <= cur:
            crossings.append(t - dt * cur / (cur - prev))
        prev = cur
    return np.diff(crossings)


def test_hover_is_an_equilibrium_of_the_full_model() -> None:
    for pos in ((0.0, 0.0, 1.0), (-2.0, 1.0, 2.2)):
        x_dot = model.derivative(model.hover_state(pos), np.zeros(3))
        assert np.max(np.abs(x_dot)) < 1e-12


def test_small_swing_period_with_the_pivot_held_is_that_of_a_simple_pendulum() -> None:
    held = V.replace(mass_quad_kg=1e6)  # an immovable pivot
    expected = 2 * math.pi * math.sqrt(V.cable_length_m / V.gravity_m_s2)
    assert expected == pytest.approx(1.760, abs=1e-3)
    for theta0, phi0 in ((math.radians(1.0), 0.0), (0.0, math.radians(1.0))):
        periods = _swing_period(held, theta0, phi0)
        assert len(periods) >= 3
        assert np.mean(periods) == pytest.approx(expected, rel=2e-4)


def test_small_swing_period_of_the_free_system_includes_the_quadrotor_recoil() -> None:
    m = V.mass_total_kg
    expected = 2 * math.pi * math.sqrt(V.cable_length_m * V.mass_quad_kg / (V.gravity_m_s2 * m))
    assert expected == pytest.approx(1.741, abs=1e-3)
    for theta0, phi0 in ((math.radians(1.0), 0.0), (0.0, math.radians(1.0))):
        assert np.mean(_swing_period(V, theta0, phi0)) == pytest.approx(expected, rel=2e-4)
    heavy = V.replace(mass_payload_kg=0.25)  # a heavy payload makes the recoil visible
    expected_heavy = 2 * math.pi * math.sqrt(
        heavy.cable_length_m * heavy.mass_quad_kg / (heavy.gravity_m_s2 * heavy.mass_total_kg))
    assert np.mean(_swing_period(heavy, math.radians(1.0), 0.0)) == pytest.approx(expected_heavy, rel=5e-4)


def test_energy_is_conserved_without_drag_under_a_constant_gravity_balancing_force() -> None:
    heavy = V.replace(mass_payload_kg=0.2)
    deriv = _mech(heavy, with_drag=False)
    energy = casadi_functions()["energy"]
    p = heavy.to_vector()
    force = np.array([0.0, 0.0, heavy.mass_total_kg * heavy.gravity_m_s2])
    xq = np.array([0.0, 0.0, 1.0, 0.6, -0.9, 0.3, -0.2, 0.1, 1.5, -2.0])

    def total(xq: np.ndarray) -> float:
        kin, pot = np.asarray(energy(xq, p), float).ravel()
        return kin + pot - float(force @ xq[0:3])  # the constant force's potential

    e0 = total(xq)
    drift = 0.0
    for _ in range(4000):
        xq = rk4(lambda x, _u: deriv(x, force), xq, None, 1e-3)
        drift = max(drift, abs(total(xq) - e0))
    assert drift / abs(e0) < 1e-7
    assert abs(xq[3]) > 0.05  # it really swung


def test_drag_dissipates_energy() -> None:
    deriv = _mech(V, with_drag=True)
    energy = casadi_functions()["energy"]
    p = V.to_vector()
    force = np.array([0.0, 0.0, V.mass_total_kg * V.gravity_m_s2])
    xq = np.array([0.0, 0.0, 1.0, 0.5, 0.0, 0.5, 0.0, 0.0, 0.0, 0.0])
    es = []
    for _ in range(3000):
        xq = rk4(lambda x, _u: deriv(x, force), xq, None, 1e-3)
        kin, pot = np.asarray(energy(xq, p), float).ravel()
        es.append(kin + pot - force @ xq[0:3])
    assert np.all(np.diff(es) <= 1e-12)
    assert es[-1] < es[0] - 1e-3


@pytest.mark.parametrize("axis", ["pitch", "roll"])
def test_terminal_speed_under_a_held_tilt_is_m_g_tan_theta_over_k_dq(axis: str) -> None:
    cmd = math.radians(10.0)
    u = np.array([cmd, 0.0, 0.0]) if axis == "pitch" else np.array([0.0, cmd, 0.0])
    x = model.hover_state((0.0, 0.0, 1.5))
    for _ in range(2000):  # 40 s at 20 ms: many time constants m / k_Dq = 1.8 s
        x = model.step(x, u, 0.02)
    tilt = model.outputs(x, u)["pitch_rad" if axis == "pitch" else "roll_rad"]
    assert tilt == pytest.approx(cmd * (0.918 if axis == "pitch" else 0.922), rel=2e-3)
    m, g, k = V.mass_total_kg, V.gravity_m_s2, V.drag_quad_n_s_m
    if axis == "pitch":
        assert x[IDX["vx_q_m_s"]] == pytest.approx(m * g * math.tan(tilt) / k, rel=1e-3)
        assert abs(x[IDX["vy_q_m_s"]]) < 1e-9
    else:  # eq 3: F_y = -m g tan(roll)
        assert x[IDX["vy_q_m_s"]] == pytest.approx(-m * g * math.tan(tilt) / k, rel=1e-3)
        assert abs(x[IDX["vx_q_m_s"]]) < 1e-9
    # the payload's start-up swing is damped only by its weak quadratic drag, so a residual
    # pendulum oscillation still couples into z at the 1e-4 m/s level after 40 s
    assert abs(x[IDX["vz_q_m_s"]]) < 1e-3


def test_terminal_speed_at_ten_degrees_of_true_tilt_is_2_9_m_s() -> None:
    m, g, k = V.mass_total_kg, V.gravity_m_s2, V.drag_quad_n_s_m
    assert m * g * math.tan(math.radians(10.0)) / k == pytest.approx(3.16, abs=0.01)
    # SEED-NOTES quotes 2.9 m/s for a 10 deg command: the true tilt is 0.918 * 10 deg
    assert m * g * math.tan(math.radians(10.0 * 0.918)) / k == pytest.approx(2.9, abs=0.01)


def test_accelerating_east_swings_the_payload_back_west_first() -> None:
    x = model.hover_state((0.0, 0.0, 1.5))
    u = np.array([math.radians(10.0), 0.0, 0.0])
    phis = []
    for _ in range(30):
        x = model.step(x, u, 0.01)
        phis.append(x[IDX["phi_l_rad"]])
    assert min(phis) < -0.01  # phi_l < 0: payload behind (towards -x)
    assert model.payload_position(x)[0] < x[IDX["x_q_m"]]
