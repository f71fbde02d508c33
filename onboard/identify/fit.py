"""Output-error ("prediction error, focus on simulation") fit of a second-order input model with one zero.

The thesis (report Section 6-4-1, eq 6-12) identified each input channel, pitch, roll and climb rate, as a
continuous-time state-space model with MATLAB's System Identification Toolbox, by prediction-error
minimisation with *focus on simulation* and *zero initial state*: the parameters minimise the error of the
model's simulated output, driven by the logged input alone, against the measured output. For the chosen
second order with one zero (Table 7-3) that is the transfer function

    G(s) = (b1 s + b0) / (s^2 + a1 s + a0),          Hurwitz  <=>  a1 > 0 and a0 > 0,

and the fit solves   min_theta  sum_k (y_k - y_hat_k(theta))^2,  theta = (b1, b0, a1, a0),
y_hat the zero-initial-state response to the input held constant between samples (the setpoint is sent
once per control cycle and held: a zero-order hold). It is simulated exactly at the log's own, possibly
uneven, sample times: with the augmented matrix M = [[A, B], [0, 0]], exp(M h) = [[Phi, Gamma], [0, 1]]
gives x_{k+1} = Phi_k x_k + Gamma_k u_k over h = t_{k+1} - t_k.

The least-squares problem (:func:`scipy.optimize.least_squares`, trust-region reflective, a1, a0 bounded
positive) starts from a discrete ARX(2, 2) fit converted to continuous time (inverse ZOH via the matrix
logarithm) and from a few generic second-order guesses; the best local minimum wins.

Fit measure (Table 7-2): MATLAB's ``goodnessOfFit`` NRMSE, as a percentage,
``fit = 100 (1 - ||y - y_hat|| / ||y - mean(y)||)`` (100: perfect; 0: no better than the mean).

State-space realisation: the model consumers (:func:`onboard.model.dynamics.input_model`) use
x' = A x + B u, y = C x, and for the climb channel the vertical acceleration d/dt y = C A x + C B u.
Any minimal realisation with D = 0 has the same input-output map, and C B = b1 (the first Markov
parameter). :func:`balanced_realisation` returns the balanced one (equal, diagonal controllability and
observability Gramians): its states are scaled like the output (for a unit DC gain, O(y)), as the Bebop's
printed realisations are, so estimator noise settings keep their meaning; the signs of the states are
fixed by C_i >= 0, so the result is unique.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import linalg, optimize, signal


class IdentificationError(ValueError):
    """The data cannot identify a model (too short, constant input, NaN) or the fit failed."""


@dataclass(frozen=True)
class SecondOrderTF:
    """G(s) = (b1 s + b0) / (s^2 + a1 s + a0)."""

    b1: float
    b0: float
    a1: float
    a0: float

    @property
    def theta(self) -> np.ndarray:
        return np.array([self.b1, self.b0, self.a1, self.a0])

    @classmethod
    def from_theta(cls, theta: Sequence[float] | np.ndarray) -> SecondOrderTF:
        b1, b0, a1, a0 = (float(v) for v in theta)
        return cls(b1, b0, a1, a0)

    @classmethod
    def from_poles_zero(cls, poles: Sequence[complex], zero: float | None, dc_gain: float) -> SecondOrderTF:
        """The model with these two poles, one zero (None: no finite zero) and DC gain."""
        den = np.real(np.poly(np.asarray(poles, complex)))
        a1, a0 = float(den[1]), float(den[2])
        b0 = dc_gain * a0
        b1 = 0.0 if zero is None else -b0 / zero
        return cls(b1, b0, a1, a0)

    @classmethod
    def from_state_space(cls, A: np.ndarray, B: np.ndarray, C: np.ndarray) -> SecondOrderTF:
        num, den = signal.ss2tf(np.asarray(A, float), np.asarray(B, float).reshape(2, 1),
                                np.asarray(C, float).reshape(1, 2), np.zeros((1, 1)))
        num = np.atleast_2d(num)[0]
        return cls(float(num[-2]), float(num[-1]), float(den[1]), float(den[2]))

    def poles(self) -> np.ndarray:
        return np.roots([1.0, self.a1, self.a0])

    def zero(self) -> float:
        """The finite zero -b0/b1 (inf when b1 = 0)."""
        return -self.b0 / self.b1 if self.b1 != 0.0 else math.inf

    def dc_gain(self) -> float:
        return self.b0 / self.a0

    def stable(self) -> bool:
        return self.a1 > 0.0 and self.a0 > 0.0

    def damping_and_natural_hz(self) -> tuple[float, float]:
        wn = math.sqrt(self.a0)
        return self.a1 / (2.0 * wn), wn / (2.0 * math.pi)

    def observer_form(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """x1 = y:  A = [[-a1, 1], [-a0, 0]], B = [b1, b0], C = [1, 0]."""
        return (np.array([[-self.a1, 1.0], [-self.a0, 0.0]]), np.array([self.b1, self.b0]), np.array([1.0, 0.0]))


def _expm_small(Ms: np.ndarray) -> np.ndarray:
    """exp of a batch of small matrices (k, n, n): Taylor series of order 14 with scaling and squaring.

    With ||M / 2^s||_1 <= 1/2 the truncation error is below 0.5^15 / 15! ~ 2e-17 (relative), so this is
    as exact as scipy.linalg.expm, and much cheaper for 3x3 matrices (no LAPACK round trip per call).
    """
    norm = np.max(np.sum(np.abs(Ms), axis=-2), axis=-1)
    s = int(max(0, math.ceil(math.log2(max(float(norm.max()), 1e-300) / 0.5)))) if norm.size else 0
    X = Ms / (2.0 ** s)
    n = Ms.shape[-1]
    E = np.broadcast_to(np.eye(n), Ms.shape).copy()
    term = E.copy()
    for k in range(1, 15):
        term = term @ X / k
        E += term
    for _ in range(s):
        E = E @ E
    return E


def _zoh_maps(A: np.ndarray, B: np.ndarray, steps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Phi_k, Gamma_k for every step h_k (batched matrix exponential; equal steps computed once)."""
    n = A.shape[0]
    M = np.zeros((n + 1, n + 1))
    M[:n, :n], M[:n, n] = A, B
    uniq, inv = np.unique(np.round(steps, 9), return_inverse=True)
    E = _expm_small(uniq[:, None, None] * M[None, :, :])
    return E[inv, :n, :n], E[inv, :n, n]


def simulate(model: SecondOrderTF, t_s: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Zero-initial-state response y_hat(t_k) to u held constant on [t_k, t_{k+1}) (exact ZOH)."""
    t_s, u = np.asarray(t_s, float), np.asarray(u, float)
    A, B, C = model.observer_form()
    steps = np.diff(t_s)
    y = np.zeros_like(t_s)
    if steps.size == 0:
        return y
    if np.ptp(steps) <= 1e-9 * max(1.0, float(steps[0])):
        # even sampling: one discretisation, filtered in C (scipy.signal.dlsim is the same recursion)
        Phi, Gam = _zoh_maps(A, B, steps[:1])
        num, den = signal.ss2tf(Phi[0], Gam[0].reshape(2, 1), C.reshape(1, 2), np.zeros((1, 1)))
        return np.asarray(signal.lfilter(np.atleast_2d(num)[0], den, u), float)
    Phi, Gam = _zoh_maps(A, B, steps)
    x = np.zeros(2)
    for k in range(steps.size):
        x = Phi[k] @ x + Gam[k] * u[k]
        y[k + 1] = C @ x
    return y


def nrmse_fit_percent(y: np.ndarray, y_hat: np.ndarray) -> float:
    """MATLAB goodnessOfFit 'NRMSE' as a percentage: 100 (1 - ||y - y_hat|| / ||y - mean(y)||)."""
    y, y_hat = np.asarray(y, float), np.asarray(y_hat, float)
    den = float(np.linalg.norm(y - y.mean()))
    if den == 0.0:
        return -math.inf
    return 100.0 * (1.0 - float(np.linalg.norm(y - y_hat)) / den)


@dataclass(frozen=True)
class Segment:
    """One stretch of data: sample times, the input (command) and the measured output.

    The model is simulated from zero initial state at the first sample, but scored (fit, residuals) only
    from sample ``score_from`` on: the samples before are a warm-up, the logged hover before a run, over
    which the model's state converges to the one the logged commands left (its poles decay well within
    it), so no initial state needs estimating. A constant output offset (a hover trim: mocap or IMU
    alignment) is taken as the mean simulation error over the warm-up's second half and added to the
    simulated output; with no warm-up there is none.
    """

    t_s: np.ndarray
    u: np.ndarray
    y: np.ndarray
    label: str = ""
    score_from: int = 0

    def __post_init__(self) -> None:
        t, u, y = (np.asarray(v, float) for v in (self.t_s, self.u, self.y))
        if not (t.shape == u.shape == y.shape) or t.ndim != 1:
            raise IdentificationError(f"segment {self.label!r}: t, u, y must be equal-length 1-D arrays")
        if t.size - self.score_from < 8 or self.score_from < 0:
            raise IdentificationError(f"segment {self.label!r} has {t.size - self.score_from} scored samples; "
                                      "at least 8 are needed")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(u)) and np.all(np.isfinite(y))):
            raise IdentificationError(f"segment {self.label!r} holds NaN/inf")
        if np.any(np.diff(t) <= 0):
            raise IdentificationError(f"segment {self.label!r}: sample times must increase strictly")
        object.__setattr__(self, "t_s", t)
        object.__setattr__(self, "u", u)
        object.__setattr__(self, "y", y)

    @property
    def span_s(self) -> tuple[float, float]:
        """The scored time span."""
        return float(self.t_s[self.score_from]), float(self.t_s[-1])

    @property
    def y_scored(self) -> np.ndarray:
        return self.y[self.score_from:]

    def simulate_scored(self, model: SecondOrderTF) -> np.ndarray:
        """The simulated output over the scored part, plus the warm-up's output offset."""
        y_hat = simulate(model, self.t_s, self.u)
        w = self.score_from
        offset = float(np.mean(self.y[w // 2:w] - y_hat[w // 2:w])) if w >= 2 else 0.0
        return y_hat[w:] + offset


def arx_initial_guess(segments: Sequence[Segment]) -> SecondOrderTF | None:
    """ARX(2, 2) on an even grid (median step), converted to continuous time by inverse ZOH.

    y_k = -al1 y_{k-1} - al2 y_{k-2} + be1 u_{k-1} + be2 u_{k-2}  (linear least squares), then
    logm([[Phi, Gamma], [0, 1]]) / h = [[A, B], [0, 0]]. None when the discrete poles have no real
    logarithm (negative real poles), or the result is unstable.
    """
    rows, rhs = [], []
    h = float(np.median(np.concatenate([np.diff(s.t_s) for s in segments])))
    for s in segments:
        grid = np.arange(s.t_s[0], s.t_s[-1] + 0.5 * h, h)
        yg = np.interp(grid, s.t_s, s.y)
        ug = s.u[np.clip(np.searchsorted(s.t_s, grid + 1e-6 * h, side="right") - 1, 0, s.u.size - 1)]  # held
        for k in range(2, grid.size):
            rows.append([-yg[k - 1], -yg[k - 2], ug[k - 1], ug[k - 2]])
            rhs.append(yg[k])
    if len(rows) < 8:
        return None
    sol, *_ = np.linalg.lstsq(np.asarray(rows), np.asarray(rhs), rcond=None)
    al1, al2, be1, be2 = sol
    zp = np.roots([1.0, al1, al2])
    if np.any(np.abs(zp) >= 1.0) or np.any((np.abs(zp.imag) < 1e-12) & (zp.real <= 0.0)):
        return None
    Phi = np.array([[-al1, 1.0], [-al2, 0.0]])   # observer form of (be1 z + be2)/(z^2 + al1 z + al2)
    Gam = np.array([be1, be2])
    M = np.eye(3)
    M[:2, :2], M[:2, 2] = Phi, Gam
    L = linalg.logm(M) / h
    if np.max(np.abs(np.imag(L))) > 1e-6:
        return None
    L = np.real(L)
    tf = SecondOrderTF.from_state_space(L[:2, :2], L[:2, 2], np.array([1.0, 0.0]))
    return tf if tf.stable() and all(math.isfinite(v) for v in tf.theta) else None


def _generic_guesses(segments: Sequence[Segment]) -> list[SecondOrderTF]:
    u = np.concatenate([s.u for s in segments])
    y = np.concatenate([s.y for s in segments])
    gain = float(np.dot(u, y) / max(np.dot(u, u), 1e-12)) or 1.0
    return [SecondOrderTF.from_poles_zero([-zeta * wn + 1j * wn * math.sqrt(1 - zeta**2),
                                           -zeta * wn - 1j * wn * math.sqrt(1 - zeta**2)], None, gain)
            for wn in (3.0, 8.0, 15.0) for zeta in (0.8,)]


@dataclass(frozen=True)
class FitResult:
    model: SecondOrderTF
    fit_percent: float          # NRMSE fit on the estimation data (all segments together)
    cost: float                 # 0.5 * sum of squared simulation errors
    starts: int                 # initial guesses tried
    init: str                   # which one won: "arx" or "generic"


def _residuals(theta: np.ndarray, segments: Sequence[Segment]) -> np.ndarray:
    tf = SecondOrderTF.from_theta(theta)
    return np.concatenate([s.simulate_scored(tf) - s.y_scored for s in segments])


def fit_output_error(segments: Sequence[Segment], max_nfev: int = 400) -> FitResult:
    """Least-squares simulation-error fit of (b1 s + b0)/(s^2 + a1 s + a0), zero initial state per segment."""
    segments = list(segments)
    if not segments:
        raise IdentificationError("no estimation data")
    if all(np.ptp(s.u) == 0.0 for s in segments):
        raise IdentificationError("the input is constant: nothing excites the model")
    starts: list[tuple[str, SecondOrderTF]] = []
    arx = arx_initial_guess(segments)
    if arx is not None:
        starts.append(("arx", arx))
    starts += [("generic", g) for g in _generic_guesses(segments)]
    lower = np.array([-np.inf, -np.inf, 1e-6, 1e-6])
    best: tuple[float, str, np.ndarray] | None = None
    for name, guess in starts:
        x0 = np.clip(guess.theta, lower + 1e-6, np.inf)
        try:
            res = optimize.least_squares(_residuals, x0, args=(segments,), bounds=(lower, np.inf),
                                         x_scale="jac", max_nfev=max_nfev, method="trf")
        except (ValueError, np.linalg.LinAlgError):
            continue
        if np.isfinite(res.cost) and (best is None or res.cost < best[0]):
            best = (float(res.cost), name, res.x)
    if best is None:
        raise IdentificationError("the output-error fit failed from every initial guess")
    cost, name, theta = best
    tf = SecondOrderTF.from_theta(theta)
    return FitResult(tf, segment_fit_percent(tf, segments), cost, len(starts), name)


def segment_fit_percent(model: SecondOrderTF, segments: Sequence[Segment]) -> float:
    """NRMSE fit of the model simulated on these segments (each from zero initial state), scored parts."""
    y = np.concatenate([s.y_scored for s in segments])
    y_hat = np.concatenate([s.simulate_scored(model) for s in segments])
    return nrmse_fit_percent(y, y_hat)


def balanced_realisation(model: SecondOrderTF) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, C) of the balanced realisation (square-root method, Laub 1987), signs fixed (module doc)."""
    if not model.stable():
        raise IdentificationError(f"model {model} is not stable: no balanced realisation")
    A, B, C = model.observer_form()
    Wc = linalg.solve_continuous_lyapunov(A, -np.outer(B, B))
    Wo = linalg.solve_continuous_lyapunov(A.T, -np.outer(C, C))
    Lc = linalg.cholesky(Wc + 1e-15 * np.eye(2), lower=True)
    Lo = linalg.cholesky(Wo + 1e-15 * np.eye(2), lower=True)
    U, sv, Vt = linalg.svd(Lo.T @ Lc)
    S = np.diag(sv ** -0.5)
    T = Lc @ Vt.T @ S              # x = T z
    Ti = S @ U.T @ Lo.T            # z = Ti x
    Ab, Bb, Cb = Ti @ A @ T, Ti @ B, C @ T
    for i in range(2):
        sign = 1.0 if Cb[i] >= 0 else -1.0   # flip state i: row and column i of A, B_i, C_i
        Ab[i, :] *= sign
        Ab[:, i] *= sign
        Bb[i] *= sign
        Cb[i] *= sign
    return Ab, Bb, Cb
