"""The planning problem of article III as data: costs as residuals, constraints, bounds, horizon.

How it is transcribed and solved lives elsewhere (:mod:`onboard.planner.nlp`, :mod:`onboard.planner.rti`);
both use the functions built here, so the two solvers see one problem.

Stages k = 0..N with x_0 the measured state. The objective (eq 26, 40-41) is a sum of squared
residuals plus a linear (exact) slack penalty::

    J = sum_{k<N} |r_s(x_k, u_k)|^2 + |r_t(x_N)|^2 + w_slack sum_{k=1..N} (s_c + f_w (s_q + s_l))_k

(f_w = weights.wall_slack; the default 1 is the thesis' single price. Ours, > 1: walls, floor and ceiling are
physical, a person's buffer beta_o is not, so a plan that cannot keep both gives up buffer first; at 10, among
8 movers on the mismatched plant, that buffer became contact.)

    r_s = [ sqrt(w_in) [u_pitch, u_roll], sqrt(w_in,climb) u_climb   eq 32 (w_in,climb = w_in: the thesis' I_3)
            sqrt(w_swing) [theta_l, phi_l]                       eq 33
            sqrt(w_pf a_j) min(0, d_o(p_b, S_e,j))  b in {quadrotor, payload, cable CPA}, per slot j   eq 29
            sqrt(w_steer) (v_xy / sqrt(|v_xy|^2 + eps^2) - e*)                                          eq 31
            sqrt(w_wall) min(0, (d_wall(p_b) - m) / m)   b in {quadrotor, payload}, 4 side walls   (ours, 0: off)
            sqrt(w_nav,stage / max(|p_goal - p_start|, d_min)^2) (p_q - p_goal) ]   (0 in the thesis' NMPC)
    r_t = [ sqrt(w_nav / max(|p_goal - p_start|, d_min)^2) (p_q - p_goal)   eq 28 (terminal only)
            swing, potential field and steering residuals as in r_s ]

The swing envelope (ours) is a terminal set: the plan's last state must leave the payload room to swing out
without crossing a side wall, as if the quadrotor then held still. Without it a short horizon (N = 14 spans
0.7 s of the 1.76 s swing period) ends plans with a swing it never sees carry the payload through a wall.

min(0, d)^2 is eq 29's "d^2 inside S_e, else 0". Steering (eq 31) penalises the squared heading error
|angle(v_xy) - gamma*|^2; the residual above has |r|^2 = 2 - 2 cos(angle error) (= error^2 to fourth
order) and stays smooth at v = 0 and at +-pi, which keeps the Gauss-Newton Hessian well defined.
Eq 41 lists w_in c_in in the terminal cost too; there is no u_N, so it is left out.

Constraints for k = 1..N (x_0 is given; its slack s_0 is the *physical* violation, article III-A.2)::

    x_{k+1} = F(x_k, u_k)                  RK2 of the one model (eq 34)
    a_j d_o(p_b, S_o,j) + (1 - a_j) + s_c >= 0    quadrotor, payload, cable CPA, every slot j (eq 37)
    W_min + r <= p_q +- s_q,  p_l +- s_l <= W_max - r   (two rows per axis, eq 38-39; r the body's
                                 radius with workspace.body_margin, else 0, plus workspace.tracking_margin_m)
    W_min + r_l <= p_q,xy -+ e_k R(x_k) +- s_l <= W_max - r_l   (ours, workspace.swing_envelope: e_N = 1,
                                 else 0; R the payload's free-swing reach, :meth:`PlannerProblem._swing_reach`)
    x_min <= x_k <= x_max,  u_min <= u_k <= u_max,  s_k >= 0   (eq 35-36)

a_j in {0, 1} switches a slot on or off by parameter, so the problem keeps its shape at run time.
d_o is the ellipsoid's quadric (SEED-NOTES erratum 8), S_o has semi-axes sqrt(3)/2 (u, v, w) + beta_o,
S_e the same with beta_e; obstacles move at constant velocity over the horizon (ours, ``reflect_at_walls``:
reflected at the workspace walls, as people in a room turn back).

Planar field (ours, ``obstacles.planar_field``): when an obstacle's S_o spans the room's height for the
whole system (a person 1.8 m tall: S_o from -0.86 to 2.66 m; with the 0.77 m cable nothing can pass over
or under it, :meth:`PlannerProblem.blocks_height`), S_e's vertical semi-axis is made very long, so eq 29
repels horizontally only. Otherwise its gradient also has a vertical part, which drove the vehicle up
onto the ceiling (quadrotor above the person's centre) or the payload down onto the floor (payload below
it): a direction that never leads around the obstacle, along which the plan then rode a workspace bound
and breached it when the swing grew. Likewise (``obstacles.planar_collision``) such an obstacle's collision
set S_o (eq 37) becomes the vertical cylinder around the ellipsoid: it contains S_o (safer), and a slackened
collision constraint then has no vertical gradient either (seen in a 30-minute soak: dodging walkers drove
the vehicle onto the ceiling and the payload onto the floor, where the workspace rows fought it).

Closing-speed widening (ours, off by default: ``obstacles.closing_field_cap_m``, ``closing_collision_cap_m``):
a person's S_e (and, if asked, S_o) widens horizontally, at every stage, by v_c^2 / (2 g tan(tilt_max)),
the distance in which the tilt limit cancels the measured closing speed v_c (:meth:`PlannerProblem.
closing_distance_m`). N = 18 sees 0.9 s ahead: a vehicle at 1.7 m/s and a person walking at it at 1 m/s close
2.4 m in that time, so the field of a person met head-on starts to act when full braking is already too late for the
payload's swing. A person standing still counts too (the vehicle's own speed closes on them). Widening by
parameter keeps the problem's shape (nothing is compiled again).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np

from onboard.model.dynamics import symbolic_derivative
from onboard.model.geometry import cable_cpa, ellipsoid_axes_from_cuboid, quadric
from onboard.model.integrators import rk2
from onboard.model.kinematics import cable_vector
from onboard.model.layout import IDX, NU, NW, NX, POS, SWING, SWING_RATE, VEL
from onboard.model.params import CABLE_LENGTH_INDEX, N_PARAMS, PARAM_NAMES, VehicleParams
from onboard.planner.config import PlannerConfig
from onboard.planner.steering import steering_direction
from onboard.planner.types import ObstacleEstimate, Vec3

FREE_STAGES = 3             # stages 1..FREE_STAGES carry no state bounds (eq 35): x_0 may already breach them
NS = 3                      # slacks per stage: [s_c (collision), s_q (quad workspace), s_l (payload ws)]
SLOT_FIELDS = 13            # centre (3), axes S_o (3), axes S_o cable (3), axes S_e (3), active (1)
PARKED_CENTER = np.array([100.0, 100.0, 100.0])   # where an empty slot sits (masked by a_j = 0 anyway)
PLANAR_AXIS_M = 1.0e3       # S_e's vertical semi-axis for an obstacle spanning the room's height (planar field)
BODIES = ("quadrotor", "payload", "cable")
_L_IDX = CABLE_LENGTH_INDEX
_G_IDX = PARAM_NAMES.index("g")
ENVELOPE_EPS = 1.0e-3       # [rad] smooths the swing amplitude's square root at rest


class ParamLayout:
    """Offsets in the per-stage parameter vector p_k (one column per stage k = 0..N)."""

    goal = slice(0, 3)
    nav_scale = 3          # 1 / max(|p_goal - p_start|, d_min)^2
    w_nav = 4
    w_in = 5
    w_pf = 6
    w_swing = 7
    w_steer = 8
    w_slack = 9
    steer_dir = slice(10, 12)
    w_nav_stage = 12
    disturbance = slice(13, 16)   # external force on the quadrotor, ENU [N] (the estimator's; 0: none)
    w_wall = 16
    envelope = 17          # 1: the stage's swing-envelope rows bind (workspace.swing_envelope, stage N), 0: not
    wall_slack = 18        # the workspace slacks' price as a multiple of w_slack (weights.wall_slack; 1: the thesis)
    w_in_climb = 19        # w_in of the climb-rate command (weights.climb_input; w_in: the thesis)
    nav_scale_z = 20       # eq 28's normaliser of the height error (nav_height_length_m; nav_scale: the thesis)
    obstacles_start = 21

    def __init__(self, slots: int) -> None:
        self.slots = slots

    @property
    def size(self) -> int:
        return self.obstacles_start + SLOT_FIELDS * self.slots

    def slot(self, j: int) -> int:
        return self.obstacles_start + SLOT_FIELDS * j


@dataclass(frozen=True)
class StageParameters:
    """The numeric parameters of one solve: P (n_p, N+1), and which obstacles took the slots."""

    P: np.ndarray
    used: tuple[str, ...]
    dropped: tuple[str, ...]
    steer_dir: np.ndarray | None


class PlannerProblem:
    """The NMPC problem (article III) for one config and vehicle; symbolic pieces built lazily, once."""

    def __init__(self, config: PlannerConfig, vehicle: VehicleParams) -> None:
        self.config = config
        self.vehicle = vehicle
        self.N = config.horizon
        self.dt = config.dt_s
        self.K = config.obstacles.slots
        self.layout = ParamLayout(self.K)
        self.np = self.layout.size
        self.pv = vehicle.to_vector()
        self.ng = 3 * self.K + 16
        lim = config.limits
        tilt = np.radians(lim.tilt_max_deg)
        self.u_lb = np.array([-tilt, -tilt, -lim.climb_rate_max_m_s])
        self.u_ub = -self.u_lb
        x_ub = np.full(NX, np.inf)
        x_ub[SWING] = np.radians(lim.swing_angle_max_deg)
        x_ub[SWING_RATE] = lim.swing_rate_max_rad_s
        x_ub[VEL] = lim.speed_max_m_s
        self.x_ub, self.x_lb = x_ub, -x_ub
        ws = config.workspace
        wmin, wmax = np.array(ws.min_enu_m), np.array(ws.max_enu_m)
        r_q, r_l = (vehicle.quad_radius_m, vehicle.payload_radius_m) if ws.body_margin else (0.0, 0.0)
        if np.any(wmax - wmin <= 2 * (max(r_q, r_l) + ws.tracking_margin_m)):
            raise ValueError(f"workspace {ws.min_enu_m}..{ws.max_enu_m} too small for the body radii and margin")
        self.g_lb, self.g_ub = self._bounds(wmin, wmax, r_q + ws.tracking_margin_m, r_l + ws.tracking_margin_m)
        self.g_lb_phys, self.g_ub_phys = self._bounds(wmin, wmax, r_q, r_l)

    def _bounds(self, wmin: np.ndarray, wmax: np.ndarray, r_q: float, r_l: float) -> tuple[np.ndarray, np.ndarray]:
        lb = np.concatenate([np.zeros(3 * self.K), wmin + r_q, np.full(3, -np.inf), wmin + r_l, np.full(3, -np.inf),
                             wmin[:2] + r_l, np.full(2, -np.inf)])
        ub = np.concatenate([np.full(3 * self.K, np.inf), np.full(3, np.inf), wmax - r_q, np.full(3, np.inf),
                             wmax - r_l, np.full(2, np.inf), wmax[:2] - r_l])
        return lb, ub

    # --- symbolic problem pieces -----------------------------------------------------------------
    @cached_property
    def dynamics(self) -> ca.Function:
        """F(x, u, p, pv) -> x_next: one RK2 step of the one model (eq 34) under the stage's external force
        on the quadrotor p[disturbance] (ours: offset-free MPC with the estimator's force estimate)."""
        x, u, pv = ca.SX.sym("x", NX), ca.SX.sym("u", NU), ca.SX.sym("pv", N_PARAMS)
        p = ca.SX.sym("p", self.np)
        w = ca.vertcat(p[self.layout.disturbance], ca.SX.zeros(NW - 3))
        xn = rk2(lambda xx, uu: symbolic_derivative(xx, uu, pv, w), x, u, self.dt)
        return ca.Function("mavp_planner_F", [x, u, p, pv], [xn], ["x", "u", "p", "pv"], ["x_next"])

    def _bodies(self, x: ca.SX, pv: ca.SX) -> tuple[ca.SX, ca.SX]:
        p_q = x[POS]
        p_l = p_q + cable_vector(x[IDX["theta_l_rad"]], x[IDX["phi_l_rad"]], pv[_L_IDX])
        return p_q, p_l

    def _slot(self, p: ca.SX, j: int) -> dict[str, ca.SX]:
        o = self.layout.slot(j)
        return {"c": p[o:o + 3], "ax_o": p[o + 3:o + 6], "ax_c": p[o + 6:o + 9], "ax_e": p[o + 9:o + 12],
                "a": p[o + 12]}

    def _pf_residuals(self, x: ca.SX, p: ca.SX, pv: ca.SX) -> list[ca.SX]:
        L = self.layout
        p_q, p_l = self._bodies(x, pv)
        out = []
        for j in range(self.K):
            s = self._slot(p, j)
            p_c, _ = cable_cpa(p_q, p_l, s["c"], s["ax_e"])
            scale = ca.sqrt(p[L.w_pf] * s["a"])
            out += [scale * ca.fmin(0, quadric(b, s["c"], s["ax_e"])) for b in (p_q, p_l, p_c)]
        return out

    def _common_residuals(self, x: ca.SX, p: ca.SX, pv: ca.SX) -> ca.SX:
        L = self.layout
        v = x[VEL][0:2]
        v_hat = v / ca.sqrt(ca.sumsqr(v) + self.config.steering.speed_eps_m_s**2)
        return ca.vertcat(ca.sqrt(p[L.w_swing]) * x[SWING], *self._pf_residuals(x, p, pv),
                          ca.sqrt(p[L.w_steer]) * (v_hat - p[L.steer_dir]), *self._wall_residuals(x, p, pv))

    def _wall_residuals(self, x: ca.SX, p: ca.SX, pv: ca.SX) -> list[ca.SX]:
        """sqrt(w_wall) min(0, (d - m) / m) for the quadrotor and the payload against each side wall (ours):
        0 farther than m from the wall, 1 on it; the floor and the ceiling have no field."""
        ws = self.config.workspace
        m = ws.wall_field_m
        lo, hi = np.array(ws.min_enu_m[:2]), np.array(ws.max_enu_m[:2])
        out = []
        for b in self._bodies(x, pv):
            d = ca.vertcat(b[0:2] - lo, hi - b[0:2])
            out.append(ca.sqrt(p[self.layout.w_wall]) * ca.fmin(0.0, (d - m) / m))
        return out

    def _nav_error(self, x: ca.SX, p: ca.SX) -> ca.SX:
        """(p_q - p_goal) / max(|p_goal - p_start|, d_min), eq 28's normalised distance; the height error over
        its own normaliser (nav_height_length_m; by default the same one: the thesis)."""
        L = self.layout
        e = x[POS] - p[L.goal]
        return ca.vertcat(ca.sqrt(p[L.nav_scale]) * e[0:2], ca.sqrt(p[L.nav_scale_z]) * e[2])

    @cached_property
    def stage_residual(self) -> ca.Function:
        """r_s(x, u, p_k, pv): stage residuals (eq 29, 31-33)."""
        x, u = ca.SX.sym("x", NX), ca.SX.sym("u", NU)
        p, pv = ca.SX.sym("p", self.np), ca.SX.sym("pv", N_PARAMS)
        L = self.layout
        nav = ca.sqrt(p[L.w_nav_stage]) * self._nav_error(x, p)
        r_in = ca.vertcat(ca.sqrt(p[L.w_in]) * u[0:2], ca.sqrt(p[L.w_in_climb]) * u[2])
        r = ca.vertcat(r_in, self._common_residuals(x, p, pv), nav)
        return ca.Function("mavp_planner_rs", [x, u, p, pv], [r], ["x", "u", "p", "pv"], ["r"])

    @cached_property
    def terminal_residual(self) -> ca.Function:
        """r_t(x, p_N, pv): terminal residuals (eq 28 plus eq 29, 31, 33)."""
        x, p, pv = ca.SX.sym("x", NX), ca.SX.sym("p", self.np), ca.SX.sym("pv", N_PARAMS)
        L = self.layout
        nav = ca.sqrt(p[L.w_nav]) * self._nav_error(x, p)
        r = ca.vertcat(nav, self._common_residuals(x, p, pv))
        return ca.Function("mavp_planner_rt", [x, p, pv], [r], ["x", "p", "pv"], ["r"])

    @cached_property
    def path_constraints(self) -> ca.Function:
        """g(x, s, p_k, pv), bounded by [g_lb, g_ub]: collision (eq 37), workspace (eq 38-39) and swing-envelope
        rows (ours; p_k[envelope] = 0 makes them copies of the quadrotor's x, y rows)."""
        x, s = ca.SX.sym("x", NX), ca.SX.sym("s", NS)
        p, pv = ca.SX.sym("p", self.np), ca.SX.sym("pv", N_PARAMS)
        p_q, p_l = self._bodies(x, pv)
        rows = []
        for j in range(self.K):
            sl = self._slot(p, j)
            p_c, _ = cable_cpa(p_q, p_l, sl["c"], sl["ax_c"])
            for b, ax in ((p_q, sl["ax_o"]), (p_l, sl["ax_o"]), (p_c, sl["ax_c"])):
                rows.append(sl["a"] * quadric(b, sl["c"], ax) + (1 - sl["a"]) + s[0])
        reach = p[self.layout.envelope] * self._swing_reach(x, pv)
        g = ca.vertcat(*rows, p_q + s[1], p_q - s[1], p_l + s[2], p_l - s[2],
                       p_q[0:2] - reach + s[2], p_q[0:2] + reach - s[2])
        return ca.Function("mavp_planner_g", [x, s, p, pv], [g], ["x", "s", "p", "pv"], ["g"])

    @staticmethod
    def _swing_reach(x: ca.SX, pv: ca.SX) -> ca.SX:
        """[x, y] reach [m] of the payload from the quadrotor in a free swing from state x (ours): each angle
        (phi_l swings along x, theta_l along y) as a linear pendulum of amplitude A = sqrt(angle^2 + (l / g)
        rate^2), its reach l sin(min(A, pi / 2)); ENVELOPE_EPS under the root keeps it smooth at rest (and
        adds at most l sin(ENVELOPE_EPS) = 0.8 mm)."""
        l, g = pv[_L_IDX], pv[_G_IDX]
        pairs = ((x[IDX["phi_l_rad"]], x[IDX["phi_l_dot_rad_s"]]), (x[IDX["theta_l_rad"]], x[IDX["theta_l_dot_rad_s"]]))
        amp = [ca.sqrt(a**2 + l / g * a_dot**2 + ENVELOPE_EPS**2) for a, a_dot in pairs]  # errs outward
        return l * ca.sin(ca.fmin(ca.vertcat(*amp), np.pi / 2))

    @cached_property
    def swing_reach(self) -> ca.Function:
        """reach(x, pv) -> [x, y] [m]: the payload's free-swing reach from the quadrotor (the envelope rows')."""
        x, pv = ca.SX.sym("x", NX), ca.SX.sym("pv", N_PARAMS)
        return ca.Function("mavp_planner_reach", [x, pv], [self._swing_reach(x, pv)])

    @cached_property
    def payload(self) -> ca.Function:
        x, pv = ca.SX.sym("x", NX), ca.SX.sym("pv", N_PARAMS)
        return ca.Function("mavp_planner_pl", [x, pv], [self._bodies(x, pv)[1]])

    def slack_price(self, p: ca.SX | ca.MX) -> ca.SX | ca.MX:
        """The linear price (NS,) of [s_c, s_q, s_l] in a stage's parameters p: w_slack [1, f_w, f_w]."""
        L = self.layout
        return p[L.w_slack] * ca.vertcat(1.0, p[L.wall_slack], p[L.wall_slack])

    @cached_property
    def objective(self) -> ca.Function:
        """J(X (16, N+1), U (3, N), S (3, N+1), P (n_p, N+1), pv): the objective (eq 26), mapped."""
        N = self.N
        X, U = ca.MX.sym("X", NX, N + 1), ca.MX.sym("U", NU, N)
        S, P, pv = ca.MX.sym("S", NS, N + 1), ca.MX.sym("P", self.np, N + 1), ca.MX.sym("pv", N_PARAMS)
        rs = self.stage_residual.map(N)(X[:, :N], U, P[:, :N], pv)
        rt = self.terminal_residual(X[:, N], P[:, N], pv)
        J = ca.sumsqr(rs) + ca.sumsqr(rt) + ca.dot(self.slack_price(P[:, 0]), ca.sum2(S[:, 1:]))
        return ca.Function("mavp_planner_J", [X, U, S, P, pv], [J], ["X", "U", "S", "P", "pv"], ["J"])

    @cached_property
    def assess(self) -> ca.Function:
        """(x0, U, X_it, P, pv) -> (X, G, J0, defect, PL), one call per solve:

        X the rollout of U through F from x0 (a dynamically exact plan), G its path-constraint values at
        zero slack (n_g, N+1; column 0 is the measured state), J0 its objective without the slack term,
        ``defect`` the largest |x_{k+1} - F(x_k, u_k)| of a method's (lifted) iterate X_it, PL the
        payload positions (3, N+1) of X."""
        N = self.N
        x0, U, Xi = ca.MX.sym("x0", NX), ca.MX.sym("U", NU, N), ca.MX.sym("X_it", NX, N + 1)
        P, pv = ca.MX.sym("P", self.np, N + 1), ca.MX.sym("pv", N_PARAMS)
        X = ca.horzcat(x0, self.dynamics.mapaccum(N)(x0, U, P[:, :N], pv))
        G = self.path_constraints.map(N + 1)(X, ca.MX.zeros(NS, N + 1), P, pv)
        J0 = self.objective(X, U, ca.MX.zeros(NS, N + 1), P, pv)
        defect = ca.mmax(ca.fabs(Xi[:, 1:] - self.dynamics.map(N)(Xi[:, :N], U, P[:, :N], pv)))
        PL = self.payload.map(N + 1)(X, pv)
        return ca.Function("mavp_planner_assess", [x0, U, Xi, P, pv], [X, G, J0, defect, PL],
                           ["x0", "U", "X_it", "P", "pv"], ["X", "G", "J0", "defect", "PL"])

    # --- numeric helpers -------------------------------------------------------------------------
    def slack_from_g(self, G: np.ndarray, physical: bool = False) -> np.ndarray:
        """The least slacks [s_c, s_q, s_l] (3, n) that make constraint columns G (n_g, n) hold; ``physical``:
        against the workspace without the tracking margin (the measured state's test, III-A.2)."""
        K3 = 3 * self.K
        s_c = np.maximum(0.0, -np.min(G[:K3], axis=0)) if self.K else np.zeros(G.shape[1])
        g_lb, g_ub = (self.g_lb_phys, self.g_ub_phys) if physical else (self.g_lb, self.g_ub)
        lo, hi = g_lb[K3:, None], g_ub[K3:, None]
        with np.errstate(invalid="ignore"):
            viol = np.maximum(np.nan_to_num(lo - G[K3:], neginf=0.0), np.nan_to_num(G[K3:] - hi, neginf=0.0))
        return np.stack([s_c, np.maximum(0.0, viol[:6].max(axis=0)), np.maximum(0.0, viol[6:].max(axis=0))])

    def stage0_slack(self, x0: np.ndarray, P: np.ndarray) -> np.ndarray:
        """[s_c, s_q, s_l] the measured state needs: > 0 means a physical violation (III-A.2)."""
        g = np.asarray(self.path_constraints(x0, np.zeros(NS), P[:, 0], self.pv), float)
        return self.slack_from_g(g, physical=True)[:, 0]

    def state_bound_violation(self, x: np.ndarray) -> float:
        """How far a state lies outside the state bounds (eq 35), 0 inside."""
        return float(max(0.0, np.max(self.x_lb - x), np.max(x - self.x_ub)))

    def blocks_height(self, center_z_m: float, semi_axis_z_m: float) -> bool:
        """Whether an obstacle's S_o spans the room's height for the whole system. Passing over needs the
        payload above its top: with the cable swung to the planner's own swing limit A
        (``limits.swing_angle_max_deg``) the payload hangs l cos(A) below the quadrotor, so
        top >= z_max - l cos(A) forbids it. A swung load is how the thesis' agile pass goes over a high bar
        (VI-A); at rest (l below) a 0.95 m bar under a 1.8 m ceiling would count as a wall, and its cylinder
        (``obstacles.planar_collision``) made the pass impossible by construction. Passing under needs the
        quadrotor below its bottom, forbidden by bottom <= z_min + l."""
        z_lo, z_hi = self.config.workspace.min_enu_m[2], self.config.workspace.max_enu_m[2]
        l_c = self.vehicle.cable_length_m
        hang = l_c * float(np.cos(np.radians(self.config.limits.swing_angle_max_deg)))
        return center_z_m + semi_axis_z_m >= z_hi - hang and center_z_m - semi_axis_z_m <= z_lo + l_c

    def predict(self, ob: ObstacleEstimate, t: np.ndarray) -> np.ndarray:
        """Predicted centres (3, len(t)): constant velocity (III-C.5); with ``obstacles.reflect_at_walls``
        reflected elastically where the obstacle's footprint meets a workspace wall (people stay in the
        room: a person walking at a wall comes back instead of vanishing through it).

        A centre inside the workspace but nearer a wall than the footprint allows is an estimate's error, taken
        as at the wall: the people tracker coasts on the old velocity for up to 0.1 s when a person turns back
        (it gates the first measurements out as outliers), past the wall; predicted through it, the person
        vanished for those periods and came back 0.9 s before a contact (8 movers, mismatch, seed 10)."""
        c = ob.center_enu_m[:, None] + ob.vel_enu_m_s[:, None] * t[None, :]
        if not self.config.obstacles.reflect_at_walls:
            return c
        ws = self.config.workspace
        for i in range(2):  # horizontal walls only
            lo = ws.min_enu_m[i] + 0.5 * ob.size_m[i]
            hi = ws.max_enu_m[i] - 0.5 * ob.size_m[i]
            x0 = float(ob.center_enu_m[i])
            if hi <= lo or not ws.min_enu_m[i] <= x0 <= ws.max_enu_m[i] or ob.vel_enu_m_s[i] == 0.0:
                continue  # no room to move in, or outside the workspace (e.g. a pole in a wall): as predicted
            span = hi - lo
            u = np.mod(min(max(x0, lo), hi) + ob.vel_enu_m_s[i] * t - lo, 2 * span)  # unfolded, period 2 span
            c[i] = lo + np.where(u <= span, u, 2 * span - u)
        return c

    @cached_property
    def _weights(self) -> dict[str, float]:
        return self.config.weights.model_dump()  # the config is frozen

    def select(self, p_q: np.ndarray, obstacles: Sequence[ObstacleEstimate]
               ) -> tuple[list[ObstacleEstimate], tuple[str, ...]]:
        """The obstacles the slots take from quadrotor position p_q: those within the detection range
        (III-C.5), the nearest ``slots`` of them in name order (a slot keeps its obstacle between solves),
        and the names of the rest in range (dropped)."""
        dist = [(float(np.linalg.norm(o.center_enu_m - p_q)), o) for o in obstacles]  # one norm each
        in_range = sorted((t for t in dist if t[0] <= self.config.obstacles.detection_range_m), key=lambda t: t[0])
        kept = sorted((o for _, o in in_range[:self.K]), key=lambda o: o.name)
        return kept, tuple(o.name for _, o in in_range[self.K:])

    def closing_distance_m(self, x0: np.ndarray, ob: ObstacleEstimate) -> float:
        """v_c^2 / (2 g tan(tilt_max)) [m]: the distance in which the tilt limit's horizontal deceleration
        cancels the measured closing speed v_c >= 0 of the quadrotor (state x0) on obstacle ``ob``: the
        relative horizontal velocity along the line from the quadrotor to the obstacle's centre (0 when
        they part, or when the quadrotor is at the centre)."""
        x0 = np.asarray(x0, float)
        r = (ob.center_enu_m - x0[POS])[0:2]
        dist = float(np.linalg.norm(r))
        if dist < 1e-6:
            return 0.0
        v_c = float(np.dot(x0[VEL][0:2] - ob.vel_enu_m_s[0:2], r / dist))
        if v_c <= 0.0:
            return 0.0
        decel = float(self.pv[_G_IDX]) * float(np.tan(np.radians(self.config.limits.tilt_max_deg)))
        return v_c * v_c / (2.0 * decel)

    def parameters(self, x0: np.ndarray, goal_enu_m: Vec3, start_enu_m: Vec3,
                   obstacles: Sequence[ObstacleEstimate], weights: dict[str, float] | None = None,
                   disturbance_n: Sequence[float] | np.ndarray | None = None) -> StageParameters:
        """Stage parameters P (n_p, N+1): goal, normaliser, weights, steering, predicted obstacles, and the
        external force on the quadrotor (held over the horizon, clipped to ``limits.disturbance_max_n``).

        Obstacles farther than the detection range from p_q are dropped (III-C.5); of the rest the
        nearest ``slots`` are kept (in name order, so a slot keeps its obstacle between solves). Each is
        predicted at constant velocity, c_k = c + v k dt.
        """
        cfg, L, N = self.config, self.layout, self.N
        w = dict(self._weights)
        if weights:
            w.update(weights)
        p_q = np.asarray(x0, float)[POS]
        goal = np.asarray(goal_enu_m, float)
        start = np.asarray(start_enu_m, float)
        P = np.zeros((self.np, N + 1))
        P[L.goal] = goal[:, None]
        origin = p_q if cfg.nav_scale_from == "horizon" else start
        P[L.nav_scale] = 1.0 / max(float(np.linalg.norm(goal - origin)), cfg.nav_min_distance_m) ** 2
        h = cfg.nav_height_length_m
        P[L.nav_scale_z] = P[L.nav_scale] if h is None else np.maximum(P[L.nav_scale], 1.0 / h ** 2)
        P[L.w_nav], P[L.w_in], P[L.w_pf] = w["navigation"], w["inputs"], w["potential_field"]
        P[L.w_swing], P[L.w_slack], P[L.w_nav_stage] = w["swing"], w["slack"], w["navigation_stage"]
        P[L.wall_slack] = w["wall_slack"]
        P[L.w_in_climb] = w["inputs"] if w["climb_input"] is None else w["climb_input"]
        if disturbance_n is not None:
            d = np.asarray(disturbance_n, float).ravel()
            if d.size != 3 or not np.all(np.isfinite(d)):
                raise ValueError(f"disturbance_n must be 3 finite numbers [N], got {disturbance_n}")
            lim = cfg.limits.disturbance_max_n
            P[L.disturbance] = np.clip(d, -lim, lim)[:, None]
        oc = cfg.obstacles
        kept, dropped = self.select(p_q, obstacles)
        P[L.w_wall] = w["wall_field"] if any(o.kind != "static" for o in kept) else 0.0  # people about only
        P[L.envelope, N] = 1.0 if cfg.workspace.swing_envelope else 0.0  # a terminal set: the last stage only
        t = np.arange(N + 1) * self.dt
        axes_e = []
        for j in range(self.K):
            o0 = L.slot(j)
            if j < len(kept):
                ob = kept[j]
                P[o0:o0 + 3] = self.predict(ob, t)
                ax_o = ellipsoid_axes_from_cuboid(ob.size_m, oc.buffer_for(ob.kind))
                P[o0 + 3:o0 + 6] = ax_o[:, None]
                P[o0 + 6:o0 + 9] = ellipsoid_axes_from_cuboid(ob.size_m, oc.cable_buffer_m)[:, None]
                ax_e = ellipsoid_axes_from_cuboid(ob.size_m, oc.expanded_for(ob.kind))
                P[o0 + 9:o0 + 12] = ax_e[:, None]
                if self.blocks_height(ob.center_enu_m[2], ax_o[2]):
                    if oc.planar_field:
                        P[o0 + 11] = PLANAR_AXIS_M
                    if oc.planar_collision:  # the cylinder around S_o (and the cable's S_o)
                        P[o0 + 5] = PLANAR_AXIS_M
                        P[o0 + 8] = PLANAR_AXIS_M
                if oc.moving_growth_m_s > 0 and float(np.linalg.norm(ob.vel_enu_m_s)) > oc.moving_speed_m_s:
                    grow = np.minimum(oc.moving_growth_m_s * t, oc.moving_growth_cap_m)
                    P[o0 + 3:o0 + 5] += grow[None, :]  # S_o, horizontal semi-axes
                    P[o0 + 6:o0 + 8] += grow[None, :]  # the cable's S_o
                if ob.kind != "static" and (oc.closing_field_cap_m > 0 or oc.closing_collision_cap_m > 0):
                    reach = self.closing_distance_m(x0, ob)
                    P[o0 + 9:o0 + 11] += min(reach, oc.closing_field_cap_m)      # S_e, horizontal semi-axes
                    P[o0 + 3:o0 + 5] += min(reach, oc.closing_collision_cap_m)   # S_o
                    P[o0 + 6:o0 + 8] += min(reach, oc.closing_collision_cap_m)   # the cable's S_o
                P[o0 + 12] = 1.0
                axes_e.append(ax_e)
            else:
                P[o0:o0 + 3] = PARKED_CENTER[:, None]
                P[o0 + 3:o0 + 12] = 1.0
                P[o0 + 12] = 0.0
        steer = None
        if cfg.steering.enabled and w["steering"] > 0:
            steer = steering_direction(p_q, goal, [o.center_enu_m for o in kept], axes_e,
                                       cfg.steering.directions, cfg.steering.range_m)
        if steer is not None:
            P[L.w_steer] = w["steering"]
            P[L.steer_dir] = steer[:, None]
        return StageParameters(P=P, used=tuple(o.name for o in kept), dropped=dropped, steer_dir=steer)
