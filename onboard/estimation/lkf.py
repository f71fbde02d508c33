"""The linear KF on the input-model states x_c (report Section 11-1-1, eq 11-1; article IV-D).

The input model is linear (article eq 2): x_c' = A x_c + B u, [pitch, roll] = C x_c. A, B and C are
not re-typed here: they are the Jacobians of the one model's CasADi functions ``f`` and ``outputs``
with respect to x_c and u (exact, the input part is linear). Discretised by zero-order hold for each
step dt (report eq 11-4, generalised to a variable dt):

    exp([[A, B], [0, 0]] dt) = [[F, G], [0, I]],   x_k = F x_{k-1} + G u,   Q_k = Q dt / dt_ref.

Measured: pitch and roll from the mocap attitude (Table 11-1). The climb channel x_z has no measurement;
it is carried here only when ``vertical_channel == "predict"`` (the thesis' prediction-only choice),
otherwise the UKF carries it.
"""

from __future__ import annotations

from functools import lru_cache

import casadi as ca
import numpy as np
from filterpy.kalman import KalmanFilter
from scipy.linalg import expm

from onboard.estimation.config import EstimatorConfig
from onboard.model.dynamics import casadi_functions
from onboard.model.layout import NU, NW, NX, XC
from onboard.model.params import VehicleParams


@lru_cache(maxsize=8)
def _input_model_jacobians(p_key: tuple[float, ...]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    fns = casadi_functions()
    x, u = ca.SX.sym("x", NX), ca.SX.sym("u", NU)
    p = ca.DM(list(p_key))
    xc_dot = fns["f"](x, u, p, ca.DM.zeros(NW))[XC.start:XC.stop]
    att = fns["outputs"](x, u, p)[0:2]
    jac = ca.Function("mavp_input_model_jac", [x, u], [ca.jacobian(xc_dot, x)[:, XC.start:XC.stop],
                                      ca.jacobian(xc_dot, u), ca.jacobian(att, x)[:, XC.start:XC.stop]])
    A, B, C = (np.asarray(m, float) for m in jac(np.zeros(NX), np.zeros(NU)))
    return A, B, C


def input_model_matrices(vehicle: VehicleParams) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A 6x6, B 6x3, C 2x6) of the input model, from the one model."""
    return _input_model_jacobians(tuple(float(v) for v in vehicle.to_vector()))


class InputModelKF:
    """filterpy ``KalmanFilter`` over the attitude states (and the climb states in predict mode)."""

    def __init__(self, config: EstimatorConfig, vehicle: VehicleParams) -> None:
        A, B, C = input_model_matrices(vehicle)
        self.carries_climb = config.vertical_channel == "predict"
        self.idx = np.arange(6) if self.carries_climb else np.arange(4)  # indices into x_c
        n = self.idx.size
        self.A, self.B, self.H = A[np.ix_(self.idx, self.idx)], B[self.idx], C[:, self.idx]
        q = list(config.lkf.q_attitude_diag) + list(config.lkf.q_climb_diag)
        self.Q_ref = np.diag(np.asarray(q, float)[self.idx])
        self.dt_ref = config.dt_ref_s
        self.kf = KalmanFilter(dim_x=n, dim_z=2, dim_u=NU)
        self.kf.H = self.H
        self.kf.R = np.diag(config.lkf.r_attitude_diag)
        self.P0 = np.diag(np.asarray(config.lkf.p0_diag, float)[self.idx])
        self.kf.P = self.P0.copy()
        self._zoh_cache: dict[float, tuple[np.ndarray, np.ndarray]] = {}

    def reset(self, xc: np.ndarray) -> None:
        self.kf.x = np.asarray(xc, float)[self.idx].reshape(-1, 1)
        self.kf.P = self.P0.copy()

    def _zoh(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        key = round(dt, 7)
        hit = self._zoh_cache.get(key)
        if hit is None:
            n = self.A.shape[0]
            M = np.zeros((n + NU, n + NU))
            M[:n, :n], M[:n, n:] = self.A, self.B
            E = expm(M * key)
            hit = (E[:n, :n], E[:n, n:])
            if len(self._zoh_cache) > 512:
                self._zoh_cache.clear()
            self._zoh_cache[key] = hit
        return hit

    def predict(self, dt: float, u: np.ndarray) -> None:
        F, G = self._zoh(dt)
        self.kf.predict(u=np.asarray(u, float).reshape(-1, 1), B=G, F=F, Q=self.Q_ref * (dt / self.dt_ref))

    def innovation(self, z: np.ndarray) -> tuple[np.ndarray, float]:
        """Innovation y and NIS = y^T S^-1 y of a measurement [pitch, roll] against the prior."""
        y = np.asarray(z, float) - (self.H @ self.kf.x).ravel()
        S = self.H @ self.kf.P @ self.H.T + self.kf.R
        return y, float(y @ np.linalg.solve(S, y))

    def update(self, z: np.ndarray) -> None:
        self.kf.update(np.asarray(z, float).reshape(-1, 1))

    @property
    def xc(self) -> np.ndarray:
        """The full x_c (6,), zeros for a climb channel not carried here."""
        out = np.zeros(6)
        out[self.idx] = self.kf.x.ravel()
        return out

    @property
    def var(self) -> np.ndarray:
        out = np.full(6, np.nan)
        out[self.idx] = np.diag(self.kf.P)
        return out

    @property
    def attitude(self) -> np.ndarray:
        """Filtered [pitch, roll] = C x_c (rad)."""
        return (self.H @ self.kf.x).ravel()

    def save(self) -> tuple[np.ndarray, np.ndarray]:
        return self.kf.x.copy(), self.kf.P.copy()

    def restore(self, saved: tuple[np.ndarray, np.ndarray]) -> None:
        self.kf.x, self.kf.P = saved[0].copy(), saved[1].copy()
