"""IPOPT's derivatives of the multiple-shooting NLP, assembled stage by stage: ``jac_g`` and ``hess_lag``.

The NLP of :mod:`onboard.planner.nlp` is stage-separable. With the decision vector ordered
``z = [u_0, x_1, s_1, u_1, ..., u_{N-1}, x_N, s_N]``, constraint block k (k = 0..N-1) is
c_k = [x_{k+1} - F(x_k, u_k); g(x_{k+1}, s_{k+1})], the objective's stage k term is |r_s(x_k, u_k)|^2 (the
terminal |r_t(x_N)|^2; the slacks enter linearly), and no non-linear term couples two stages.

* **Jacobian**: block row k depends on the contiguous columns of (x_k, s_k, u_k, x_{k+1}, s_{k+1}) (for k = 0:
  u_0, x_1, s_1; x_0 is a parameter), so it is one small stage Jacobian placed at its offset.
* **Hessian of the Lagrangian**: with multipliers sigma (objective), mu_k (defect k) and nu_k (path rows of
  block k, at stage k+1), and x_{k+1} entering its defect linearly, it is block diagonal over w_0 = u_0,
  w_k = (x_k, s_k, u_k) for 0 < k < N (contiguous in z) and w_N = (x_N, s_N), with blocks the Hessians of

      L_0 = sigma |r_s(x_0, u_0)|^2 - mu_0 . F(x_0, u_0)
      L_k = sigma |r_s(x_k, u_k)|^2 - mu_k . F(x_k, u_k) + nu_{k-1} . g(x_k, s_k)
      L_N = sigma |r_t(x_N)|^2 + nu_{N-1} . g(x_N, s_N)

Each stage function is one small SX function, differentiated once, compiled with gcc when
``solver.compile`` is set (:mod:`onboard.codegen`; cached on disk, independent of N) and mapped over
the stages. casadi's default instead differentiates the whole N-stage graph: at N = 200 (the pre-generated
baseline) 7.5 s to build the Hessian and 2.5 s the Jacobian, and 38 ms per Hessian evaluation (a function of
4.2 million instructions). ``tests/planner/test_nlp_derivatives.py`` checks both against that default.
"""

from __future__ import annotations

import casadi as ca

from onboard.codegen import compile_functions
from onboard.model.layout import NU, NX
from onboard.model.params import N_PARAMS
from onboard.planner.problem import NS, PlannerProblem

NZ = NU + NX + NS                          # decision variables per stage


def _triu_hessian(expr: ca.SX, w: ca.SX) -> ca.SX:
    return ca.triu(ca.hessian(expr, w)[0])


def stage_functions(pr: PlannerProblem) -> dict[str, ca.Function]:
    """The SX stage functions (module docstring):

    * ``h0(x0, u, p, pv, sigma, mu)``, ``hk(x, s, u, p, pv, sigma, mu, nu)``, ``hN(x, s, p, pv, sigma, nu)``:
      the upper-triangular Hessians of L_0 in u, L_k in (x, s, u), L_N in (x, s);
    * ``j0(x0, u, x1, s1, p, p1, pv)``: c_0's Jacobian in (u, x1, s1);
      ``jk(x, u, x1, s1, p, p1, pv)``: c_k's Jacobian in (x, s, u, x1, s1) (the s columns structurally zero)."""
    x, s, u = ca.SX.sym("x", NX), ca.SX.sym("s", NS), ca.SX.sym("u", NU)
    x1, s1 = ca.SX.sym("x1", NX), ca.SX.sym("s1", NS)
    p, p1 = ca.SX.sym("p", pr.np), ca.SX.sym("p1", pr.np)
    pv, sigma = ca.SX.sym("pv", N_PARAMS), ca.SX.sym("sigma")
    mu, nu = ca.SX.sym("mu", NX), ca.SX.sym("nu", pr.ng)
    x0 = ca.SX.sym("x0", NX)

    def stage_l(xk: ca.SX) -> ca.SX:
        return sigma * ca.sumsqr(pr.stage_residual(xk, u, p, pv)) - ca.dot(mu, pr.dynamics(xk, u, p, pv))

    def block(xk: ca.SX) -> ca.SX:
        return ca.vertcat(x1 - pr.dynamics(xk, u, p, pv), pr.path_constraints(x1, s1, p1, pv))

    path_l = ca.dot(nu, pr.path_constraints(x, s, p, pv))
    terminal_l = sigma * ca.sumsqr(pr.terminal_residual(x, p, pv))
    return {
        "h0": ca.Function("mavp_nlp_h0", [x0, u, p, pv, sigma, mu], [_triu_hessian(stage_l(x0), u)]),
        "hk": ca.Function("mavp_nlp_hk", [x, s, u, p, pv, sigma, mu, nu],
                          [_triu_hessian(stage_l(x) + path_l, ca.vertcat(x, s, u))]),
        "hN": ca.Function("mavp_nlp_hN", [x, s, p, pv, sigma, nu],
                          [_triu_hessian(terminal_l + path_l, ca.vertcat(x, s))]),
        "j0": ca.Function("mavp_nlp_j0", [x0, u, x1, s1, p, p1, pv], [ca.jacobian(block(x0), ca.vertcat(u, x1, s1))]),
        "jk": ca.Function("mavp_nlp_jk", [x, u, x1, s1, p, p1, pv],
                          [ca.horzcat(ca.jacobian(block(x), x), ca.SX(NX + pr.ng, NS), ca.jacobian(block(x), u),
                                      ca.jacobian(block(x), ca.vertcat(x1, s1)))]),
    }


def _compiled(pr: PlannerProblem, progress: bool) -> dict[str, ca.Function]:
    fs = stage_functions(pr)
    if not pr.config.solver.compile:
        return fs
    names = list(fs)
    out = compile_functions([fs[n] for n in names], tag=f"nlp_K{pr.K}", progress=progress)
    return dict(zip(names, out, strict=True))


def stage_parts(pr: PlannerProblem, z: ca.SX | ca.MX, par: ca.SX | ca.MX) -> dict[str, ca.SX | ca.MX]:
    """The NLP's stage quantities sliced from its symbols z and p = [x_0; vec(P); pv] (the one layout
    :func:`onboard.planner.nlp.nlp_expressions` and the derivatives share)."""
    N = pr.N
    Z = ca.reshape(z, NZ, N)                      # column k: [u_k, x_{k+1}, s_{k+1}]
    return {"x0": par[:NX], "P": ca.reshape(par[NX:NX + pr.np * (N + 1)], pr.np, N + 1),
            "pv": par[NX + pr.np * (N + 1):], "U": Z[:NU, :], "X1": Z[NU:NU + NX, :], "S1": Z[NU + NX:, :]}


def nlp_derivatives(pr: PlannerProblem, nlp: dict[str, ca.MX],
                    progress: bool = True) -> tuple[ca.Function, ca.Function]:
    """(jac_g, hess_lag) for ``ca.nlpsol``'s options of those names, for the MX NLP ``nlp``
    (:func:`onboard.planner.nlp.nlp_expressions` with ``ca.MX``):

    * ``jac_g(x, p) -> (g, jac_g_x)``: the constraints and their Jacobian in z;
    * ``hess_lag(x, p, lam_f, lam_g) -> hess_gamma_x_x``: the upper triangle of the Lagrangian's Hessian in z."""
    N, nb = pr.N, NX + pr.ng   # N >= 2 (the config's schema)
    fs = _compiled(pr, progress)
    z, par = nlp["x"], nlp["p"]
    q = stage_parts(pr, z, par)
    x0, P, pv, U, X1, S1 = q["x0"], q["P"], q["pv"], q["U"], q["X1"], q["S1"]
    # the constraints' Jacobian: block row k's stage Jacobian at its columns
    width = NZ + NX + NS
    J0 = fs["j0"](x0, U[:, 0], X1[:, 0], S1[:, 0], P[:, 0], P[:, 1], pv)
    Jk = ca.horzsplit(fs["jk"].map(N - 1)(X1[:, :N - 1], U[:, 1:], X1[:, 1:], S1[:, 1:], P[:, 1:N], P[:, 2:], pv),
                      width)
    rows = [ca.horzcat(J0, ca.MX(nb, NZ * N - NZ))]
    for k, Jb in enumerate(Jk, start=1):
        off = NU + (k - 1) * NZ
        rows.append(ca.horzcat(ca.MX(nb, off), Jb, ca.MX(nb, NZ * N - off - width)))
    jac_g = ca.Function("mavp_planner_jac_g", [z, par], [nlp["g"], ca.vertcat(*rows)], ["x", "p"],
                        ["g", "jac_g_x"])
    # the Lagrangian's Hessian: block diagonal
    lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", nb * N)
    Lg = ca.reshape(lam_g, nb, N)                  # column k: [mu_k, nu_k]
    mu, nu = Lg[:NX, :], Lg[NX:, :]
    H0 = fs["h0"](x0, U[:, 0], P[:, 0], pv, lam_f, mu[:, 0])
    Hk = fs["hk"].map(N - 1)(X1[:, :N - 1], S1[:, :N - 1], U[:, 1:], P[:, 1:N], pv, lam_f, mu[:, 1:], nu[:, :N - 1])
    HN = fs["hN"](X1[:, N - 1], S1[:, N - 1], P[:, N], pv, lam_f, nu[:, N - 1])
    hess = ca.Function("mavp_planner_hess_l", [z, par, lam_f, lam_g], [ca.diagcat(H0, *ca.horzsplit(Hk, NZ), HN)],
                       ["x", "p", "lam_f", "lam_g"], ["hess_gamma_x_x"])
    return jac_g, hess
