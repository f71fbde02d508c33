"""Kinematics (eq 10), its inverse (eq 6-15/6-16), the quadric (eq 16) and the cable CPA (Appendix C)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from onboard import model
from onboard.model.geometry import SQRT3_2, cable_cpa, ellipsoid_axes_from_cuboid, quadric
from onboard.model.kinematics import cable_vector, swing_from_positions


def test_payload_hangs_straight_down_at_rest_and_swings_along_the_documented_axes() -> None:
    ell = 0.77
    np.testing.assert_allclose(cable_vector(0.0, 0.0, ell), [0, 0, -ell], atol=1e-15)
    assert cable_vector(0.3, 0.0, ell)[1] > 0  # theta_l > 0 -> payload towards +y
    assert cable_vector(0.0, 0.3, ell)[0] > 0  # phi_l > 0 -> payload towards +x
    assert np.linalg.norm(cable_vector(1.1, -2.0, ell)) == pytest.approx(ell)


def test_inverse_kinematics_round_trips_including_large_angles() -> None:
    rng = np.random.default_rng(3)
    theta = rng.uniform(-1.5, 1.5, 500)
    phi = rng.uniform(-3.1, 3.1, 500)
    p_q = rng.uniform(-3, 3, (500, 3))
    p_l = p_q + cable_vector(theta, phi, 0.77)
    th2, ph2, ell = swing_from_positions(p_q, p_l)
    np.testing.assert_allclose(th2, theta, atol=1e-9)
    np.testing.assert_allclose(ph2, phi, atol=1e-9)
    np.testing.assert_allclose(ell, 0.77, atol=1e-12)


def test_inverse_kinematics_agrees_with_the_printed_equations_for_a_hanging_payload() -> None:
    p_q = np.array([0.2, -0.1, 1.5])
    p_l = p_q + cable_vector(0.2, -0.35, 0.77)
    th, ph, _ = swing_from_positions(p_q, p_l)
    d = p_l - p_q
    assert ph == pytest.approx(math.atan(-d[0] / d[2]))  # eq 6-15 as printed
    assert th == pytest.approx(math.asin(d[1] / np.linalg.norm(d)))  # eq 6-16


def test_payload_position_of_a_state_uses_eq_10() -> None:
    x = model.hover_state((1.0, 2.0, 1.5), swing_rad=(0.1, -0.2))
    np.testing.assert_allclose(model.payload_position(x), np.array([1.0, 2.0, 1.5]) + cable_vector(0.1, -0.2, 0.77))


def test_ellipsoid_through_the_cuboid_corners() -> None:
    size = np.array([0.5, 0.5, 1.8])
    axes = ellipsoid_axes_from_cuboid(size)
    np.testing.assert_allclose(axes, SQRT3_2 * size)
    corner = size / 2
    assert quadric(corner, np.zeros(3), axes) == pytest.approx(0.0, abs=1e-12)
    assert quadric(np.zeros(3), np.zeros(3), axes) == -1.0
    assert quadric(np.array([3.0, 0, 0]), np.zeros(3), axes) > 0
    np.testing.assert_allclose(ellipsoid_axes_from_cuboid(size, 0.2), SQRT3_2 * size + 0.2)


def test_cable_closest_point_matches_a_brute_force_search() -> None:
    rng = np.random.default_rng(11)
    s_grid = np.linspace(0.0, 1.0, 20001)
    for _ in range(300):
        center = rng.uniform(-1, 1, 3)
        axes = rng.uniform(0.2, 1.5, 3)
        p_q = rng.uniform(-3, 3, 3)
        p_l = p_q + rng.normal(size=3)
        pts = p_q + s_grid[:, None] * (p_l - p_q)
        brute = np.min(quadric(pts, center, axes))
        p_c, s = cable_cpa(p_q, p_l, center, axes)
        assert 0.0 <= s <= 1.0
        assert quadric(p_c, center, axes) == pytest.approx(brute, abs=1e-6)
        assert quadric(p_c, center, axes) <= brute + 1e-9


def test_cable_closest_point_in_casadi_agrees_with_numpy() -> None:
    import casadi as ca

    a, b, c, ax = (ca.SX.sym(n, 3) for n in ("pq", "pl", "c", "ax"))
    p_c, s = cable_cpa(a, b, c, ax)
    fn = ca.Function("cpa", [a, b, c, ax], [p_c, s])
    rng = np.random.default_rng(5)
    for _ in range(50):
        args = [rng.uniform(-2, 2, 3), rng.uniform(-2, 2, 3), rng.uniform(-1, 1, 3), rng.uniform(0.3, 1, 3)]
        pc_ca, s_ca = fn(*args)
        pc_np, s_np = cable_cpa(*args)
        np.testing.assert_allclose(np.asarray(pc_ca).ravel(), pc_np, atol=1e-12)
        assert float(s_ca) == pytest.approx(float(s_np), abs=1e-12)
