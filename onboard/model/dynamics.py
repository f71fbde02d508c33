"""The one MAVP model as CasADi expressions: input model, control force, Lagrangian EOM, drag.

Built once, symbolically, from the Lagrangian; the planner, the estimators and the simulator all call the
functions defined here (through :mod:`onboard.model`), none re-types an equation.

Equations (article numbering, report in brackets; errata from SEED-NOTES):

* Input model (eq 1-2, [6-7..6-9, 7-2..7-4]): x_th' = A_th x_th + B_th u_th, theta_q = C_th x_th, and the
  same for roll (C_ph with the corrected sign, erratum 1). Vertical: eq 7-4's climb-rate model
  x_z' = A_z x_z + B_z u_w, zdot_m = C_z x_z, and its derivative zddot_m = C_z A_z x_z + C_z B_z u_w
  (erratum 2: eq 47 / 7-5 as printed is not the derivative of eq 7-4).
* Control force (eq 3, [6-5, 6-6, 6-10]): F_u = [m g tan(theta_q)/cos(phi_q), -m g tan(phi_q), F_q + m g],
  F_q = m zddot_m, m = m_q + m_l; optionally + k_Dq zdot_m on z (the climb loop's drag compensation,
  vehicle file ``climb_drag_compensation``; off gives the thesis' literal model).
* Kinematics (eq 8-11): p_l = p_q + R_x(pi) R_y(phi_l) R_x(theta_l) [0, 0, l]^T.
* Lagrangian (eq 12 with erratum 5, [5-10..5-12]): L = 1/2 m_q |p_q'|^2 + 1/2 m_l |p_l'|^2
  - g (m_q z_q + m_l z_l).
* EOM (eq 13, [5-24]): M(q) q'' = F - D(q') - C(q, q') - G(q), with M = d^2T/dq'^2,
  C = (d(M q')/dq) q' - dT/dq, G = dV/dq, all by automatic differentiation of L. M is block
  [[m I3, m_l J], [m_l J^T, m_l J^T J]] (J = dr_ql/d(theta_l, phi_l)); it is solved by the Schur
  complement of its constant m I3 block, which keeps the expression small for the NLP.
* Drag (eq 4, 6, 7): F_Dq = k_Dq p_q' (erratum 4: no 1/2), [tau_th, tau_ph] = k_Dl l^3 [w|w|] per angle.
* External forces w (simulator only): a force f_q on the quadrotor enters as [f_q, 0, 0]; a force f_l on
  the payload as its generalised force [f_l, J^T f_l].
"""

from __future__ import annotations

from functools import lru_cache

import casadi as ca

from onboard.model.kinematics import cable_vector
from onboard.model.layout import NU, NW, NX
from onboard.model.params import N_PARAMS, PARAM_NAMES

_P = {name: i for i, name in enumerate(PARAM_NAMES)}


def _param(p: ca.SX, name: str) -> ca.SX:
    return p[_P[name]]


def _io_matrices(p: ca.SX, prefix: str) -> tuple[ca.SX, ca.SX, ca.SX]:
    i = _P[f"{prefix}_A11"]
    A = ca.vertcat(ca.horzcat(p[i], p[i + 1]), ca.horzcat(p[i + 2], p[i + 3]))
    B = ca.vertcat(p[i + 4], p[i + 5])
    C = ca.horzcat(p[i + 6], p[i + 7])
    return A, B, C


def input_model(xc: ca.SX, u: ca.SX, p: ca.SX) -> dict[str, ca.SX]:
    """x_c' and the input model's outputs: true pitch, roll, model climb rate and vertical acceleration."""
    At, Bt, Ct = _io_matrices(p, "pitch")
    Ar, Br, Cr = _io_matrices(p, "roll")
    Az, Bz, Cz = _io_matrices(p, "climb")
    xt, xr, xz = xc[0:2], xc[2:4], xc[4:6]
    xt_d = At @ xt + Bt * u[0]
    xr_d = Ar @ xr + Br * u[1]
    xz_d = Az @ xz + Bz * u[2]
    return {
        "xc_dot": ca.vertcat(xt_d, xr_d, xz_d),
        "pitch_rad": Ct @ xt,
        "roll_rad": Cr @ xr,
        "climb_rate_m_s": Cz @ xz,
        "vert_acc_m_s2": Cz @ xz_d,  # d/dt (C_z x_z) = C_z (A_z x_z + B_z u_w), erratum 2
    }


def control_force(pitch: ca.SX, roll: ca.SX, vert_acc: ca.SX, climb_rate: ca.SX, p: ca.SX) -> ca.SX:
    """F_u in ENU [N] (article eq 3), with the optional climb-loop drag compensation."""
    m = _param(p, "m_q") + _param(p, "m_l")
    g = _param(p, "g")
    comp = _param(p, "climb_drag_comp") * _param(p, "k_Dq") * climb_rate
    return ca.vertcat(
        m * g * ca.tan(pitch) / ca.cos(roll),
        -m * g * ca.tan(roll),
        m * vert_acc + m * g + comp,
    )


def lagrangian_terms(q: ca.SX, qd: ca.SX, p: ca.SX) -> dict[str, ca.SX]:
    """Kinetic and potential energy and the EOM terms M, C, G from the Lagrangian (eq 12-13)."""
    mq, ml, ell, g = _param(p, "m_q"), _param(p, "m_l"), _param(p, "l"), _param(p, "g")
    r = cable_vector(q[3], q[4], ell)
    J = ca.jacobian(r, q[3:5])  # 3x2, dr/d(theta_l, phi_l)
    vq = qd[0:3]
    vl = vq + J @ qd[3:5]
    T = 0.5 * mq * ca.dot(vq, vq) + 0.5 * ml * ca.dot(vl, vl)
    V = g * (mq * q[2] + ml * (q[2] + r[2]))  # eq 5-11 (erratum 5)
    M = ca.hessian(T, qd)[0]
    mom = ca.gradient(T, qd)  # = M q'
    C = ca.jacobian(mom, q) @ qd - ca.gradient(T, q)
    G = ca.gradient(V, q)
    return {"T": T, "V": V, "M": M, "C": C, "G": G, "J": J, "r": r}


def drag(qd: ca.SX, p: ca.SX) -> ca.SX:
    """D(q') of eq 7: linear quadrotor drag (eq 4) and the payload's quadratic drag moments (eq 6)."""
    k_dq, k_dl, ell = _param(p, "k_Dq"), _param(p, "k_Dl"), _param(p, "l")
    w = qd[3:5]
    tau = k_dl * ell**3 * w * ca.fabs(w)  # w^2 * w/|w|, smooth at 0
    return ca.vertcat(k_dq * qd[0:3], tau)


def mechanical_accel(q: ca.SX, qd: ca.SX, f_u: ca.SX, f_payload: ca.SX, p: ca.SX,
                     with_drag: bool = True) -> ca.SX:
    """q'' from eq 13, solved through the Schur complement of M's constant m*I3 block."""
    terms = lagrangian_terms(q, qd, p)
    J = terms["J"]
    m = _param(p, "m_q") + _param(p, "m_l")
    gen_force = ca.vertcat(f_u + f_payload, J.T @ f_payload)
    rhs = gen_force - terms["C"] - terms["G"]
    if with_drag:
        rhs = rhs - drag(qd, p)
    M = terms["M"]
    B = M[0:3, 3:5]          # m_l J
    D = M[3:5, 3:5]          # m_l J^T J
    b1, b2 = rhs[0:3], rhs[3:5]
    S = D - (B.T @ B) / m    # 2x2 Schur complement, positive definite away from theta_l = +-90 deg
    det = S[0, 0] * S[1, 1] - S[0, 1] * S[1, 0]
    S_inv = ca.vertcat(ca.horzcat(S[1, 1], -S[0, 1]), ca.horzcat(-S[1, 0], S[0, 0])) / det
    qdd2 = S_inv @ (b2 - B.T @ b1 / m)
    qdd1 = (b1 - B @ qdd2) / m
    return ca.vertcat(qdd1, qdd2)


def full_derivative(x: ca.SX, u: ca.SX, p: ca.SX, w: ca.SX) -> ca.SX:
    """x' = f(x, u, p, w) (eq 15): input model (eq 2) cascaded into the mechanical model (eq 14)."""
    io = input_model(x[0:6], u, p)
    f_u = control_force(io["pitch_rad"], io["roll_rad"], io["vert_acc_m_s2"], io["climb_rate_m_s"], p)
    q, qd = x[6:11], x[11:16]
    qdd = mechanical_accel(q, qd, f_u + w[0:3], w[3:6], p)
    return ca.vertcat(io["xc_dot"], qd, qdd)


@lru_cache(maxsize=1)
def casadi_functions() -> dict[str, ca.Function]:
    """The compiled-once CasADi functions everyone evaluates.

    * ``f(x, u, p, w) -> x_dot``         full model
    * ``f_mech(x_q, F, p) -> x_q_dot``   mechanical model with a given control force (eq 14)
    * ``f_mech_nodrag``                  the same without drag (for energy checks)
    * ``outputs(x, u, p) -> [pitch, roll, climb_rate, vert_acc, F_u(3)]``
    * ``energy(x_q, p) -> [T, V]``
    """
    x = ca.SX.sym("x", NX)
    u = ca.SX.sym("u", NU)
    p = ca.SX.sym("p", N_PARAMS)
    w = ca.SX.sym("w", NW)
    xq = ca.SX.sym("xq", 10)
    F = ca.SX.sym("F", 3)
    zero3 = ca.SX.zeros(3)
    io = input_model(x[0:6], u, p)
    f_u = control_force(io["pitch_rad"], io["roll_rad"], io["vert_acc_m_s2"], io["climb_rate_m_s"], p)
    terms = lagrangian_terms(xq[0:5], xq[5:10], p)
    return {
        "f": ca.Function("mavp_f", [x, u, p, w], [full_derivative(x, u, p, w)],
                         ["x", "u", "p", "w"], ["x_dot"]),
        "f_mech": ca.Function(
            "mavp_f_mech", [xq, F, p],
            [ca.vertcat(xq[5:10], mechanical_accel(xq[0:5], xq[5:10], F, zero3, p))]),
        "f_mech_nodrag": ca.Function(
            "mavp_f_mech_nodrag", [xq, F, p],
            [ca.vertcat(xq[5:10], mechanical_accel(xq[0:5], xq[5:10], F, zero3, p, with_drag=False))]),
        "outputs": ca.Function(
            "mavp_outputs", [x, u, p],
            [ca.vertcat(io["pitch_rad"], io["roll_rad"], io["climb_rate_m_s"], io["vert_acc_m_s2"], f_u)]),
        "energy": ca.Function("mavp_energy", [xq, p], [ca.vertcat(terms["T"], terms["V"])]),
    }


def symbolic_derivative(x: ca.SX | ca.MX, u: ca.SX | ca.MX, p: ca.SX | ca.MX,
                        w: ca.SX | ca.MX | None = None) -> ca.SX | ca.MX:
    """f(x, u, p, w) for embedding in an NLP (works on SX and MX); ``w`` (6) the external forces
    [on the quadrotor, on the payload] ENU [N], None: none."""
    return casadi_functions()["f"](x, u, p, ca.DM.zeros(NW) if w is None else w)
