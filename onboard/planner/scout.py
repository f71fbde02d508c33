"""A long-horizon, several-start search flown while people walk at the vehicle (ours, ``scout`` in the planner
config).

The flown NMPC sees 0.9 s ahead (N = 18, Δt = 0.05 s) and improves one plan a period from its own shifted
warm start: a local method. Among several walkers that is where it failed (sessions 20-25): it dodged into
a corner or against a wall, which a walker then closed. Replayed closed-loop from 2 s before such misses
(``tools.avoidable_loop``), neither a converged solve, nor several starts, nor a 3 s horizon alone avoided
them; a 3 s horizon *and* five starts did, on coarse stages as well as on fine ones.

The scout is that search, made cheap: the same problem (one model, one objective, the same people and walls)
on coarse stages (``horizon`` x ``dt_s``, by default 30 x 0.15 s = 4.5 s; 20 x 0.15 s = 3 s until session 29, when
among 8 movers the vehicle waited in a corner that a slow mover walked into, and met it on the way out: 3 s ahead
the corner still looked clear), solved by the Gauss-Newton SQP (``iterations`` a start) from its own previous plan,
shifted, and from ``starts - 1`` guesses that tilt at the limit in evenly spaced directions for ``guess_tilt_s``
(1.5 s, half the 3 s horizon the guesses were tried with in sessions 25-26; half of today's 4.5 s would ask for
5.9 m/s, out of the room), then level. The plan of least objective (eq 26, slack priced in) wins. While a person
is a threat (the refuge's test, :func:`onboard.planner.refuge.threats`) the planner flies the scout's first input,
its plan resampled onto the fine stages; it then warm-starts the fine planner, which takes over again when no
one walks at the vehicle.

With ``refresh_slack`` (off by default): a search from the previous plan whose best plan still needs more slack
than that (it plans into someone's S_o, or through a wall) tries every other guess that period too, as a search
begun afresh does; warm, the plan can stay in a basin that new motion of the people has made bad (session 30's soak
contact was flown on a plan needing slack 0.6-0.97 for 1.2 s; replayed afresh from 2-3 s before, it was avoided).

In real time a solve may be given a budget (the onboard loop's ``planner_budget_fraction`` of the period): the
starts are then tried in order while the time left holds one more, and the guesses a search could not try are
the next ones in turn, so a search begun afresh goes on over the following periods instead of overrunning its
first. Lock-step solves have no budget: every start, so that a seed repeats.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from onboard.model.layout import NU
from onboard.planner.types import ObstacleEstimate, PlanResult, Vec3

if TYPE_CHECKING:
    from onboard.planner.planner import Planner


def tilt_inputs(planner: Planner, k: int, tilt_s: float | None = None) -> list[np.ndarray]:
    """k input sequences U (3, N) that tilt at the limit for the first half of the planner's horizon (at most
    ``tilt_s`` [s] of it), then level, in evenly spaced directions (the first along +pitch)."""
    pr = planner.problem
    tilt = math.radians(planner.config.limits.tilt_max_deg)
    n_tilt = pr.N // 2 if tilt_s is None else min(pr.N // 2, max(1, round(tilt_s / pr.dt)))
    out = []
    for j in range(k):
        a = 2 * math.pi * j / k
        U = np.zeros((NU, pr.N))
        U[:2, :n_tilt] = np.array([[tilt * math.cos(a)], [tilt * math.sin(a)]])
        out.append(np.clip(U, pr.u_lb[:, None], pr.u_ub[:, None]))
    return out


def shift_inputs(U: np.ndarray, dt_s: float, by_s: float) -> np.ndarray:
    """U (3, N) on stages of ``dt_s`` moved ``by_s`` later in time (the plan made ``by_s`` ago, from now):
    linear between stages, the last input held."""
    N = U.shape[1]
    i = np.clip(np.arange(N) + by_s / dt_s, 0.0, N - 1)       # each new stage's start, in old stages
    lo = np.floor(i).astype(int)
    hi = np.minimum(lo + 1, N - 1)
    f = i - lo
    return (1.0 - f) * U[:, lo] + f * U[:, hi]


def resample_inputs(U: np.ndarray, dt_s: float, n: int, to_dt_s: float) -> np.ndarray:
    """U (3, N) on stages of ``dt_s`` as n stages of ``to_dt_s`` (each takes the input at its middle; past
    the end, the last input held)."""
    idx = np.minimum(((np.arange(n) + 0.5) * to_dt_s / dt_s).astype(int), U.shape[1] - 1)
    return U[:, idx]


class Scout:
    """The search on a coarse planner (built by :class:`onboard.planner.planner.Planner` from its own config:
    refuge, deadlock breaker, swing-up and scout off, the scout's horizon and stage length)."""

    def __init__(self, coarse: Planner, starts: int, guesses_per_period: int, period_s: float,
                 guess_tilt_s: float | None = None, refresh_slack: float | None = None) -> None:
        self.coarse = coarse
        self.period_s = period_s
        self.guesses_per_period = guesses_per_period
        self.refresh_slack = refresh_slack     # a warm search whose best plan needs more slack tries every guess
        self._guesses = tilt_inputs(coarse, starts - 1, guess_tilt_s)
        self._plan: PlanResult | None = None   # the last period's chosen plan
        self._next = 0                         # the tilt guess to try next
        self.tried = self.offered = 0          # the last search's starts: tried, and offered before a budget
        self.cut = False                       # the last search stopped for the budget (starts left untried)
        self.refreshed = False                 # the last (warm) search went on to every guess (refresh_slack)

    def reset(self) -> None:
        """Forget the previous plan: the next search starts afresh (every start)."""
        self._plan = None
        self._next = 0

    @property
    def active(self) -> bool:
        """The last period's search gave the plan (it has not been reset since)."""
        return self._plan is not None

    def search(self, x0: np.ndarray, goal: Vec3, obstacles: Sequence[ObstacleEstimate], start: Vec3,
               weights: dict[str, float] | None, disturbance_n: Sequence[float] | np.ndarray | None,
               fallback_u: np.ndarray | None = None, t_budget_s: float | None = None) -> PlanResult | None:
        """The best coarse plan from x0 (least objective, slack priced in, among the fresh ones): from the
        previous one shifted by one period and ``guesses_per_period`` tilt guesses in turn (and then the other
        guesses if the best so far needs more slack than ``refresh_slack``: :attr:`refreshed`); afresh, from
        ``fallback_u`` (3, N_coarse), e.g. the fine plan resampled (else hover), and every tilt guess.

        ``t_budget_s`` (real time): the starts are tried in that order while the time left holds another start
        as long as the longest so far (the first always; each start's SQP gets the time left). Guesses not
        tried are the next ones in turn, so a cut fresh search goes on over the following periods. None: every
        start (lock-step: a seed repeats). :attr:`tried` says how many starts the last search tried, :attr:`cut`
        whether the budget stopped it. A start whose rollout on the coarse stages is not finite is left out;
        None: no start was left."""
        c = self.coarse
        t0 = time.perf_counter()
        seeds: list[tuple[np.ndarray | None, bool]]   # (inputs, a tilt guess: the turn moves on when tried)
        if self._plan is None:
            self._next = 0
            seeds = [(fallback_u, False)] + [(None, True)] * len(self._guesses)
        else:
            shifted = shift_inputs(np.asarray(self._plan.u_traj).T, c.problem.dt, self.period_s)
            seeds = [(shifted, False)] + [(None, True)] * min(self.guesses_per_period, len(self._guesses))
        best: PlanResult | None = None
        longest, self.tried, self.cut, self.refreshed = 0.0, 0, False, False
        warm = self._plan is not None
        k = 0
        while True:
            if k == len(seeds):
                if not (warm and self.refresh_slack is not None and len(seeds) <= len(self._guesses)
                        and (best is None or not best.status.fresh or best.max_slack > self.refresh_slack)):
                    break
                # the warm plan and this period's guesses all plan into someone's S_o (or a wall): the guesses
                # not tried this period too, as a search afresh would (once a period; a budget cuts it as below)
                seeds += [(None, True)] * (len(self._guesses) - (len(seeds) - 1))
                self.refreshed = True
            U, is_guess = seeds[k]
            k += 1
            left = None if t_budget_s is None else t_budget_s - (time.perf_counter() - t0)
            if left is not None and self.tried > 0 and left < longest:
                self.cut = True
                break
            if is_guess:
                U = self._guesses[self._next]
                self._next = (self._next + 1) % len(self._guesses)
            t_start = time.perf_counter()
            c.reset()
            if U is None:  # hover: the coarse planner's own cold guess
                U = np.zeros((NU, c.problem.N))
            X = c.rollout(x0, U)
            if not np.isfinite(X).all():  # the coarse RK2 diverges (a violent swing, e.g. 8 rad/s): no start
                continue
            c.seed_trajectory(X.T, U.T)
            p = c.solve(x0, goal, obstacles, start_enu_m=start, t_budget_s=left, weights=weights,
                        disturbance_n=disturbance_n)
            self.tried += 1
            longest = max(longest, time.perf_counter() - t_start)
            if best is None or (p.status.fresh, -p.cost) > (best.status.fresh, -best.cost):
                best = p
        self._plan = best if best is not None and best.status.fresh else None
        self.offered = len(seeds)
        return best
