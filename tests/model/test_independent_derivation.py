"""An independent sympy derivation of the Euler-Lagrange equations agrees with the CasADi model."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from onboard.model.dynamics import casadi_functions
from onboard.model.params import default_vehicle


def _sympy_accel():
    """q'' from Lagrange's equations, derived here from scratch with sympy (report eq 5-5 .. 5-24)."""
    t = sp.symbols("t")
    mq, ml, ell, g, kq, kl = sp.symbols("m_q m_l l g k_Dq k_Dl", positive=True)
    Fx, Fy, Fz = sp.symbols("F_x F_y F_z")
    xq, yq, zq, th, ph = (sp.Function(n)(t) for n in ("x", "y", "z", "theta", "phi"))
    q = [xq, yq, zq, th, ph]
    Rx = lambda a: sp.Matrix([[1, 0, 0], [0, sp.cos(a), -sp.sin(a)], [0, sp.sin(a), sp.cos(a)]])  # noqa: E731
    Ry = lambda a: sp.Matrix([[sp.cos(a), 0, sp.sin(a)], [0, 1, 0], [-sp.sin(a), 0, sp.cos(a)]])  # noqa: E731
    p_q = sp.Matrix([xq, yq, zq])
    p_l = p_q + Rx(sp.pi) * Ry(ph) * Rx(th) * sp.Matrix([0, 0, ell])  # eq 5-5
    v_q, v_l = p_q.diff(t), p_l.diff(t)
    T = sp.Rational(1, 2) * (mq * v_q.dot(v_q) + ml * v_l.dot(v_l))
    V = g * (mq * zq + ml * p_l[2])
    L = T - V
    qd = [qi.diff(t) for qi in q]
    drag = [kq * qd[0], kq * qd[1], kq * qd[2],
            kl * ell**3 * qd[3] * sp.Abs(qd[3]), kl * ell**3 * qd[4] * sp.Abs(qd[4])]
    force = [Fx, Fy, Fz, 0, 0]
    eqs = [sp.diff(L.diff(qd[i]), t) - L.diff(q[i]) - force[i] + drag[i] for i in range(5)]
    qdd = [qi.diff(t, 2) for qi in q]
    # replace functions by plain symbols, then solve the linear system in q''
    Q = sp.symbols("q0:5")
    QD = sp.symbols("qd0:5")
    QDD = sp.symbols("qdd0:5")
    subs = {}
    for i in range(5):
        subs[qdd[i]] = QDD[i]
    for i in range(5):
        subs[qd[i]] = QD[i]
    for i in range(5):
        subs[q[i]] = Q[i]
    eqs = [e.subs(subs) for e in eqs]
    A, b = sp.linear_eq_to_matrix(eqs, QDD)
    args = (*Q, *QD, Fx, Fy, Fz, mq, ml, ell, g, kq, kl)
    return sp.lambdify(args, A, "numpy"), sp.lambdify(args, b, "numpy")


def test_sympy_lagrange_derivation_agrees_with_the_casadi_model_on_random_states() -> None:
    A_fn, b_fn = _sympy_accel()
    v = default_vehicle().replace(mass_payload_kg=0.137)  # a payload heavy enough to matter
    p = v.to_vector()
    f_mech = casadi_functions()["f_mech"]
    rng = np.random.default_rng(7)
    for _ in range(25):
        q = np.concatenate([rng.uniform(-2, 2, 3), rng.uniform(-1.2, 1.2, 2)])
        qd = rng.uniform(-3, 3, 5)
        force = rng.uniform(-3, 3, 3) + np.array([0, 0, v.mass_total_kg * v.gravity_m_s2])
        args = (*q, *qd, *force, v.mass_quad_kg, v.mass_payload_kg, v.cable_length_m, v.gravity_m_s2,
                v.drag_quad_n_s_m, v.drag_payload_n_s2_m2)
        qdd_ref = np.linalg.solve(np.asarray(A_fn(*args), float), np.asarray(b_fn(*args), float).ravel())
        out = np.asarray(f_mech(np.concatenate([q, qd]), force, p), float).ravel()
        np.testing.assert_allclose(out[0:5], qd, rtol=0, atol=0)
        np.testing.assert_allclose(out[5:10], qdd_ref, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("theta_deg", [0.0, 30.0, -60.0])
def test_mass_matrix_is_symmetric_positive_definite(theta_deg: float) -> None:
    import casadi as ca

    from onboard.model.dynamics import lagrangian_terms

    q, qd, p = ca.SX.sym("q", 5), ca.SX.sym("qd", 5), ca.SX.sym("p", len(default_vehicle().to_vector()))
    M = ca.Function("M", [q, p], [lagrangian_terms(q, qd, p)["M"]])
    Mv = np.asarray(M([0, 0, 1, np.radians(theta_deg), 0.4], default_vehicle().to_vector()), float)
    np.testing.assert_allclose(Mv, Mv.T, atol=1e-14)
    assert np.all(np.linalg.eigvalsh(Mv) > 0)
