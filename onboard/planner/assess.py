"""The plan assessment of :meth:`onboard.planner.planner.Planner._assess` as one function (compiled with the
linearisation when ``solver.compile``): everything the planner needs from a plan's inputs in one call.

``assess_function(problem)(x0, U, X_it, P, pv) -> out`` (one dense column) holds, in this order,

* X (16, N+1): the rollout of U through F from x0 (the dynamically exact plan), column-major;
* S (3, N+1): the least slacks [s_c, s_q, s_l] each stage needs (:meth:`PlannerProblem.slack_from_g`):
  column 0 for the measured state against the room without the tracking margin (the physical test,
  III-A.2), columns 1..N against the planner's bounds;
* PL (3, N+1): the payload positions of X;
* J: the objective with the slack term, J0 + sum_{k>=1} w_slack (s_c + f_w (s_q + s_l))_k;
* defect: the largest |x_{k+1} - F(x_k, u_k)| of a method's (lifted) iterate X_it.

It is :attr:`PlannerProblem.assess` with the slacks and the objective finished in C instead of numpy (the
numpy part cost more than the compiled rollout).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from onboard.model.layout import NU, NX
from onboard.model.params import N_PARAMS
from onboard.planner.problem import NS, PlannerProblem


def _slack_function(pr: PlannerProblem, g_lb: np.ndarray, g_ub: np.ndarray, name: str) -> ca.Function:
    """g (n_g,) -> s (3,): the least slacks making one stage's constraint values g hold against the bounds."""
    g = ca.SX.sym("g", pr.ng)
    K3 = 3 * pr.K
    s_c = ca.fmax(0, -ca.mmin(g[:K3])) if pr.K else ca.SX(0)
    out = [s_c]
    for rows in (range(K3, K3 + 6), range(K3 + 6, pr.ng)):  # quadrotor rows (6); payload and envelope rows
        terms = [ca.SX(0)]
        for r in rows:
            if np.isfinite(g_lb[r]):
                terms.append(float(g_lb[r]) - g[r])
            if np.isfinite(g_ub[r]):
                terms.append(g[r] - float(g_ub[r]))
        out.append(ca.mmax(ca.vertcat(*terms)))
    return ca.Function(name, [g], [ca.vertcat(*out)])


def assess_function(pr: PlannerProblem) -> ca.Function:
    """The fused assessment of ``pr`` (see the module docstring for its output layout)."""
    N = pr.N
    x0, U, Xi = ca.MX.sym("x0", NX), ca.MX.sym("U", NU, N), ca.MX.sym("X_it", NX, N + 1)
    P, pv = ca.MX.sym("P", pr.np, N + 1), ca.MX.sym("pv", N_PARAMS)
    X = ca.horzcat(x0, pr.dynamics.mapaccum(N)(x0, U, P[:, :N], pv))
    G = pr.path_constraints.map(N + 1)(X, ca.MX.zeros(NS, N + 1), P, pv)
    s_phys = _slack_function(pr, pr.g_lb_phys, pr.g_ub_phys, "mavp_planner_slack0")(G[:, 0])
    s_plan = _slack_function(pr, pr.g_lb, pr.g_ub, "mavp_planner_slack").map(N)(G[:, 1:])
    S = ca.horzcat(s_phys, s_plan)
    J = pr.objective(X, U, ca.MX.zeros(NS, N + 1), P, pv) + ca.dot(pr.slack_price(P[:, 0]), ca.sum2(s_plan))
    defect = ca.mmax(ca.fabs(Xi[:, 1:] - pr.dynamics.map(N)(Xi[:, :N], U, P[:, :N], pv)))
    PL = pr.payload.map(N + 1)(X, pv)
    out = ca.vertcat(ca.vec(X), ca.vec(S), ca.vec(PL), J, defect)
    return ca.Function("mavp_planner_assess_fused", [x0, U, Xi, P, pv], [ca.densify(out)],
                       ["x0", "U", "X_it", "P", "pv"], ["out"])
