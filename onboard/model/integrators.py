"""Explicit Runge-Kutta steps of the one model.

RK2 is the explicit midpoint rule, x+ = x + dt f(x + dt/2 f(x, u), u): the thesis' planner
discretisation (article IV-C, eq 34). RK4 is the classic four-stage rule, used by the simulator
(with <= 5 ms substeps) and offered to scripts. Inputs are held constant over a step (zero-order hold).
"""

from __future__ import annotations

from collections.abc import Callable
from functools import lru_cache
from typing import Any

import casadi as ca

from onboard.model.dynamics import casadi_functions
from onboard.model.layout import NU, NW, NX
from onboard.model.params import N_PARAMS

Deriv = Callable[[Any, Any], Any]


def rk2(f: Deriv, x: Any, u: Any, dt: Any) -> Any:
    k1 = f(x, u)
    return x + dt * f(x + 0.5 * dt * k1, u)


def rk4(f: Deriv, x: Any, u: Any, dt: Any) -> Any:
    k1 = f(x, u)
    k2 = f(x + 0.5 * dt * k1, u)
    k3 = f(x + 0.5 * dt * k2, u)
    k4 = f(x + dt * k3, u)
    return x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)


METHODS = {"rk2": rk2, "rk4": rk4}


@lru_cache(maxsize=4)
def step_function(method: str = "rk4") -> ca.Function:
    """CasADi ``step(x, u, p, w, dt) -> x_next`` for one explicit step of ``method``."""
    if method not in METHODS:
        raise ValueError(f"unknown integration method {method!r}; choose one of {sorted(METHODS)}")
    f = casadi_functions()["f"]
    x = ca.SX.sym("x", NX)
    u = ca.SX.sym("u", NU)
    p = ca.SX.sym("p", N_PARAMS)
    w = ca.SX.sym("w", NW)
    dt = ca.SX.sym("dt")
    x_next = METHODS[method](lambda xx, uu: f(xx, uu, p, w), x, u, dt)
    return ca.Function(f"mavp_step_{method}", [x, u, p, w, dt], [x_next], ["x", "u", "p", "w", "dt"],
                       ["x_next"])
