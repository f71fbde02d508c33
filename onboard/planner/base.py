"""The seam between the problem and the methods that solve it: an iterate, a raw outcome, a protocol.

A method (IPOPT on the multiple-shooting NLP, or the Gauss-Newton RTI on a structured QP) takes the
problem's numeric parameters and a warm start, and returns an :class:`Iterate` plus how it went. The
receding-horizon logic (warm-start shifting, fallbacks, failure counting) lives in
:mod:`onboard.planner.planner` and is the same for every method.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np


@dataclass(frozen=True)
class Iterate:
    """Primal trajectory X (16, N+1), U (3, N), S (3, N+1) (column 0 unused) and the method's duals:
    ``lam_g`` per stage (N, n_g_stage) and ``lam_x`` per stage (N, n_x_stage), in the method's layout."""

    X: np.ndarray
    U: np.ndarray
    S: np.ndarray
    lam_g: np.ndarray | None = None
    lam_x: np.ndarray | None = None

    def shifted(self) -> Iterate:
        """The time-shifted iterate (article III-A.1): drop stage 0, repeat the last stage."""
        return Iterate(X=_shift(self.X, 1), U=_shift(self.U, 1), S=_shift(self.S, 1),
                       lam_g=None if self.lam_g is None else _shift(self.lam_g, 0),
                       lam_x=None if self.lam_x is None else _shift(self.lam_x, 0))


def _shift(a: np.ndarray, axis: int) -> np.ndarray:
    """Drop the first entry along ``axis`` and repeat the last one."""
    rest, last = [slice(None)] * a.ndim, [slice(None)] * a.ndim
    rest[axis], last[axis] = slice(1, None), slice(-1, None)
    return np.concatenate([a[tuple(rest)], a[tuple(last)]], axis=axis)


@dataclass(frozen=True)
class RawOutcome:
    """What a method reports: the new iterate, whether it is usable, and its statistics."""

    iterate: Iterate
    ok: bool                # a usable plan came out (QP solved / NLP returned a finite iterate)
    converged: bool         # KKT / step tolerance met
    out_of_time: bool       # the time budget cut the iterations short
    iterations: int
    message: str


class PlanningMethod(Protocol):
    """A transcription + solver for :class:`onboard.planner.problem.PlannerProblem`."""

    name: str

    def solve(self, x0: np.ndarray, P: np.ndarray, guess: Iterate, t_budget_s: float | None,
              ) -> RawOutcome: ...
