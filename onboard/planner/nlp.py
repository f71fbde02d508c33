"""Multiple-shooting NLP transcription solved to convergence by IPOPT: the reference method.

Decision variables, stage-wise (the order FATROP-style structure detection expects)::

    z = [u_0, x_1, s_1,  u_1, x_2, s_2,  ...,  u_{N-1}, x_N, s_N]      (22 per stage)

Constraints per stage k = 0..N-1: the RK2 defect x_{k+1} - F(x_k, u_k) = 0 (eq 34) and the path
constraints g(x_{k+1}, s_{k+1}) in [g_lb, g_ub] (eq 37-39). Bounds (eq 35-36) are variable bounds.
x_0, the stage parameters P and the vehicle vector enter as NLP parameters, so one build serves every
solve. Warm start: the shifted previous primal and dual solution (IPOPT's warm_start_init_point).
The objective and constraints are MX calls of the mapped stage functions (quick to build: 0.3 s at N = 200
against 1.3 s for one SX graph), and IPOPT gets the constraints' Jacobian and the Lagrangian's exact Hessian
assembled stage by stage (:mod:`onboard.planner.nlp_derivatives`), not casadi's differentiation of the whole
graph (of the MX graph its Hessian is NaN: the square roots of zero weights).
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np

from onboard.model.layout import NU, NX
from onboard.model.params import N_PARAMS
from onboard.planner.base import Iterate, RawOutcome
from onboard.planner.nlp_derivatives import nlp_derivatives, stage_parts
from onboard.planner.problem import FREE_STAGES, NS, PlannerProblem

_OK = {"Solve_Succeeded", "Solved_To_Acceptable_Level"}
_CUT = {"User_Requested_Stop", "Maximum_WallTime_Exceeded", "Maximum_CpuTime_Exceeded"}


class _Deadline(ca.Callback):
    """IPOPT iteration callback that stops the solve once a wall-clock deadline has passed, so one
    solver instance honours any per-solve time budget."""

    def __init__(self, nx: int, ng: int) -> None:
        ca.Callback.__init__(self)
        self.nx, self.ng = nx, ng
        self.deadline: float | None = None
        self.construct("mavp_planner_deadline", {})

    def get_n_in(self) -> int:
        return ca.nlpsol_n_out()

    def get_n_out(self) -> int:
        return 1

    def get_name_in(self, i: int) -> str:
        return ca.nlpsol_out(i)

    def get_name_out(self, i: int) -> str:
        return "stop"

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        name = ca.nlpsol_out(i)
        if name == "f":
            return ca.Sparsity.scalar()
        if name in ("x", "lam_x"):
            return ca.Sparsity.dense(self.nx)
        if name in ("g", "lam_g"):
            return ca.Sparsity.dense(self.ng)
        return ca.Sparsity(0, 0)

    def eval(self, arg: list) -> list:
        return [1 if self.deadline is not None and time.perf_counter() > self.deadline else 0]


def nlp_expressions(pr: PlannerProblem, sym: type[ca.SX] | type[ca.MX] = ca.SX) -> dict[str, ca.SX | ca.MX]:
    """The NLP as ``ca.nlpsol`` takes it: x = z (module docstring), p = [x_0; vec(P); pv], f, g; in ``sym``
    (ca.SX: one expression graph; ca.MX: calls of the mapped stage functions, quick to build)."""
    N = pr.N
    z = sym.sym("z", (NU + NX + NS) * N)
    p = sym.sym("p", NX + pr.np * (N + 1) + N_PARAMS)
    q = stage_parts(pr, z, p)
    x0, P, pv, U, X1, S1 = q["x0"], q["P"], q["pv"], q["U"], q["X1"], q["S1"]
    X = ca.horzcat(x0, X1)
    J = pr.objective(X, U, ca.horzcat(sym.zeros(NS, 1), S1), P, pv)
    Fk = pr.dynamics.map(N)(X[:, :N], U, P[:, :N], pv)
    Gk = pr.path_constraints.map(N)(X1, S1, P[:, 1:], pv)
    g = ca.reshape(ca.vertcat(X1 - Fk, Gk), -1, 1)
    return {"x": z, "p": p, "f": J, "g": g}


class IpoptMethod:
    """Fully converged IPOPT on the multiple-shooting NLP (the reference the fast method is judged by)."""

    name = "ipopt"

    def __init__(self, problem: PlannerProblem, progress: bool = True) -> None:
        self.problem = pr = problem
        N, nz = pr.N, NU + NX + NS
        self.nz = nz
        nlp = nlp_expressions(pr, ca.MX)
        z, g = nlp["x"], nlp["g"]
        self.ng = NX + pr.ng
        sol = pr.config.solver
        opts = {
            "ipopt.print_level": sol.ipopt_print_level, "print_time": False,
            "ipopt.max_iter": sol.ipopt_max_iterations, "ipopt.tol": sol.tolerance,
            "ipopt.linear_solver": sol.ipopt_linear_solver, "ipopt.sb": "yes",
            "ipopt.warm_start_init_point": "yes", "ipopt.warm_start_bound_push": 1e-6,
            "ipopt.warm_start_mult_bound_push": 1e-6, "ipopt.mu_init": 1e-2,
            # slacks sit on their bound s >= 0 with a 1e4 price: IPOPT's default bound relaxation (1e-8)
            # would let them go negative and "earn" cost, so keep bounds exact.
            "ipopt.bound_relax_factor": 0.0, "calc_lam_p": False, "ipopt.nlp_scaling_method": "none",
        }
        self._deadline = _Deadline(z.numel(), g.numel())
        opts["iteration_callback"] = self._deadline
        # exact derivatives stage by stage (casadi's default differentiates the whole N-stage graph)
        opts["jac_g"], opts["hess_lag"] = nlp_derivatives(pr, nlp, progress)
        self.solver = ca.nlpsol("mavp_planner_ipopt", "ipopt", nlp, opts)
        lbz = np.concatenate([pr.u_lb, pr.x_lb, np.zeros(NS)])
        ubz = np.concatenate([pr.u_ub, pr.x_ub, np.full(NS, np.inf)])
        self.lbz, self.ubz = np.tile(lbz, N), np.tile(ubz, N)
        for k in range(min(FREE_STAGES, N)):  # as the RTI: no state bounds on the first stages after x_0
            self.lbz[k * nz + NU:k * nz + NU + NX] = -np.inf
            self.ubz[k * nz + NU:k * nz + NU + NX] = np.inf
        self.lbg = np.tile(np.concatenate([np.zeros(NX), pr.g_lb]), N)
        self.ubg = np.tile(np.concatenate([np.zeros(NX), pr.g_ub]), N)

    def solve(self, x0: np.ndarray, P: np.ndarray, guess: Iterate, t_budget_s: float | None) -> RawOutcome:
        pr, N = self.problem, self.problem.N
        z0 = np.vstack([guess.U, guess.X[:, 1:], guess.S[:, 1:]]).T.ravel()
        args = {"x0": z0, "p": np.concatenate([x0, P.T.ravel(), pr.pv]), "lbx": self.lbz, "ubx": self.ubz,
                "lbg": self.lbg, "ubg": self.ubg}
        if guess.lam_g is not None and guess.lam_x is not None:
            args["lam_g0"] = guess.lam_g.ravel()
            args["lam_x0"] = guess.lam_x.ravel()
        self._deadline.deadline = None if t_budget_s is None else time.perf_counter() + t_budget_s
        res = self.solver(**args)
        st = self.solver.stats()
        Z = np.asarray(res["x"], float).reshape(N, self.nz).T
        X = np.concatenate([x0[:, None], Z[NU:NU + NX]], axis=1)
        S = np.concatenate([np.zeros((NS, 1)), Z[NU + NX:]], axis=1)
        it = Iterate(X=X, U=Z[:NU].copy(), S=S,
                     lam_g=np.asarray(res["lam_g"], float).reshape(N, self.ng),
                     lam_x=np.asarray(res["lam_x"], float).reshape(N, self.nz))
        status = str(st.get("return_status", ""))
        finite = bool(np.all(np.isfinite(Z)))
        converged = status in _OK
        out_of_time = status in _CUT
        ok = finite and (converged or status in {"Maximum_Iterations_Exceeded"} or out_of_time)
        return RawOutcome(iterate=it, ok=ok, converged=converged, out_of_time=out_of_time,
                          iterations=int(st.get("iter_count", 0)), message=f"ipopt: {status}")
