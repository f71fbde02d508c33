"""The one MAVP model: a quadrotor with a cable-suspended point-mass payload (Potdar 2018, article II-B).

The numpy face, for people's own scripts::

    import numpy as np
    from onboard import model

    x = model.hover_state(position_m=(0.0, 0.0, 1.0))       # 16 states, see model.STATE_NAMES
    u = np.array([np.radians(10.0), 0.0, 0.0])              # pitch, roll [rad], climb rate [m/s]
    x_dot = model.derivative(x, u)                           # f(x, u), numpy array (16,)
    x_next = model.step(x, u, dt=0.05, method="rk4")         # one explicit RK step
    p_l = model.payload_position(x_next)                     # payload position ENU [m]

``params`` is a :class:`VehicleParams` (default: ``configs/vehicles/bebop2.yaml``) or a raw parameter
vector in :data:`PARAM_NAMES` order. Planner, estimators and simulator use the CasADi functions in
:mod:`onboard.model.dynamics`, from which these are evaluated: one set of equations for everyone.
Frames: ENU inertial, yaw constant; see :mod:`onboard.model.layout` for the state ordering.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from onboard.model.dynamics import casadi_functions
from onboard.model.geometry import cable_cpa, ellipsoid_axes_from_cuboid, quadric
from onboard.model.integrators import step_function
from onboard.model.kinematics import cable_vector, swing_from_positions
from onboard.model.layout import (
    DISTURBANCE_NAMES,
    IDX,
    INPUT_NAMES,
    NU,
    NW,
    NX,
    STATE_NAMES,
)
from onboard.model.params import (
    PARAM_NAMES,
    VehicleParams,
    default_vehicle,
    load_vehicle,
)

__all__ = [
    "DISTURBANCE_NAMES", "INPUT_NAMES", "NU", "NW", "NX", "PARAM_NAMES", "STATE_NAMES",
    "VehicleParams", "cable_cpa", "derivative", "ellipsoid_axes_from_cuboid", "hover_state",
    "load_vehicle", "outputs", "param_vector", "payload_position", "quadric", "step",
    "swing_from_positions",
]

ParamsLike = VehicleParams | Sequence[float] | np.ndarray | None


class ModelInputError(ValueError):
    """A state, input or parameter vector has the wrong size or holds NaN/inf."""


def param_vector(params: ParamsLike = None) -> np.ndarray:
    """The model's parameter vector from a :class:`VehicleParams`, a raw vector, or None (default)."""
    if params is None:
        return default_vehicle().to_vector()
    if isinstance(params, VehicleParams):
        return params.to_vector()
    p = np.asarray(params, float).ravel()
    if p.size != len(PARAM_NAMES):
        raise ModelInputError(f"parameter vector has {p.size} entries, expected {len(PARAM_NAMES)}")
    return p


def _vec(v: Sequence[float] | np.ndarray, n: int, what: str) -> np.ndarray:
    a = np.asarray(v, float).ravel()
    if a.size != n:
        raise ModelInputError(f"{what} has {a.size} entries, expected {n}")
    if not np.all(np.isfinite(a)):
        raise ModelInputError(f"{what} holds NaN or inf: {a}")
    return a


def derivative(x: Sequence[float] | np.ndarray, u: Sequence[float] | np.ndarray,
               params: ParamsLike = None,
               disturbance: Sequence[float] | np.ndarray | None = None) -> np.ndarray:
    """x_dot = f(x, u) of the full model (article eq 15), as a numpy array of shape (16,).

    ``disturbance`` is an optional external force [on quadrotor (3), on payload (3)] in ENU newtons.
    """
    w = np.zeros(NW) if disturbance is None else _vec(disturbance, NW, "disturbance")
    out = casadi_functions()["f"](_vec(x, NX, "state x"), _vec(u, NU, "input u"), param_vector(params), w)
    return np.asarray(out, float).ravel()


def step(x: Sequence[float] | np.ndarray, u: Sequence[float] | np.ndarray, dt: float,
         method: str = "rk4", params: ParamsLike = None,
         disturbance: Sequence[float] | np.ndarray | None = None) -> np.ndarray:
    """One explicit Runge-Kutta step (``method`` "rk2" or "rk4") of length ``dt`` seconds, input held."""
    if not (np.isfinite(dt) and dt > 0):
        raise ModelInputError(f"dt must be a positive finite number of seconds, got {dt}")
    w = np.zeros(NW) if disturbance is None else _vec(disturbance, NW, "disturbance")
    out = step_function(method)(_vec(x, NX, "state x"), _vec(u, NU, "input u"), param_vector(params), w,
                                float(dt))
    return np.asarray(out, float).ravel()


def outputs(x: Sequence[float] | np.ndarray, u: Sequence[float] | np.ndarray,
            params: ParamsLike = None) -> dict[str, np.ndarray | float]:
    """The input model's outputs and the control force: pitch, roll [rad], model climb rate [m/s],
    vertical acceleration [m/s^2] and F_u (ENU, N) of eq 3."""
    o = np.asarray(casadi_functions()["outputs"](_vec(x, NX, "state x"), _vec(u, NU, "input u"),
                                                  param_vector(params)), float).ravel()
    return {"pitch_rad": float(o[0]), "roll_rad": float(o[1]), "climb_rate_m_s": float(o[2]),
            "vert_acc_m_s2": float(o[3]), "force_enu_n": o[4:7]}


def payload_position(x: Sequence[float] | np.ndarray, params: VehicleParams | None = None) -> np.ndarray:
    """Payload position p_l (ENU, m) of a state x (16,) or a stack (..., 16) (eq 10)."""
    xa = np.asarray(x, float)
    ell = (params or default_vehicle()).cable_length_m
    r = cable_vector(xa[..., IDX["theta_l_rad"]], xa[..., IDX["phi_l_rad"]], ell)
    return xa[..., 6:9] + r


def hover_state(position_m: Sequence[float] = (0.0, 0.0, 1.0), swing_rad: Sequence[float] = (0.0, 0.0),
                velocity_m_s: Sequence[float] = (0.0, 0.0, 0.0)) -> np.ndarray:
    """A state with the input model at rest, the given position, swing [theta_l, phi_l] and velocity."""
    x = np.zeros(NX)
    x[6:9] = _vec(position_m, 3, "position")
    x[9:11] = _vec(swing_rad, 2, "swing")
    x[11:14] = _vec(velocity_m_s, 3, "velocity")
    return x
