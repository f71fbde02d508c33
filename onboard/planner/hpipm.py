"""HPIPM called directly (ctypes on a small C shim): the structured QP of :mod:`onboard.planner.rti`.

casadi's ``conic('hpipm')`` interface (3.8.2) allocates and builds HPIPM's dimension, QP, solution and IPM
workspace on every call (~0.25 ms here), boxes *every* variable (16 state bounds per stage, most of them
±"inf", plus the slacks' upper bounds) and keeps both sides of every one-sided row, each a barrier term of
the interior point method. This shim, compiled once with gcc against the HPIPM and BLASFEO that ship in
the casadi wheel (headers in ``casadi/include``), keeps one workspace per row count and uses HPIPM's own
features instead:

* box constraints only on the states that have finite bounds (``idxbx``), on du and on s >= 0;
* one-sided rows (collision rows, eq 37; each workspace row, eq 38-39) and the slacks' upper bounds are
  *masked* (``*_mask`` = 0), so they add no complementarity pair;
* rows of empty obstacle slots are *dropped*: ``solve`` takes the list of rows to keep and uses the
  workspace built for that row count, so the QP (and its Riccati recursion) grows with the obstacles
  actually present, not with the slots compiled; :meth:`StructuredQp.violated` checks a solution against
  rows left out (row screening, :mod:`onboard.planner.rti`);
* the per-call functions take raw data pointers, computed once by a caller whose arrays stay put
  (:meth:`StructuredQp.pointers`, :meth:`StructuredQp.solve_ptrs`).

The QP per stage k is HPIPM's::

    min  sum_k 1/2 [u;x]^T [R S; S^T Q] [u;x] + r^T u + q^T x
    s.t. x_{k+1} = A_k x_k + B_k u_k + b_k,  lbx <= x_k[idxbx] <= ubx,  lbu <= u_k <= ubu,
         lg <= C_k x_k + D_k u_k <= ug   (rows chosen by ``rows``, sides by the masks)

Partial condensing (HPIPM's ``part_cond``, also in the wheel) is not used: with n_x = 16 > n_u = 6 and up to
36 rows per stage, blocks of 2-3 stages (n_u 12-18) make each block's Riccati and row products larger; a flop
count (per stage ~(n_x + n_u)^3 + (n_x + n_u)^2 n_g) puts the sparse recursion ahead (an estimate, not
measured). Measured on 27 QPs from closed-loop 8-person runs (CPU time, this 2-core machine): mode speed
~0.20 ms and mode balance ~0.25 ms per IPM iteration; balance with mu0 = 1e3 took 9.9 iterations on average
and at most 18 (speed: 12.2, up to 61), so balance is the default for its tail.
"""

from __future__ import annotations

import ctypes
import os
from collections.abc import Sequence
from pathlib import Path

import casadi as ca
import numpy as np

from onboard.codegen import CompileError, build_shared
from onboard.planner.blasfeo import BlasfeoChoice, activate

MODES = {"speed_abs": 0, "speed": 1, "balance": 2, "robust": 3}

C_SOURCE = r"""
#include <stdlib.h>
#include <string.h>
#include "hpipm_d_ocp_qp_dim.h"
#include "hpipm_d_ocp_qp.h"
#include "hpipm_d_ocp_qp_sol.h"
#include "hpipm_d_ocp_qp_ipm.h"

typedef struct {
    int N, nxm, num, ngm, nbxm, ng;
    int *nx, *nu, *nbx, *nbu, *ngs, *ns;
    struct d_ocp_qp_dim dim;
    struct d_ocp_qp qp;
    struct d_ocp_qp_sol sol;
    struct d_ocp_qp_ipm_arg arg;
    struct d_ocp_qp_ipm_ws ws;
    void *mem[5];
    double *Cs, *Ds, *lgs, *ugs, *lgm, *ugm, *ones, *ubum;
} mavp_qp;

/* N stages; stage 0 has no state; stage N no input and no rows. nxm states, num inputs, ng rows kept
   per stage 0..N-1, nbxm bounded states idxbx; inputs all bounded, the last nsl of them (slacks) only
   from below. */
mavp_qp *mavp_qp_new(int N, int nxm, int num, int ngm, int ng, int nbxm, const int *idxbx, int nsl,
                     int mode, double mu0, int iter_max, double tol, int itref_corr_max) {
    mavp_qp *h = calloc(1, sizeof(mavp_qp));
    int k;
    h->N = N; h->nxm = nxm; h->num = num; h->ngm = ngm; h->nbxm = nbxm; h->ng = ng;
    h->nx = calloc(N + 1, sizeof(int)); h->nu = calloc(N + 1, sizeof(int));
    h->nbx = calloc(N + 1, sizeof(int)); h->nbu = calloc(N + 1, sizeof(int));
    h->ngs = calloc(N + 1, sizeof(int)); h->ns = calloc(N + 1, sizeof(int));
    for (k = 0; k <= N; k++) {
        h->nx[k] = k == 0 ? 0 : nxm;
        h->nu[k] = k == N ? 0 : num;
        h->nbx[k] = k == 0 ? 0 : nbxm;
        h->nbu[k] = h->nu[k];
        h->ngs[k] = k == N ? 0 : ng;
    }
    h->mem[0] = calloc(1, d_ocp_qp_dim_memsize(N));
    d_ocp_qp_dim_create(N, &h->dim, h->mem[0]);
    d_ocp_qp_dim_set_all(h->nx, h->nu, h->nbx, h->nbu, h->ngs, h->ns, &h->dim);
    h->mem[1] = calloc(1, d_ocp_qp_memsize(&h->dim));
    d_ocp_qp_create(&h->dim, &h->qp, h->mem[1]);
    h->mem[2] = calloc(1, d_ocp_qp_sol_memsize(&h->dim));
    d_ocp_qp_sol_create(&h->dim, &h->sol, h->mem[2]);
    h->mem[3] = calloc(1, d_ocp_qp_ipm_arg_memsize(&h->dim));
    d_ocp_qp_ipm_arg_create(&h->dim, &h->arg, h->mem[3]);
    d_ocp_qp_ipm_arg_set_default((enum hpipm_mode) mode, &h->arg);
    d_ocp_qp_ipm_arg_set_mu0(&mu0, &h->arg);
    d_ocp_qp_ipm_arg_set_iter_max(&iter_max, &h->arg);
    d_ocp_qp_ipm_arg_set_tol_stat(&tol, &h->arg);
    d_ocp_qp_ipm_arg_set_tol_eq(&tol, &h->arg);
    d_ocp_qp_ipm_arg_set_tol_ineq(&tol, &h->arg);
    d_ocp_qp_ipm_arg_set_tol_comp(&tol, &h->arg);
    if (itref_corr_max >= 0) h->arg.itref_corr_max = itref_corr_max;  /* before the workspace is sized */
    h->mem[4] = calloc(1, d_ocp_qp_ipm_ws_memsize(&h->dim, &h->arg));
    d_ocp_qp_ipm_ws_create(&h->dim, &h->arg, &h->ws, h->mem[4]);
    h->Cs = calloc((size_t) (ng * nxm + 1), sizeof(double));
    h->Ds = calloc((size_t) (ng * num + 1), sizeof(double));
    h->lgs = calloc((size_t) ng + 1, sizeof(double)); h->ugs = calloc((size_t) ng + 1, sizeof(double));
    h->lgm = calloc((size_t) ng + 1, sizeof(double)); h->ugm = calloc((size_t) ng + 1, sizeof(double));
    h->ones = calloc((size_t) num + 1, sizeof(double)); h->ubum = calloc((size_t) num + 1, sizeof(double));
    for (k = 0; k < num; k++) { h->ones[k] = 1.0; h->ubum[k] = k < num - nsl ? 1.0 : 0.0; }
    int *idxbu = calloc((size_t) num + 1, sizeof(int));
    for (k = 0; k < num; k++) idxbu[k] = k;
    for (k = 0; k <= N; k++) {
        if (h->nbx[k]) d_ocp_qp_set_idxbx(k, (int *) idxbx, &h->qp);
        if (h->nbu[k]) d_ocp_qp_set_idxbu(k, idxbu, &h->qp);
    }
    free(idxbu);
    return h;
}

void mavp_qp_free(mavp_qp *h) {
    int i;
    if (!h) return;
    for (i = 0; i < 5; i++) free(h->mem[i]);
    free(h->nx); free(h->nu); free(h->nbx); free(h->nbu); free(h->ngs); free(h->ns);
    free(h->Cs); free(h->Ds); free(h->lgs); free(h->ugs); free(h->lgm); free(h->ugm);
    free(h->ones); free(h->ubum);
    free(h);
}

/* Data: per stage, column-major blocks at fixed strides (max sizes); rows: the ng row indices kept out
   of ngm; lg_mask/ug_mask (ngm): which sides of a row are constraints. Returns the HPIPM status. */
int mavp_qp_solve(mavp_qp *h, const double *A, const double *B, const double *b, const double *Q,
                  const double *S, const double *R, const double *q, const double *r, const double *C,
                  const double *D, const double *lg, const double *ug, const int *rows,
                  const double *lg_mask, const double *ug_mask, const double *lbx, const double *ubx,
                  const double *lbu, const double *ubu, double *u_out, double *x_out, int *iter,
                  double *res) {
    int N = h->N, nx = h->nxm, nu = h->num, ngm = h->ngm, ng = h->ng, k, i, j;
    for (i = 0; i < ng; i++) { h->lgm[i] = lg_mask[rows[i]]; h->ugm[i] = ug_mask[rows[i]]; }
    for (k = 0; k <= N; k++) {
        if (k < N) {
            d_ocp_qp_set_A(k, (double *) A + (size_t) k * nx * nx, &h->qp);
            d_ocp_qp_set_B(k, (double *) B + (size_t) k * nx * nu, &h->qp);
            d_ocp_qp_set_b(k, (double *) b + (size_t) k * nx, &h->qp);
            d_ocp_qp_set_S(k, (double *) S + (size_t) k * nu * nx, &h->qp);
            d_ocp_qp_set_R(k, (double *) R + (size_t) k * nu * nu, &h->qp);
            d_ocp_qp_set_r(k, (double *) r + (size_t) k * nu, &h->qp);
            d_ocp_qp_set_lbu(k, (double *) lbu + (size_t) k * nu, &h->qp);
            d_ocp_qp_set_ubu(k, (double *) ubu + (size_t) k * nu, &h->qp);
            d_ocp_qp_set_ubu_mask(k, h->ubum, &h->qp);
            if (ng) {
                const double *Ck = C + (size_t) k * ngm * nx, *Dk = D + (size_t) k * ngm * nu;
                for (j = 0; j < nx; j++) for (i = 0; i < ng; i++) h->Cs[i + j * ng] = Ck[rows[i] + j * ngm];
                for (j = 0; j < nu; j++) for (i = 0; i < ng; i++) h->Ds[i + j * ng] = Dk[rows[i] + j * ngm];
                for (i = 0; i < ng; i++) {
                    h->lgs[i] = lg[(size_t) k * ngm + rows[i]];
                    h->ugs[i] = ug[(size_t) k * ngm + rows[i]];
                }
                d_ocp_qp_set_C(k, h->Cs, &h->qp);
                d_ocp_qp_set_D(k, h->Ds, &h->qp);
                d_ocp_qp_set_lg(k, h->lgs, &h->qp);
                d_ocp_qp_set_ug(k, h->ugs, &h->qp);
                d_ocp_qp_set_lg_mask(k, h->lgm, &h->qp);
                d_ocp_qp_set_ug_mask(k, h->ugm, &h->qp);
            }
        }
        d_ocp_qp_set_Q(k, (double *) Q + (size_t) k * nx * nx, &h->qp);
        d_ocp_qp_set_q(k, (double *) q + (size_t) k * nx, &h->qp);
        if (h->nbx[k]) {
            d_ocp_qp_set_lbx(k, (double *) lbx + (size_t) k * h->nbxm, &h->qp);
            d_ocp_qp_set_ubx(k, (double *) ubx + (size_t) k * h->nbxm, &h->qp);
        }
    }
    d_ocp_qp_ipm_solve(&h->qp, &h->sol, &h->arg, &h->ws);
    int status;
    d_ocp_qp_ipm_get_status(&h->ws, &status);
    d_ocp_qp_ipm_get_iter(&h->ws, iter);
    d_ocp_qp_ipm_get_max_res_stat(&h->ws, res);
    d_ocp_qp_ipm_get_max_res_eq(&h->ws, res + 1);
    d_ocp_qp_ipm_get_max_res_ineq(&h->ws, res + 2);
    d_ocp_qp_ipm_get_max_res_comp(&h->ws, res + 3);
    for (k = 0; k < N; k++) d_ocp_qp_sol_get_u(k, &h->sol, u_out + (size_t) k * nu);
    for (k = 1; k <= N; k++) d_ocp_qp_sol_get_x(k, &h->sol, x_out + (size_t) k * nx);
    return status;
}

/* Row screening's check: of the n rows in check (of ngm per stage), flag (viol[i] = 1) those whose linearised
   value C_k x_k + D_k u_k leaves [lg, ug] (the sides the masks keep) by more than tol at some stage k < N
   (x_0 = 0: no state). Returns the number flagged. */
int mavp_rows_violated(int N, int nx, int nu, int ngm, const double *C, const double *D, const double *lg,
                       const double *ug, const double *lg_mask, const double *ug_mask, const int *check, int n,
                       const double *u_out, const double *x_out, double tol, int *viol) {
    int i, j, k, count = 0;
    for (i = 0; i < n; i++) {
        int row = check[i];
        viol[i] = 0;
        for (k = 0; k < N && !viol[i]; k++) {
            const double *Ck = C + (size_t) k * ngm * nx, *Dk = D + (size_t) k * ngm * nu;
            const double *xk = x_out + (size_t) k * nx, *uk = u_out + (size_t) k * nu;
            double v = 0.0;
            if (k > 0) for (j = 0; j < nx; j++) v += Ck[row + j * ngm] * xk[j];
            for (j = 0; j < nu; j++) v += Dk[row + j * ngm] * uk[j];
            if ((lg_mask[row] != 0.0 && v < lg[(size_t) k * ngm + row] - tol) ||
                (ug_mask[row] != 0.0 && v > ug[(size_t) k * ngm + row] + tol)) viol[i] = 1;
        }
        count += viol[i];
    }
    return count;
}
"""

_int = np.ctypeslib.ndpointer(dtype=np.int32, flags="C_CONTIGUOUS")


def _casadi_dir() -> Path:
    return Path(ca.__file__).resolve().parent


def load_library(progress: bool = True, blasfeo: BlasfeoChoice = "auto") -> ctypes.CDLL:
    """Build (once, cached) and load the shim, linked to the wheel's libhpipm and libblasfeo (or, per
    ``blasfeo``, a tuned BLASFEO preloaded in its place: :mod:`onboard.planner.blasfeo`)."""
    activate(blasfeo)
    cdir = _casadi_dir()
    if not (cdir / "libhpipm.so").exists() or not (cdir / "include" / "hpipm_d_ocp_qp.h").exists():
        raise CompileError(f"no HPIPM library or headers in {cdir}; use solver.qp_backend casadi")
    lib_path = build_shared(C_SOURCE, "hpipm_shim", extra_flags=(
        f"-I{cdir / 'include'}", f"-L{cdir}", f"-Wl,-rpath,{cdir}", "-lhpipm", "-lblasfeo"), progress=progress)
    lib = ctypes.CDLL(os.fspath(lib_path))
    ptr, c_int, c_dbl = ctypes.c_void_p, ctypes.c_int, ctypes.c_double
    lib.mavp_qp_new.restype = ctypes.c_void_p
    lib.mavp_qp_new.argtypes = [c_int] * 5 + [c_int, _int, c_int, c_int, c_dbl, c_int, c_dbl, c_int]
    lib.mavp_qp_free.restype = None
    lib.mavp_qp_free.argtypes = [ctypes.c_void_p]
    # the per-call functions take raw pointers (ndpointer's checks cost ~1 us per argument, 20 per call)
    lib.mavp_qp_solve.restype = c_int
    lib.mavp_qp_solve.argtypes = [ptr] * 24
    lib.mavp_rows_violated.restype = c_int
    lib.mavp_rows_violated.argtypes = [c_int] * 4 + [ptr] * 7 + [c_int, ptr, ptr, c_dbl, ptr]
    return lib


def _ptr(a: np.ndarray, dtype: type = np.float64) -> int:
    """The data pointer of a C-contiguous array of ``dtype`` (checked: C reads it at fixed strides)."""
    if a.dtype != dtype or not a.flags.c_contiguous:
        raise ValueError(f"HPIPM shim needs C-contiguous {np.dtype(dtype)} data, got {a.dtype} {a.shape}")
    return int(a.__array_interface__["data"][0])


class StructuredQp:
    """HPIPM workspaces for one QP shape (N, n_x, n_u, up to ``ng_max`` rows), one per kept-row count.

    ``solve`` takes the stage data as arrays with a leading stage axis (matrices column-major per stage,
    i.e. ``M[k].ravel('F')``) and returns (u (N, n_u), x (N+1, n_x), status, iterations, residuals); u and x
    are the object's own buffers, overwritten by the next solve. ``itref_corr_max`` overrides the mode's
    iterative-refinement steps of the corrector (-1: the mode's; balance has 2, each a further backward-forward
    pass per IPM iteration). ``prebuild``: make the workspaces for 0..ng_max rows now, so that no solve pays
    for an allocation (row screening uses many row counts)."""

    def __init__(self, N: int, nx: int, nu: int, ng_max: int, idxbx: Sequence[int] | np.ndarray, n_slack: int,
                 lg_mask: np.ndarray, ug_mask: np.ndarray, mode: str, mu0: float, iter_max: int,
                 tol: float, progress: bool = True, itref_corr_max: int = -1, prebuild: bool = False,
                 blasfeo: BlasfeoChoice = "auto") -> None:
        self._lib = load_library(progress, blasfeo)
        self.N, self.nx, self.nu, self.ng_max = N, nx, nu, ng_max
        self.idxbx = np.ascontiguousarray(idxbx, np.int32)
        self.n_slack = n_slack
        self.lg_mask = np.ascontiguousarray(lg_mask, float)
        self.ug_mask = np.ascontiguousarray(ug_mask, float)
        self._opts = (MODES[mode], float(mu0), int(iter_max), float(tol), int(itref_corr_max))
        self._handles: dict[int, int] = {}
        self._u = np.zeros((N, nu))
        self._x = np.zeros((N + 1, nx))
        self._res = np.zeros(4)
        self._iter = ctypes.c_int(0)
        self._viol = np.zeros(max(ng_max, 1), np.int32)
        self._fixed = (_ptr(self.lg_mask), _ptr(self.ug_mask))
        self._outs = (_ptr(self._u), _ptr(self._x), ctypes.addressof(self._iter), _ptr(self._res))
        if prebuild:
            for ng in range(ng_max + 1):
                self._handle(ng)

    def _handle(self, ng: int) -> int:
        h = self._handles.get(ng)
        if h is None:
            mode, mu0, it, tol, itref = self._opts
            h = self._lib.mavp_qp_new(self.N, self.nx, self.nu, self.ng_max, ng, self.idxbx.size, self.idxbx,
                                      self.n_slack, mode, mu0, it, tol, itref)
            if not h:
                raise MemoryError("HPIPM workspace allocation failed")
            self._handles[ng] = h
        return h

    def solve(self, A: np.ndarray, B: np.ndarray, b: np.ndarray, Q: np.ndarray, S: np.ndarray, R: np.ndarray,
              q: np.ndarray, r: np.ndarray, C: np.ndarray, D: np.ndarray, lg: np.ndarray, ug: np.ndarray,
              rows: np.ndarray, lbx: np.ndarray, ubx: np.ndarray, lbu: np.ndarray, ubu: np.ndarray,
              ) -> tuple[np.ndarray, np.ndarray, int, int, np.ndarray]:
        return self.solve_ptrs(self.pointers(A, B, b, Q, S, R, q, r, C, D, lg, ug, lbx, ubx, lbu, ubu), rows)

    @staticmethod
    def pointers(*arrays: np.ndarray) -> tuple[int, ...]:
        """The data pointers of (A, B, b, Q, S, R, q, r, C, D, lg, ug, lbx, ubx, lbu, ubu) for
        :meth:`solve_ptrs`: a caller whose arrays stay put (views of one buffer) computes them once."""
        if len(arrays) != 16:
            raise ValueError(f"16 arrays expected, got {len(arrays)}")
        return tuple(_ptr(a) for a in arrays)

    def solve_ptrs(self, ptrs: tuple[int, ...], rows: np.ndarray) -> tuple[np.ndarray, np.ndarray, int, int,
                                                                          np.ndarray]:
        """:meth:`solve` on data given by :meth:`pointers` (the arrays must still be alive and unmoved)."""
        rows = np.ascontiguousarray(rows, np.int32)
        lmask, umask = self._fixed
        status = self._lib.mavp_qp_solve(self._handle(int(rows.size)), *ptrs[:12], _ptr(rows, np.int32), lmask,
                                         umask, *ptrs[12:], *self._outs)
        return self._u, self._x, int(status), int(self._iter.value), self._res

    def violated(self, C: np.ndarray, D: np.ndarray, lg: np.ndarray, ug: np.ndarray, check: np.ndarray,
                 tol: float) -> np.ndarray:
        """Of the rows ``check`` (left out of the last solve), those whose linearised value at the last
        solution leaves their bounds by more than ``tol`` at some stage."""
        check = np.ascontiguousarray(check, np.int32)
        if check.size == 0:
            return check
        n = self._lib.mavp_rows_violated(self.N, self.nx, self.nu, self.ng_max, _ptr(C), _ptr(D), _ptr(lg),
                                         _ptr(ug), *self._fixed, _ptr(check, np.int32), int(check.size),
                                         self._outs[0], self._outs[1], float(tol), _ptr(self._viol, np.int32))
        return check[self._viol[:check.size] != 0] if n else check[:0]

    def __del__(self) -> None:
        lib = getattr(self, "_lib", None)
        for h in getattr(self, "_handles", {}).values():
            if lib is not None:
                lib.mavp_qp_free(h)
