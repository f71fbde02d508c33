"""The unscented KF on the mechanical state (report Section 11-1-2, eq 11-2; article IV-D).

State s = [q, q_dot] (10), or [x_z, q, q_dot] (12) when ``vertical_channel == "ukf"``: the climb
states then join the UKF because their only measurement is the vertical motion of q itself. With
``ukf.disturbance.enabled`` the external force on the quadrotor f_q = [fx, fy, fz] (ENU, N) is appended
at the end (13 or 15 states): a random walk (f_q' = noise), fed into the model as w = [f_q, 0, 0, 0], so
a persistent force (wind, a mis-trimmed thrust) is estimated instead of biasing q_dot (offset-free
estimation). Its mean is clipped to +-``max_abs_n`` per axis after every update.

Process model: one explicit RK4 step of the one model's full derivative ``f`` (built by
:func:`onboard.model.integrators.step_function`) over dt, with the LKF's attitude states (and, in
predict mode, its climb states) as the *given* input-model part of the state and the command u held.
So the control force F_u (eq 3) fed into the mechanics is computed from the LKF's outputs (Fig. 6 /
Fig. 11-2) and evolves inside the step as the input model does; only s is returned. The thesis
discretised by explicit Euler (eq 6-11); RK4 is the simulator's rule and costs nothing extra here
because all 2n+1 sigma points go through one CasADi ``map`` call.

Measurement: h(s) = q (linear selection), or the position only when the payload was not seen.
filterpy's ``UnscentedKalmanFilter`` does the rest; this subclass only vectorises its per-sigma-point
loops (process propagation and cross covariance), which are the same sums.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import lru_cache
from typing import Any

import casadi as ca
import numpy as np
from filterpy.kalman import MerweScaledSigmaPoints, UnscentedKalmanFilter
from scipy.linalg import LinAlgError, cholesky

from onboard.codegen import CompileError, NumpyCall, compile_functions
from onboard.estimation.config import EstimatorConfig
from onboard.model.integrators import step_function
from onboard.model.layout import NU, NW, XQ
from onboard.model.params import N_PARAMS

N_FORCE = 3  # f_q = [fx, fy, fz], ENU [N]


@lru_cache(maxsize=8)
def process_function(vertical_in_ukf: bool, n_points: int, with_force: bool = False) -> ca.Function:
    """CasADi ``fx(S, xa, u, p, dt) -> S_next`` for ``n_points`` sigma points (columns of S).

    ``xa`` (6) is the input-model state x_c from the LKF; in "ukf" mode its climb part is replaced by
    each sigma point's own x_z. With ``with_force`` the last 3 states of s are the external force on the
    quadrotor, held over the step (random walk) and applied as w = [f_q, 0, 0, 0].
    """
    nb = 12 if vertical_in_ukf else 10
    ns = nb + (N_FORCE if with_force else 0)
    s, xa = ca.SX.sym("s", ns), ca.SX.sym("xa", 6)
    u, p, dt = ca.SX.sym("u", NU), ca.SX.sym("p", N_PARAMS), ca.SX.sym("dt")
    xc = ca.vertcat(xa[0:4], s[0:2]) if vertical_in_ukf else xa
    xq = s[nb - 10:nb]
    w = ca.vertcat(s[nb:ns], ca.DM.zeros(NW - N_FORCE)) if with_force else ca.DM.zeros(NW)
    x_next = step_function("rk4")(ca.vertcat(xc, xq), u, p, w, dt)
    parts = [x_next[4:6]] if vertical_in_ukf else []
    parts.append(x_next[XQ.start:XQ.stop])
    if with_force:
        parts.append(s[nb:ns])
    one = ca.Function("mavp_ukf_fx", [s, xa, u, p, dt], [ca.vertcat(*parts)])
    if n_points == 1:
        return one
    S = ca.SX.sym("S", ns, n_points)  # the shared inputs given once (the map repeats them)
    return ca.Function("mavp_ukf_fx_map", [S, xa, u, p, dt], [one.map(n_points, "serial")(S, xa, u, p, dt)])


@lru_cache(maxsize=8)
def _compiled(f: ca.Function) -> ca.Function:
    try:
        (g,) = compile_functions([f], tag=f"est_{f.name()}_{f.size2_in(0)}", progress=False)
    except CompileError:  # no gcc: casadi's virtual machine, the same function (~10x slower here)
        return f
    return g


def compiled_call(f: ca.Function) -> Callable[..., np.ndarray]:
    """``f`` built with gcc -O3 (cached on disk like the planner's, :mod:`onboard.codegen`), called on
    numpy arrays through its buffers; its one output as a fresh (rows, cols) array. In casadi's virtual machine
    the sigma-point propagation was about a third of a mocap update (``onboard.estimation.bench.time_updates``,
    the per-update time ``mavp bench estimator`` prints: median 1.5-2.4 ms before, 0.8-1.4 ms after, session 27)."""
    call = NumpyCall(_compiled(f))
    return lambda *args: call(*args)[0]


def robust_sqrt(P: np.ndarray) -> np.ndarray:
    """Upper Cholesky factor U (P = U^T U), the rows of which filterpy adds to the mean. When round-off
    has made P indefinite (tiny R against a large prior), fall back to the eigen-factor with negative
    eigenvalues clipped to zero, instead of failing mid-flight."""
    if not np.all(np.isfinite(P)):
        return np.full_like(P, np.nan)  # propagate the failure; the estimator re-initialises
    try:
        return np.asarray(cholesky(P, lower=False, check_finite=False))
    except LinAlgError:
        w, V = np.linalg.eigh(0.5 * (P + P.T))
        return np.sqrt(np.clip(w, 0.0, None))[:, None] * V.T


class VectorisedUKF(UnscentedKalmanFilter):
    """filterpy UKF whose ``fx`` receives all sigma points at once (rows) and returns them (rows)."""

    def __init__(self, dim_x: int, dim_z: int, dt: float, hx: Callable[..., Any],
                 fx_batch: Callable[..., np.ndarray], points: MerweScaledSigmaPoints) -> None:
        super().__init__(dim_x=dim_x, dim_z=dim_z, dt=dt, hx=hx, fx=None, points=points)
        self._fx_batch = fx_batch

    def compute_process_sigmas(self, dt: float, fx: Any = None, **fx_args: Any) -> None:
        sigmas = self.points_fn.sigma_points(self.x, self.P)
        self.sigmas_f = self._fx_batch(sigmas, dt, **fx_args)

    def cross_variance(self, x: np.ndarray, z: np.ndarray, sigmas_f: np.ndarray,
                       sigmas_h: np.ndarray) -> np.ndarray:
        # sum_i Wc_i (X_i - x)(Z_i - z)^T, as filterpy's loop
        return (self.Wc[:, None] * (sigmas_f - x)).T @ (sigmas_h - z)


class MechanicalUKF:
    """The UKF of the cascade, with its compiled, mapped process function."""

    def __init__(self, config: EstimatorConfig, p: np.ndarray) -> None:
        self.vertical_in_ukf = config.vertical_channel == "ukf"
        dist = config.ukf.disturbance
        self.with_force = dist.enabled
        n_mech = 12 if self.vertical_in_ukf else 10
        n = n_mech + (N_FORCE if self.with_force else 0)
        self.n = n
        self.off = 2 if self.vertical_in_ukf else 0  # index of q in s
        self.iforce = np.arange(n_mech, n)            # f_q (empty when disabled)
        self.max_abs_force = dist.max_abs_n
        self.p = np.asarray(p, float)
        points = MerweScaledSigmaPoints(n, alpha=config.ukf.alpha, beta=config.ukf.beta,
                                        kappa=config.ukf.kappa, sqrt_method=robust_sqrt)
        self._fmap = compiled_call(process_function(self.vertical_in_ukf, 2 * n + 1, self.with_force))
        self._f1 = compiled_call(process_function(self.vertical_in_ukf, 1, self.with_force))
        self.ukf = VectorisedUKF(dim_x=n, dim_z=5, dt=config.dt_ref_s, hx=self._h_q,
                                 fx_batch=self._fx_batch, points=points)
        q = list(config.ukf.q_config_diag) + list(config.ukf.q_rate_diag)
        p0 = list(config.ukf.p0_config_diag) + list(config.ukf.p0_rate_diag)
        if self.vertical_in_ukf:
            q = list(config.lkf.q_climb_diag) + q
            p0 = list(config.lkf.p0_diag[4:6]) + p0
        if self.with_force:
            q += list(dist.q_force_diag)
            p0 += list(dist.p0_force_diag)
        self.Q_ref = np.diag(np.asarray(q, float))
        self.P0 = np.diag(np.asarray(p0, float))
        self.R_q = np.diag(np.asarray(config.ukf.r_config_diag, float))
        self.dt_ref = config.dt_ref_s
        self.iq = np.arange(self.off, self.off + 5)
        self.ipos = self.iq[0:3]

    def _h_q(self, s: np.ndarray) -> np.ndarray:
        return s[self.off:self.off + 5]

    def _h_pos(self, s: np.ndarray) -> np.ndarray:
        return s[self.off:self.off + 3]

    def _fx_batch(self, sigmas: np.ndarray, dt: float, xa: np.ndarray, u: np.ndarray) -> np.ndarray:
        return self._fmap(sigmas.T, xa, u, self.p, dt).T

    def reset(self, s: np.ndarray, P: np.ndarray | None = None) -> None:
        self.ukf.x = np.asarray(s, float).copy()
        self.ukf.P = (self.P0 if P is None else np.asarray(P, float)).copy()
        # filterpy's update uses the sigma points drawn at the last predict; draw them for this prior
        self.ukf.sigmas_f = self.ukf.points_fn.sigma_points(self.ukf.x, self.ukf.P)

    @property
    def force(self) -> np.ndarray:
        """The external-force estimate f_q (3,), ENU [N]; zeros when the state does not carry it."""
        return self.ukf.x[self.iforce].copy() if self.with_force else np.zeros(N_FORCE)

    @property
    def force_var(self) -> np.ndarray:
        """Its variances (3,), N^2; zeros when not carried (the model then assumes f_q = 0 exactly)."""
        return np.diag(self.ukf.P)[self.iforce].copy() if self.with_force else np.zeros(N_FORCE)

    def _clip_force(self) -> None:
        if self.with_force:
            f = self.ukf.x[self.iforce]
            self.ukf.x[self.iforce] = np.clip(f, -self.max_abs_force, self.max_abs_force)

    @property
    def finite(self) -> bool:
        return bool(np.all(np.isfinite(self.ukf.x)) and np.all(np.isfinite(self.ukf.P)))

    def predict(self, dt: float, xa: np.ndarray, u: np.ndarray) -> None:
        self.ukf.Q = self.Q_ref * (dt / self.dt_ref)
        self.ukf.predict(dt=dt, xa=xa, u=u)

    def innovation(self, z: np.ndarray, position_only: bool,
                   R: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, float]:
        """(y, S, NIS) of a measurement against the prior; h is linear, so S = H P H^T + R exactly
        (filterpy redraws the sigma points from the prior, so its own S is the same matrix)."""
        idx = self.ipos if position_only else self.iq
        if R is None:
            R = self.R_q[:3, :3] if position_only else self.R_q
        y = np.asarray(z, float) - self.ukf.x[idx]
        S = self.ukf.P[np.ix_(idx, idx)] + R
        return y, S, float(y @ np.linalg.solve(S, y))

    def update(self, z: np.ndarray, position_only: bool, R: np.ndarray | None = None) -> None:
        if position_only:
            self.ukf.update(np.asarray(z, float), R=self.R_q[:3, :3] if R is None else R, hx=self._h_pos)
        else:
            self.ukf.update(np.asarray(z, float), R=self.R_q if R is None else R)
        self.ukf.P = 0.5 * (self.ukf.P + self.ukf.P.T)  # keep P symmetric against round-off
        self._clip_force()  # a diverging filter must not report (nor fly on) a huge force

    def propagate_mean(self, s: np.ndarray, dt: float, xa: np.ndarray, u: np.ndarray) -> np.ndarray:
        return self._f1(s, xa, u, self.p, dt).ravel()

    def save(self) -> tuple[Any, ...]:
        k = self.ukf
        return (k.x.copy(), k.P.copy(), k.sigmas_f.copy(), k.x_prior.copy(), k.P_prior.copy())

    def restore(self, saved: tuple[Any, ...]) -> None:
        k = self.ukf
        k.x, k.P, k.sigmas_f, k.x_prior, k.P_prior = (a.copy() for a in saved)
