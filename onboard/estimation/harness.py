"""A small truth-and-mocap harness for the estimator's tests and bench (never used by the estimator).

``sim_bridge`` will provide the full emulation (plant, mocap rates, latency, marker noise, Zenoh); this
module is the minimum needed to evaluate the estimator now, on the model's numpy face
(:func:`onboard.model.step`, :func:`onboard.model.outputs`) and its kinematics.

Process noise in the simulated truth (the thesis' "sigma = 0.01 on the state transition", Section 11-3,
is ambiguous; both readings are offered and named):

* ``"all"``   : after every ``dt_s`` step, x <- x + N(0, sigma^2 I_16), on all 16 states
                (positions and angles included, so q jumps and is not the integral of q_dot);
* ``"rates"`` : the same, but only on the input-model states x_c and the velocities q_dot
                (configuration exactly integrated: physically, noise forces);
* ``"none"``  : noiseless.

Within a step the truth integrates RK4 in ``substep_s`` pieces with the command held, optionally
applying each command ``latency_s`` after it was sent; the noise is added once per ``dt_s`` step.
``disturbance_n`` (6, the model's w: force on the quadrotor, on the payload, ENU [N]) is a constant
external force on the truth, e.g. a steady wind the estimator's model does not know.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from mavp.wire import MocapPose
from onboard import model
from onboard.estimation.measurement import mocap_from_state
from onboard.model.layout import NU, NX, QD, XC
from onboard.model.params import VehicleParams

NoiseModel = Literal["all", "rates", "none"]
_RATE_IDX = np.r_[np.arange(XC.start, XC.stop), np.arange(QD.start, QD.stop)]
Frame = tuple[MocapPose, MocapPose | None]


def thesis_inputs(t_s: float) -> np.ndarray:
    """The Section 11-3 input: [0.175 sin(2 pi 0.2 t), 0.175 cos(2 pi 0.2 t), 0.5 sin(2 pi 0.2 t)]."""
    w = 2 * math.pi * 0.2 * t_s
    return np.array([0.175 * math.sin(w), 0.175 * math.cos(w), 0.5 * math.sin(w)])


@dataclass(frozen=True, slots=True)
class Flight:
    """Truth sampled at the step times: x[k] at t_s[k]; u[k] the command sent at t_s[k]."""

    t_s: np.ndarray
    x: np.ndarray
    u: np.ndarray
    pitch_rad: np.ndarray
    roll_rad: np.ndarray
    vehicle: VehicleParams


def simulate(vehicle: VehicleParams, x0: np.ndarray, duration_s: float, dt_s: float,
             command: Callable[[float], np.ndarray], rng: np.random.Generator,
             noise: NoiseModel = "all", sigma: float = 0.01, latency_s: float = 0.0,
             substep_s: float = 0.01, disturbance_n: Sequence[float] | np.ndarray | None = None) -> Flight:
    """Truth trajectory of the one model with process noise (see the module docstring)."""
    n = round(duration_s / dt_s) + 1
    ts = np.arange(n) * dt_s
    xs, us = np.zeros((n, NX)), np.zeros((n, NU))
    x = np.asarray(x0, float).copy()
    u_prev = np.zeros(NU)
    p = vehicle.to_vector()
    w = None if disturbance_n is None else np.asarray(disturbance_n, float)
    for k in range(n):
        xs[k], us[k] = x, command(float(ts[k]))
        if k == n - 1:
            break
        # pieces of the step: [0, latency) with the previous command, the rest with the new one
        cuts = sorted({0.0, min(latency_s, dt_s), dt_s})
        for a, b in itertools.pairwise(cuts):
            u = u_prev if b <= latency_s else us[k]
            m = max(1, math.ceil((b - a) / substep_s - 1e-9))
            for _ in range(m):
                x = model.step(x, u, (b - a) / m, "rk4", p, disturbance=w)
        u_prev = us[k]
        if noise == "all":
            x = x + rng.normal(0.0, sigma, NX)
        elif noise == "rates":
            x[_RATE_IDX] += rng.normal(0.0, sigma, _RATE_IDX.size)
    att = np.array([[model.outputs(xk, np.zeros(NU), p)[k] for k in ("pitch_rad", "roll_rad")] for xk in xs])
    return Flight(t_s=ts, x=xs, u=us, pitch_rad=att[:, 0], roll_rad=att[:, 1], vehicle=vehicle)


def _small_rotation(q_wxyz: tuple[float, float, float, float],
                    rotvec: np.ndarray) -> tuple[float, float, float, float]:
    angle = float(np.linalg.norm(rotvec))
    axis = rotvec / angle if angle > 0 else np.zeros(3)
    w1, x1, y1, z1 = q_wxyz
    w2 = math.cos(angle / 2)
    x2, y2, z2 = (float(c) for c in math.sin(angle / 2) * axis)
    return (w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2)


def emulate_mocap(flight: Flight, rng: np.random.Generator, pos_std_m: float = 3e-3,
                  att_std_rad: float = 3e-3, dropout_prob: float = 0.0,
                  drop_windows_s: tuple[tuple[float, float], ...] = ()) -> list[Frame | None]:
    """Noisy mocap frames of a flight: Gaussian marker noise on both positions, a random small rotation
    on the attitude; a frame is None when dropped (randomly, or inside one of ``drop_windows_s``)."""
    frames: list[Frame | None] = []
    for k, t in enumerate(flight.t_s):
        if rng.random() < dropout_prob or any(a <= t < b for a, b in drop_windows_s):
            frames.append(None)
            continue
        veh, pay = mocap_from_state(float(t), k, flight.x[k], flight.vehicle,
                                    pitch_rad=float(flight.pitch_rad[k]), roll_rad=float(flight.roll_rad[k]))
        q = veh.q_wxyz_body_to_enu
        q_noisy = _small_rotation(q, rng.normal(0.0, att_std_rad, 3)) if q is not None else None
        veh = MocapPose(veh.body, veh.stamp_s, veh.frame_seq,
                        _f3(np.asarray(veh.pos_enu_m) + rng.normal(0.0, pos_std_m, 3)), q_noisy)
        pay = MocapPose(pay.body, pay.stamp_s, pay.frame_seq,
                        _f3(np.asarray(pay.pos_enu_m) + rng.normal(0.0, pos_std_m, 3)))
        frames.append((veh, pay))
    return frames


def nrmse_fit(ref: np.ndarray, est: np.ndarray) -> float:
    """MATLAB goodnessOfFit 'NRMSE' fit: 100 (1 - ||ref - est|| / ||ref - mean(ref)||), in percent."""
    ref, est = np.asarray(ref, float), np.asarray(est, float)
    return float(100.0 * (1.0 - np.linalg.norm(ref - est) / np.linalg.norm(ref - ref.mean())))


def rmse(ref: np.ndarray, est: np.ndarray) -> float:
    return float(np.sqrt(np.mean((np.asarray(ref, float) - np.asarray(est, float)) ** 2)))


def _f3(v: np.ndarray) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))
