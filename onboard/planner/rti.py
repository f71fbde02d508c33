"""Gauss-Newton real-time iteration (RTI): one SQP step per control period on a structured QP (HPIPM).

Around the (shifted) iterate (x̄, ū) every stage is linearised (Diehl's RTI, the scheme acados runs):

* cost: |r(x̄ + dx, ū + du)|^2 ~ |r̄ + J d|^2, so the QP Hessian is the Gauss-Newton 2 JᵀJ (positive
  semi-definite by construction; the residual form of :mod:`onboard.planner.problem` makes this possible)
  and the gradient 2 Jᵀr̄; the slack penalty (w_slack [1, f_w, f_w])ᵀs is linear;
* dynamics: dx_{k+1} = A_k dx_k + B_k du_k + (F(x̄_k, ū_k) - x̄_{k+1});
* path constraints of stage k+1 are *folded* into stage k through the dynamics,
  g(F(x_k, u_k), s_{k+1}) ~ ḡ + G_x (A_k dx_k + B_k du_k) + G_s s_{k+1}, with s_{k+1} a control of stage
  k. This is the same QP (the linearised dynamics define dx_{k+1} exactly so), but stage N needs no
  controls, which casadi's HPIPM interface requires; and x_0 is no variable at all (nx_0 = 0).

QP variables per stage: stage 0 [du_0, s_1]; stage 1..N-1 [dx_k, du_k, s_{k+1}]; stage N [dx_N].
The QP is solved by HPIPM, either called directly (``solver.qp_backend: hpipm``, :mod:`onboard.planner.hpipm`:
one persistent workspace, bounds only where finite, one-sided rows masked, empty obstacle slots' rows
dropped, the linearisation handed over as dense per-stage blocks through casadi's zero-copy buffers) or
through casadi's ``conic('hpipm')`` (``casadi``, kept as the cross-check; a test compares the two steps).
The per-stage linearisation is one SX function mapped over the horizon in an MX function, so its size
does not grow with N; with ``solver.compile`` the whole linearisation (and the plan assessment) is
generated as C, compiled with gcc -O3 and cached on disk (:mod:`onboard.codegen`): a few seconds
for a first build, ~0.1 s to load.

Row screening (``solver.qp_row_screen``, direct backend): a row (collision or workspace) whose value at the
linearisation point is farther than the screen from its bound at every stage is left out of the QP; the step
is then checked against the left-out rows (C_k dx_k + D_k du_k within [lg, ug], in C) and, if it breaks any,
solved again with them added (after ``SCREEN_ROUNDS`` such rounds, with every row). A step that keeps every
left-out row is a KKT point of the full QP (those rows hold, with zero multipliers): the same step, from a
smaller QP (closed-loop QPs kept ~5 of 18-36 rows, re-solved in ~1 %). The screen is in each row's own units:
metres for the workspace rows, the ellipsoid's quadric (0 on S_o) for the collision rows.

``max_iterations`` > 1 turns RTI into a full-step Gauss-Newton SQP (used to check that it converges to
IPOPT's solution).
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np

from onboard.codegen import NumpyCall, compile_functions
from onboard.model.layout import NU, NX
from onboard.model.params import N_PARAMS
from onboard.planner.assess import assess_function
from onboard.planner.base import Iterate, RawOutcome
from onboard.planner.blasfeo import activate
from onboard.planner.hpipm import StructuredQp
from onboard.planner.problem import FREE_STAGES, NS, SLOT_FIELDS, PlannerProblem

NV = NU + NS  # controls of a QP stage: input step and next stage's slacks
RELAXED_NOTE = ", state bounds relaxed"  # in a solve's message when the last QP attempt dropped them
QP_BLOCKS = ("A", "B", "b", "Q", "S", "R", "q", "r", "C", "D", "lg", "ug", "lbx", "ubx", "lbu", "ubu")
SCREEN_ROUNDS = 2  # row screening: re-solves adding the rows a step broke, then one with every row


class RtiMethod:
    """Gauss-Newton SQP/RTI with casadi's HPIPM conic interface."""

    name = "rti"
    lin: ca.Function
    qp: ca.Function

    def __init__(self, problem: PlannerProblem, progress: bool = True) -> None:
        self.problem = pr = problem
        N, K = pr.N, pr.K
        self.cfg = pr.config.solver
        self.direct = self.cfg.qp_backend == "hpipm"
        self._stage, self._term = self._stage_functions()
        if self.direct:
            self._build_block_function(N)
            self._build_direct_qp(progress)
        else:
            self._build_qp_functions(N)
        self.assess_fn = assess_function(pr)  # the planner's fused plan assessment (onboard.planner.assess)
        if self.cfg.compile:  # the whole linearisation (stage functions, map, assembly) and the assessments
            self.lin, assess, self.assess_fn = compile_functions([self.lin, pr.assess, self.assess_fn],
                                                                 tag=f"rti{'b' if self.direct else ''}_N{N}_K{K}",
                                                                 progress=progress)
            pr.assess = assess  # type: ignore[misc]  # same function, compiled
        self._lin_np = NumpyCall(self.lin) if self.direct else None
        if self._lin_np is not None:  # the blocks as fixed views of lin's own output buffer (no copy per call)
            v = self._lin_np.raw(*[np.zeros(self.lin.size_in(i)) for i in range(self.lin.n_in())])[0]
            self._bl = {k: v[s] for k, s in self._blocks.items()}
            self._bl_relaxed = {**self._bl, "lbx": np.full_like(self._bl["lbx"], -self.cfg.qp_inf),
                                "ubx": np.full_like(self._bl["ubx"], self.cfg.qp_inf)}
            self._ptrs = {relaxed: StructuredQp.pointers(*[b[k] for k in QP_BLOCKS])
                          for relaxed, b in ((False, self._bl), (True, self._bl_relaxed))}
        nz_stage = NX + NV
        # index maps from the QP primal vector into X (16, N+1), U (3, N), S (3, N+1)
        self.n_y = NV + (N - 1) * nz_stage + NX
        offs = np.array([0] + [NV + (k - 1) * nz_stage for k in range(1, N + 1)])
        self._ix = np.stack([offs[k] + np.arange(NX) for k in range(1, N + 1)], axis=1)   # (16, N)
        uoff = np.array([0] + [offs[k] + NX for k in range(1, N)])
        self._iu = uoff[None, :] + np.arange(NU)[:, None]                                   # (3, N)
        self._is = uoff[None, :] + NU + np.arange(NS)[:, None]                              # (3, N)

    # --- symbolic linearisation ------------------------------------------------------------------
    def _stage_functions(self) -> tuple[ca.Function, ca.Function]:
        pr = self.problem
        x, u, xn = ca.SX.sym("x", NX), ca.SX.sym("u", NU), ca.SX.sym("xn", NX)
        p, pn, pv = ca.SX.sym("p", pr.np), ca.SX.sym("pn", pr.np), ca.SX.sym("pv", N_PARAMS)
        s = ca.SX.sym("s", NS)
        reg = self.cfg.regularisation
        r = pr.stage_residual(x, u, p, pv)
        Jr = ca.jacobian(r, ca.vertcat(x, u))
        F = pr.dynamics(x, u, p, pv)
        A, B = ca.jacobian(F, x), ca.jacobian(F, u)
        y = ca.SX.sym("y", NX)  # next state, to differentiate g in it
        g_y = pr.path_constraints(y, s, pn, pv)
        Gx_y, Gs = ca.jacobian(g_y, y), ca.jacobian(g_y, s)
        g_bar = ca.substitute(g_y, ca.vertcat(y, s), ca.vertcat(F, ca.SX.zeros(NS)))
        Gx = ca.substitute(Gx_y, ca.vertcat(y, s), ca.vertcat(F, ca.SX.zeros(NS)))
        Gs = ca.substitute(Gs, s, ca.SX.zeros(NS))
        Hxu = 2 * ca.mtimes(Jr.T, Jr) + reg * ca.SX.eye(NX + NU)
        H = ca.diagcat(Hxu, reg * ca.SX.eye(NS))
        q = ca.vertcat(2 * ca.mtimes(Jr.T, r), pr.slack_price(p))
        dyn_rows = ca.horzcat(A, B, ca.SX(NX, NS))
        g_rows = ca.horzcat(ca.mtimes(Gx, A), ca.mtimes(Gx, B), Gs)
        stage = ca.Function(
            "mavp_rti_stage", [x, u, xn, p, pn, pv],
            [H, q, dyn_rows, F - xn, g_rows, g_bar, ca.sumsqr(r)],
            ["x", "u", "xn", "p", "pn", "pv"], ["H", "q", "M_dyn", "b", "M_g", "g", "c"])
        rt = pr.terminal_residual(x, p, pv)
        Jt = ca.jacobian(rt, x)
        term = ca.Function("mavp_rti_term", [x, p, pv],
                           [2 * ca.mtimes(Jt.T, Jt) + reg * ca.SX.eye(NX), 2 * ca.mtimes(Jt.T, rt),
                            ca.sumsqr(rt)], ["x", "p", "pv"], ["H", "q", "c"])
        return stage, term

    def _build_qp_functions(self, N: int) -> None:
        pr = self.problem
        ng = pr.ng
        Xb, Ub = ca.MX.sym("X", NX, N + 1), ca.MX.sym("U", NU, N)
        P, pv = ca.MX.sym("P", pr.np, N + 1), ca.MX.sym("pv", N_PARAMS)
        out = self._stage.map(N)(Xb[:, :N], Ub, Xb[:, 1:], P[:, :N], P[:, 1:], pv)
        H_all, q_all, Md_all, b_all, Mg_all, g_all, c_all = out
        Ht, qt, ct = self._term(Xb[:, N], P[:, N], pv)
        nzs = NX + NV
        Hs = ca.horzsplit(H_all, nzs)
        Mds = ca.horzsplit(Md_all, nzs)
        Mgs = ca.horzsplit(Mg_all, nzs)
        qs = ca.vertsplit(ca.vec(q_all), nzs)
        H_blocks = [Hs[0][NX:, NX:], *Hs[1:], Ht]
        H = ca.diagcat(*H_blocks)
        q = ca.vertcat(qs[0][NX:], *qs[1:], qt)
        row_blocks = [ca.vertcat(Mds[0][:, NX:], Mgs[0][:, NX:])]
        row_blocks += [ca.vertcat(Mds[k], Mgs[k]) for k in range(1, N)]
        A = ca.diagcat(*row_blocks)
        A = ca.horzcat(A, ca.MX(A.size1(), NX))
        # -I on dx_{k+1} in stage k's dynamics rows
        E = ca.DM(A.size1(), A.size2())
        col = NV
        for k in range(N):
            r0 = k * (NX + ng)
            E[r0:r0 + NX, col:col + NX] = -ca.DM.eye(NX)
            col += NX + NV
        A = A + E
        self._E_sparsity = E.sparsity()
        lbg = ca.DM(np.where(np.isfinite(pr.g_lb), pr.g_lb, -self.cfg.qp_inf))
        ubg = ca.DM(np.where(np.isfinite(pr.g_ub), pr.g_ub, self.cfg.qp_inf))
        bounds_lo, bounds_hi = [], []
        for k in range(N):
            bounds_lo += [-b_all[:, k], lbg - g_all[:, k]]
            bounds_hi += [-b_all[:, k], ubg - g_all[:, k]]
        lba, uba = ca.vertcat(*bounds_lo), ca.vertcat(*bounds_hi)
        inf = self.cfg.qp_inf
        xl = ca.DM(np.maximum(pr.x_lb, -inf))
        xu = ca.DM(np.minimum(pr.x_ub, inf))
        ul, uu = ca.DM(pr.u_lb), ca.DM(pr.u_ub)
        lo = [ul - Ub[:, 0], ca.DM.zeros(NS)]
        hi = [uu - Ub[:, 0], ca.DM.ones(NS) * inf]
        free = ca.DM.ones(NX) * inf
        for k in range(1, N):
            # state bounds (eq 35) catch a diverging plan; they start after FREE_STAGES so that a measured
            # state beyond them (a large swing after a violent dodge) cannot make the QP infeasible
            k_lo, k_hi = (-free, free) if k <= FREE_STAGES else (xl, xu)
            lo += [k_lo - Xb[:, k], ul - Ub[:, k], ca.DM.zeros(NS)]
            hi += [k_hi - Xb[:, k], uu - Ub[:, k], ca.DM.ones(NS) * inf]
        lo.append(xl - Xb[:, N])
        hi.append(xu - Xb[:, N])
        lbx, ubx = ca.vertcat(*lo), ca.vertcat(*hi)
        cost = ca.sum2(c_all) + ct
        self.lin = ca.Function("mavp_rti_lin", [Xb, Ub, P, pv], [H, q, A, lba, uba, lbx, ubx, cost],
                               ["X", "U", "P", "pv"], ["H", "q", "A", "lba", "uba", "lbx", "ubx", "cost"])
        nx = [0] + [NX] * N
        nu = [NV] * N + [0]
        ngs = [ng] * N + [0]
        self._qp_struct = {"h": H.sparsity(), "a": A.sparsity()}
        self._qp_dims = {"N": N, "nx": nx, "nu": nu, "ng": ngs, "inf": inf, "error_on_fail": False}
        self.qp = self._qp_solver(self.cfg.qp_mode)
        self.qp_retry = None if self.cfg.qp_retry_mode == "none" else self._qp_solver(self.cfg.qp_retry_mode)

    # --- direct HPIPM: the linearisation as per-stage dense blocks -----------------------------------
    def _build_block_function(self, N: int) -> None:
        """lin(X, U, P, pv) -> one flat vector holding, stage after stage (column-major blocks), HPIPM's
        A, B, b, Q, S, R, q, r, C, D, lg, ug, lbx, ubx, lbu, ubu of :mod:`onboard.planner.hpipm`, and the
        cost; ``self._blocks`` maps each name to its slice and per-stage shape."""
        pr, inf = self.problem, self.cfg.qp_inf
        Xb, Ub = ca.MX.sym("X", NX, N + 1), ca.MX.sym("U", NU, N)
        P, pv = ca.MX.sym("P", pr.np, N + 1), ca.MX.sym("pv", N_PARAMS)
        H, q, Md, b, Mg, g, c = self._stage.map(N)(Xb[:, :N], Ub, Xb[:, 1:], P[:, :N], P[:, 1:], pv)
        Ht, qt, ct = self._term(Xb[:, N], P[:, N], pv)
        nz = NX + NV

        def cols(M: ca.MX, lo: int, hi: int) -> ca.MX:  # columns lo:hi of every stage's block
            return ca.horzcat(*[M[:, k * nz + lo:k * nz + hi] for k in range(N)])

        self.idxbx = np.nonzero(np.isfinite(pr.x_ub) | np.isfinite(pr.x_lb))[0].astype(np.int32)
        ix = [int(i) for i in self.idxbx]
        lbg = ca.DM(np.where(np.isfinite(pr.g_lb), pr.g_lb, -inf))
        ubg = ca.DM(np.where(np.isfinite(pr.g_ub), pr.g_ub, inf))
        parts = {
            "A": cols(Md, 0, NX), "B": cols(Md, NX, nz), "b": b,
            "Q": ca.horzcat(ca.horzcat(*[H[:NX, k * nz:k * nz + NX] for k in range(N)]), Ht),
            "S": ca.horzcat(*[H[NX:, k * nz:k * nz + NX] for k in range(N)]),
            "R": ca.horzcat(*[H[NX:, k * nz + NX:(k + 1) * nz] for k in range(N)]),
            "q": ca.horzcat(q[:NX, :], qt), "r": q[NX:, :],
            "C": cols(Mg, 0, NX), "D": cols(Mg, NX, nz),
            "lg": ca.repmat(lbg, 1, N) - g, "ug": ca.repmat(ubg, 1, N) - g,
            "lbx": ca.horzcat(ca.repmat(ca.DM.ones(len(ix)) * -inf, 1, FREE_STAGES + 1),
                              ca.repmat(ca.DM(pr.x_lb[ix]), 1, N - FREE_STAGES)) - Xb[ix, :],
            "ubx": ca.horzcat(ca.repmat(ca.DM.ones(len(ix)) * inf, 1, FREE_STAGES + 1),
                              ca.repmat(ca.DM(pr.x_ub[ix]), 1, N - FREE_STAGES)) - Xb[ix, :],
            "lbu": ca.vertcat(ca.repmat(ca.DM(pr.u_lb), 1, N) - Ub, ca.DM.zeros(NS, N)),
            "ubu": ca.vertcat(ca.repmat(ca.DM(pr.u_ub), 1, N) - Ub, ca.DM.ones(NS, N) * inf),
            "cost": ca.sum2(c) + ct,
        }
        self._blocks: dict[str, slice] = {}
        off = 0
        for name, M in parts.items():
            self._blocks[name] = slice(off, off + M.numel())
            off += M.numel()
        flat = ca.densify(ca.vertcat(*[ca.vec(M) for M in parts.values()]))  # dense: a fixed layout
        self.lin = ca.Function("mavp_rti_linb", [Xb, Ub, P, pv], [flat], ["X", "U", "P", "pv"], ["blocks"])

    def _build_direct_qp(self, progress: bool) -> None:
        pr, K3 = self.problem, 3 * self.problem.K
        lg_mask, ug_mask = np.isfinite(pr.g_lb).astype(float), np.isfinite(pr.g_ub).astype(float)
        self._ws_rows = np.arange(K3, pr.ng, dtype=np.int32)
        self._slot_rows = np.arange(K3, dtype=np.int32).reshape(pr.K, 3)
        self._active_idx = np.array([pr.layout.slot(j) + SLOT_FIELDS - 1 for j in range(pr.K)])
        c = self.cfg
        screen = c.qp_row_screen is not None
        self.dqp: dict[str, StructuredQp] = {
            mode: StructuredQp(pr.N, NX, NV, pr.ng, self.idxbx, NS, lg_mask, ug_mask, mode, c.qp_mu0,
                               c.qp_max_iterations, c.qp_tolerance, progress,
                               itref_corr_max=-1 if mode != c.qp_mode or c.qp_refinement_steps is None
                               else c.qp_refinement_steps, prebuild=screen and mode == c.qp_mode,
                               blasfeo=c.blasfeo)
            for mode in dict.fromkeys([c.qp_mode, c.qp_retry_mode]) if mode != "none"}
        # row screening: +inf where a side is no constraint, so a row's margin is its kept sides' least
        self._lo_off = np.where(lg_mask > 0, 0.0, np.inf)
        self._hi_off = np.where(ug_mask > 0, 0.0, np.inf)
        self._rows_cache: dict[bytes, np.ndarray] = {}
        # the last solve's row screening: (rows screened in, rows in the QP that counted, rows of the present
        # obstacles and the workspace)
        self.last_qp_rows: tuple[int, int, int] = (0, 0, 0)

    def _solve_direct(self, X: np.ndarray, U: np.ndarray, P: np.ndarray,
                      ) -> tuple[np.ndarray | None, np.ndarray | None, int, str]:
        """Linearise, solve the structured QP with only the active slots' rows (and of those, with
        ``solver.qp_row_screen``, only the rows near their bounds, checked afterwards), return HPIPM's
        (du|s (N, NV), dx (N+1, NX)) or None on failure."""
        assert self._lin_np is not None
        self._lin_np.raw(X, U, P, self.problem.pv)  # fills the buffer self._bl views
        bl = self._bl
        active = P[self._active_idx, 0] > 0.5
        key = active.tobytes()
        rows = self._rows_cache.get(key)
        if rows is None:
            rows = np.concatenate([self._slot_rows[active].ravel(), self._ws_rows]).astype(np.int32)
            self._rows_cache[key] = rows
        keep, drop = rows, rows[:0]
        thr = self.cfg.qp_row_screen
        if thr is not None and rows.size:
            N, ng = self.problem.N, self.problem.ng
            margin = np.minimum(self._lo_off - bl["lg"].reshape(N, ng), self._hi_off + bl["ug"].reshape(N, ng))
            near = ~(margin.min(axis=0)[rows] > thr)  # NaN: kept (the QP then fails, as without screening)
            keep, drop = rows[near], rows[~near]
        status, msg = -1, "no QP mode"
        tol = self.cfg.qp_tolerance
        for mode, relaxed in self._attempts():
            b = self._bl_relaxed if relaxed else bl
            qp = self.dqp[mode]
            k_rows, d_rows, rounds = keep, drop, 0
            while True:
                u, x, status, iters, _res = qp.solve_ptrs(self._ptrs[relaxed], k_rows)
                if status != 0 or d_rows.size == 0:
                    break
                bad = qp.violated(b["C"], b["D"], b["lg"], b["ug"], d_rows, tol)
                if bad.size == 0:
                    break  # the left-out rows hold: this is the full QP's solution too
                rounds += 1
                if rounds >= SCREEN_ROUNDS:
                    k_rows, d_rows = rows, rows[:0]
                else:
                    k_rows, d_rows = np.union1d(k_rows, bad).astype(np.int32), np.setdiff1d(d_rows, bad)
            self.last_qp_rows = (int(keep.size), int(k_rows.size), int(rows.size))
            if status == 0 and np.isfinite(u).all() and np.isfinite(x[1:]).all():
                return u, x, 0, f"hpipm {mode} ok ({iters} QP iterations){RELAXED_NOTE if relaxed else ''}"
            msg = f"hpipm status {status}"
        return None, None, status if status != 0 else -1, msg

    def _attempts(self) -> list[tuple[str, bool]]:
        """QP attempts in order, (HPIPM mode, state bounds relaxed): the configured mode, the retry mode, and
        with ``solver.relax_state_bounds`` a last one without the state bounds (eq 35). Every other row is soft
        (slacks) and the inputs' box holds du = 0, so that last QP is always feasible: the bounds, meant to
        catch a diverging plan, cannot leave the vehicle without a plan when the measured state is near them
        (a 50 deg swing at 4 rad/s cannot be stopped before 60 deg with 15 deg of tilt)."""
        modes: list[str] = [self.cfg.qp_mode]
        if self.cfg.qp_retry_mode != "none":
            modes.append(self.cfg.qp_retry_mode)
        out: list[tuple[str, bool]] = [(m, False) for m in modes]
        if self.cfg.relax_state_bounds:
            out.append((modes[-1], True))
        return out

    def _qp_solver(self, mode: str) -> ca.Function:
        c, tol = self.cfg, self.cfg.qp_tolerance
        activate(c.blasfeo)
        hp = {"mode": mode, "iter_max": c.qp_max_iterations, "mu0": c.qp_mu0, "warm_start": 0,
              "res_g_max": tol, "res_b_max": tol, "res_d_max": tol, "res_m_max": tol}
        return ca.conic(f"mavp_rti_qp_{mode}", "hpipm", self._qp_struct, {**self._qp_dims, "hpipm": hp})

    def _solve_qp(self, args: dict) -> tuple[np.ndarray, int, str]:
        """Solve one QP; retry in the retry mode when the first attempt fails, then without the state bounds
        (:meth:`_attempts`)."""
        solvers: dict[str, ca.Function | None] = {self.cfg.qp_mode: self.qp, self.cfg.qp_retry_mode: self.qp_retry}
        for mode, relaxed in self._attempts():
            solver = solvers[mode]
            assert solver is not None
            if relaxed:
                inf, lbx, ubx = self.cfg.qp_inf, np.array(args["lbx"], float).ravel(), \
                    np.array(args["ubx"], float).ravel()
                lbx[self._ix], ubx[self._ix] = -inf, inf
                args = {**args, "lbx": lbx, "ubx": ubx}
            sol = solver(**args)
            st = solver.stats()
            status = int(st.get("return_status", -1))
            y = np.asarray(sol["x"], float).ravel()
            if status == 0 and np.all(np.isfinite(y)):
                return y, status, (f"hpipm {solver.name()[12:]} ok ({st.get('iter_count', '?')} QP iterations)"
                                   f"{RELAXED_NOTE if relaxed else ''}")
        return y, status, f"hpipm status {status}"

    # --- solve -----------------------------------------------------------------------------------
    def _unpack(self, y: np.ndarray, X: np.ndarray, U: np.ndarray) -> tuple[np.ndarray, np.ndarray,
                                                                           np.ndarray, float]:
        dX = y[self._ix]
        dU = y[self._iu]
        Xn = X.copy()
        Xn[:, 1:] += dX
        Un = U + dU
        S = np.zeros((NS, X.shape[1]))
        S[:, 1:] = np.maximum(y[self._is], 0.0)
        step = float(max(np.max(np.abs(dX)), np.max(np.abs(dU))))
        return Xn, Un, S, step

    @staticmethod
    def _unpack_direct(du: np.ndarray, dx: np.ndarray, X: np.ndarray, U: np.ndarray,
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
        """As :meth:`_unpack`, from HPIPM's stage-major (du|s (N, NV), dx (N+1, NX); dx_0 unused)."""
        dX, dU = dx[1:].T, du[:, :NU].T
        Xn = X.copy()
        Xn[:, 1:] += dX
        Un = U + dU
        S = np.zeros((NS, X.shape[1]))
        np.maximum(du[:, NU:].T, 0.0, out=S[:, 1:])
        step = float(max(np.abs(dX).max(), np.abs(dU).max()))
        return Xn, Un, S, step

    def solve(self, x0: np.ndarray, P: np.ndarray, guess: Iterate, t_budget_s: float | None) -> RawOutcome:
        pv = self.problem.pv
        X = guess.X.copy()
        X[:, 0] = x0
        U = np.clip(guess.U, self.problem.u_lb[:, None], self.problem.u_ub[:, None])
        S = guess.S.copy()
        t_start = time.perf_counter()
        it, converged, out_of_time, ok, msg = 0, False, False, False, ""
        last_t = 0.0
        for it in range(1, self.cfg.max_iterations + 1):
            t_it = time.perf_counter()
            if self.direct:
                du, dx, status, qmsg = self._solve_direct(X, U, P)
            else:
                H, q, A, lba, uba, lbx, ubx, _c = self.lin(X, U, P, pv)
                y, status, qmsg = self._solve_qp({"h": H, "g": q, "a": A, "lba": lba, "uba": uba, "lbx": lbx,
                                                  "ubx": ubx})
            if status != 0:
                msg = f"{qmsg} at SQP iteration {it}"
                ok = it > 1 and ok  # an earlier iterate stays usable
                it -= 1
                break
            if self.direct:
                assert du is not None and dx is not None
                X, U, S, step = self._unpack_direct(du, dx, X, U)
            else:
                X, U, S, step = self._unpack(y, X, U)
            ok = True
            msg = qmsg
            if step < self.cfg.tolerance:
                converged = True
                break
            now = time.perf_counter()
            last_t = now - t_it
            if t_budget_s is not None and (now - t_start) + last_t > t_budget_s:
                out_of_time = it < self.cfg.max_iterations
                break
        return RawOutcome(iterate=Iterate(X=X, U=U, S=S), ok=ok, converged=converged,
                          out_of_time=out_of_time, iterations=it, message=msg)
