"""The simulated airframe with its payload: the one model, integrated finer than any planner.

Truth lives here and nowhere else; the onboard side sees it only through emulated sensors.

Contract used by the autopilot emulation and the bridge loop:

* ``Plant(vehicle, fidelity=None, seed=0, x0=None, yaw_rad=0.0)``; ``fidelity`` is a
  :class:`sim_bridge.fidelity.FidelityConfig` (None: every effect off), ``seed`` seeds the gusts.
* ``plant.step(u, dt, disturbance=None)``: advance ``dt`` seconds with the input u = [pitch_cmd_rad,
  roll_cmd_rad, climb_rate_cmd_m_s] (ENU convention of the model) held, in RK4 substeps of at most
  ``fidelity.max_substep_s`` (<= 5 ms). ``disturbance`` is an extra external force [quad (3), payload (3)],
  ENU newtons, added to the wind and rotor wash.
* ``plant.x`` (16,) true model state (a copy), ``plant.t_s`` simulated time [s]
* ``plant.pos_enu_m``, ``plant.vel_enu_m_s``, ``plant.payload_pos_enu_m``, ``plant.payload_vel_enu_m_s``,
  ``plant.attitude_rad`` (roll, pitch, yaw) of the airframe, ``plant.q_wxyz_body_to_enu``,
  ``plant.on_ground``, ``plant.cable_taut``, ``plant.wind_enu_m_s``, ``plant.last_disturbance_n``.
* ``plant.motors_on`` (bool, default True): the autopilot emulation clears it when disarmed.
* ``plant.applied_input`` (the command being executed after the lag), ``plant.cable_tension_n`` (slack
  mode), ``plant.set_payload(pos, vel)`` (slack mode), ``plant.substeps_taken``, ``plant.last_substep_s``.
* ``plant.vehicle`` is the *true* vehicle (parameter errors applied), ``plant.nominal_vehicle`` the one
  passed in (what the planner believes).

Physics (all effects off by default, see :class:`~sim_bridge.fidelity.FidelityConfig`):

* **Integration.** Classic RK4 of the one model x' = f(x, u, p, w) (article eq 15, via
  :func:`onboard.model.integrators.step_function`), u and w held over each substep.
* **Actuation lag** L: a pure delay. A command given at t is executed from t + L; before the first
  command has come through, the input is zero (hover). Integration intervals are split at the switch
  times, so the delay is exact for piecewise-constant commands.
* **Parameter error**: the plant simulates ``vehicle.replace(...)`` with scaled m_l, l, k_Dq and k_Dl.
* **Wind** v_w = v_mean + g(t), g an Ornstein-Uhlenbeck gust per ENU axis (stationary std sigma,
  correlation time tau), exact discretisation g+ = a g + sigma sqrt(1 - a^2) n, a = exp(-h/tau).
  The wind adds to the model's still-air drag the difference between drag in moving and in still air,
  so a zero wind changes nothing: on the quadrotor (eq 4, linear) f_q = k_Dq (v_w - v_q) - (-k_Dq v_q)
  = k_Dq v_w, exact; on the payload (quadratic, eq 5-6) f_l = k_Dl (|v_w - v_l| (v_w - v_l) + |v_l| v_l).
  Both enter through the model's disturbance input w = [f_q, f_l]. (The model's own payload drag acts on
  the swing, relative to the quadrotor; its absolute still-air drag is lumped into k_Dq. So the payload
  term is an increment, and the system drifts slightly faster than the wind, by k_Dl |v_w|^2 / k_Dq:
  0.6 % at 1 m/s for the Bebop 2.)
* **Climb loop** (``climb_loop_rejection_tau_s``, 0.5 s): ArduCopter's climb-rate command is the setpoint
  of a vertical-velocity PID, which rejects vertical disturbances; the identified climb model (eq 7-4) has
  no such feedback (a steady vertical force f makes it drift at f / k_Dq whatever is commanded). While
  airborne with the motors on, the sum of the vertical external forces on both bodies, low-passed with this
  time constant, is cancelled on the quadrotor (the integrator's action). None: off.
* **Rotor wash**: a constant downward force ``rotor_wash_force_n`` on the payload while the motors run.
* **Slack cable** (``slack_cable``): the payload is a free point mass m_l attached to the quadrotor
  (point mass m_q) by a spring-damper that only pulls: with r = p_l - p_q, d = |r|, n = r/d,
  T = max(0, k (d - l) + c n.(v_l - v_q)) if d > l else 0. The quadrotor feels F_u (eq 3, from the
  model's own :func:`~onboard.model.dynamics.input_model` and
  :func:`~onboard.model.dynamics.control_force`) + T n - k_Dq v_q - m_q g e_z + f_q; the payload
  -T n - k_Dl |v_rel| v_rel - m_l g e_z + f_l, v_rel = v_l - v_q (the relative drag mirrors eq 6's swing
  drag k_Dl l^3 w|w|). Substeps shrink so that omega h <= 0.3, omega = sqrt(k / m_red).
  ``plant.x`` is then reconstructed from the positions (report eq 6-15/6-16).
* **Floor** at z = 0: the airframe cannot sink below it (its horizontal velocity is then zero and a
  downward one is removed; standing on it, it does not slide); a payload that would is lying on it
  (rigid mode: swing held at rest; slack mode: its horizontal and downward velocity are removed).
* **Motors off**: the control force is cancelled exactly (input-model states and u set to zero, so
  F_u = [0, 0, m g], and w_q gets -m g e_z): airborne the vehicle falls, on the ground it rests.
* **Ground idle** (motors on, standing on the floor, a climb command <= 0, as the autopilot holds it while
  landed): thrust at spin-min, treated as motors off, so the input model rests instead of winding up against
  the floor, and a take-off after any idle starts as one right after arming (ArduCopter relaxes its
  controllers while landed).

Orientation: the model's pitch and roll tilt the thrust about the ENU y and x axes (eq 3: pitch > 0
accelerates +x, roll > 0 gives F_y = -m g tan(roll)). ``R = R_x(roll) R_y(pitch) R_z(yaw)`` (body FLU ->
ENU) makes the thrust axis R e_z parallel to F_u = [m g tan(pitch)/cos(roll), -m g tan(roll), m g] for
any yaw; the model has no yaw dynamics and yaw is held at ``plant.yaw_rad``.
"""

from __future__ import annotations

import math
from collections import deque
from functools import lru_cache

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from mavp.frames import quat_multiply
from onboard.model import NU, NW, NX, VehicleParams, payload_position, swing_from_positions
from onboard.model.dynamics import casadi_functions, control_force, input_model
from onboard.model.integrators import rk4, step_function
from onboard.model.kinematics import cable_vector
from onboard.model.layout import IDX, POS, SWING, SWING_RATE, VEL, XC
from onboard.model.params import N_PARAMS, PARAM_NAMES
from sim_bridge.fidelity import FidelityConfig

_P = {name: i for i, name in enumerate(PARAM_NAMES)}
NS = 18  # slack-mode state: [x_c (6), p_q (3), v_q (3), p_l (3), v_l (3)]
S_XC, S_PQ, S_VQ, S_PL, S_VL = slice(0, 6), slice(6, 9), slice(9, 12), slice(12, 15), slice(15, 18)
_TIME_EPS = 1e-9


class PlantInputError(ValueError):
    """An input, step length or state handed to the plant is malformed."""


# --- quaternions (w, x, y, z), Hamilton product -----------------------------------------------------
def quat_from_rotvec(v: np.ndarray) -> np.ndarray:
    """exp of a rotation vector [rad] as a unit quaternion (w, x, y, z)."""
    v = np.asarray(v, float)
    ang = float(np.linalg.norm(v))
    if ang < 1e-12:
        return np.array([1.0, *(0.5 * v)]) / math.sqrt(1.0 + 0.25 * ang * ang)
    return np.array([math.cos(ang / 2), *(math.sin(ang / 2) * v / ang)])


def quat_rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """R(q) v for a unit quaternion (w, x, y, z)."""
    qv = np.array([0.0, *np.asarray(v, float)])
    conj = np.array([q[0], -q[1], -q[2], -q[3]])
    return quat_multiply(quat_multiply(q, qv), conj)[1:]


def body_to_enu_quaternion(roll_rad: float, pitch_rad: float, yaw_rad: float) -> np.ndarray:
    """q (w, x, y, z) of R = R_x(roll) R_y(pitch) R_z(yaw), body FLU -> ENU, for the model's angles."""
    qx = quat_from_rotvec(np.array([roll_rad, 0.0, 0.0]))
    qy = quat_from_rotvec(np.array([0.0, pitch_rad, 0.0]))
    qz = quat_from_rotvec(np.array([0.0, 0.0, yaw_rad]))
    return quat_multiply(quat_multiply(qx, qy), qz)


# --- CasADi pieces built once from the model's own functions ----------------------------------------
@lru_cache(maxsize=1)
def _cable_jacobian() -> ca.Function:
    """J(theta_l, phi_l, l) = d r_ql / d(theta_l, phi_l) of eq 10, by automatic differentiation."""
    th, ph, ell = ca.SX.sym("th"), ca.SX.sym("ph"), ca.SX.sym("l")
    r = cable_vector(th, ph, ell)
    return ca.Function("mavp_cable_jacobian", [th, ph, ell], [ca.jacobian(r, ca.vertcat(th, ph))])


def _slack_derivative(s: ca.SX, u: ca.SX, p: ca.SX, w: ca.SX, kc: ca.SX) -> ca.SX:
    io = input_model(s[S_XC], u, p)
    f_u = control_force(io["pitch_rad"], io["roll_rad"], io["vert_acc_m_s2"], io["climb_rate_m_s"], p)
    mq, ml, ell, g = p[_P["m_q"]], p[_P["m_l"]], p[_P["l"]], p[_P["g"]]
    k_dq, k_dl = p[_P["k_Dq"]], p[_P["k_Dl"]]
    pq, vq, pl, vl = s[S_PQ], s[S_VQ], s[S_PL], s[S_VL]
    r = pl - pq
    d = ca.sqrt(ca.dot(r, r) + 1e-12)
    n = r / d
    v_rel = vl - vq
    tension = ca.if_else(d > ell, ca.fmax(0, kc[0] * (d - ell) + kc[1] * ca.dot(n, v_rel)), 0)
    gvec = ca.vertcat(0, 0, g)
    a_q = (f_u + w[0:3] + tension * n - k_dq * vq) / mq - gvec
    a_l = (w[3:6] - tension * n - k_dl * ca.norm_2(v_rel) * v_rel) / ml - gvec
    return ca.vertcat(io["xc_dot"], vq, a_q, vl, a_l)


@lru_cache(maxsize=1)
def slack_functions() -> dict[str, ca.Function]:
    """``step(s, u, p, w, kc, h)`` (one RK4 step) and ``tension(s, p, kc)`` of the slack-cable mode."""
    s, u, p = ca.SX.sym("s", NS), ca.SX.sym("u", NU), ca.SX.sym("p", N_PARAMS)
    w, kc, h = ca.SX.sym("w", NW), ca.SX.sym("kc", 2), ca.SX.sym("h")
    s_next = rk4(lambda ss, uu: _slack_derivative(ss, uu, p, w, kc), s, u, h)
    r = s[S_PL] - s[S_PQ]
    d = ca.norm_2(r)
    n = r / (d + 1e-12)
    t = ca.if_else(d > p[_P["l"]],
                   ca.fmax(0, kc[0] * (d - p[_P["l"]]) + kc[1] * ca.dot(n, s[S_VL] - s[S_VQ])), 0)
    return {"step": ca.Function("mavp_slack_step", [s, u, p, w, kc, h], [s_next]),
            "tension": ca.Function("mavp_slack_tension", [s, p, kc], [t])}


class Plant:
    """Ground-truth simulation of the quadrotor-payload system with a floor at z = 0."""

    def __init__(self, vehicle: VehicleParams, fidelity: FidelityConfig | None = None, seed: int = 0,
                 x0: np.ndarray | None = None, yaw_rad: float = 0.0) -> None:
        self.nominal_vehicle = vehicle
        self.fidelity = fidelity or FidelityConfig()
        self.vehicle = self.fidelity.true_vehicle(vehicle)
        self._p = self.vehicle.to_vector()
        self._rng = np.random.default_rng(seed)
        self.t_s = 0.0
        self.yaw_rad = float(yaw_rad)
        self.motors_on = True
        self.substeps_taken = 0
        self.last_substep_s = 0.0
        self._u_applied = np.zeros(NU)
        self._commands: deque[tuple[float, np.ndarray]] = deque()
        f = self.fidelity
        self._gust = (self._rng.normal(0.0, f.wind_gust_std_m_s, 3) if f.wind_gust_std_m_s > 0
                      else np.zeros(3))
        self.wind_enu_m_s = f.wind_mean + self._gust
        self._fz_rejected = 0.0  # vertical force the climb loop cancels (fidelity.climb_loop_rejection_tau_s)
        self.last_disturbance_n = np.zeros(NW)
        self._kc = np.array([f.cable_stiffness_n_m, f.cable_damping_n_s_m])
        self._slack = f.slack_cable
        self._x = np.zeros(NX)
        self._s = np.zeros(NS)
        self.x = np.zeros(NX) if x0 is None else x0
        self._apply_floor()

    # --- truth accessors -------------------------------------------------------------------------
    @property
    def x(self) -> np.ndarray:
        """The true state (16,) in the model's layout (slack mode: reconstructed from the positions)."""
        if not self._slack:
            return self._x.copy()
        s = self._s
        theta, phi, d = swing_from_positions(s[S_PQ], s[S_PL])
        J = np.asarray(_cable_jacobian()(float(theta), float(phi), max(float(d), 1e-6)), float)
        rates = np.linalg.lstsq(J, s[S_VL] - s[S_VQ], rcond=None)[0]
        x = np.zeros(NX)
        x[XC], x[POS], x[VEL] = s[S_XC], s[S_PQ], s[S_VQ]
        x[SWING] = (float(theta), float(phi))
        x[SWING_RATE] = rates
        return x

    @x.setter
    def x(self, value: np.ndarray) -> None:
        x = np.asarray(value, float).ravel()
        if x.size != NX or not np.all(np.isfinite(x)):
            raise PlantInputError(f"state must be {NX} finite numbers, got {x}")
        self._x = x.copy()
        if self._slack:
            s = np.zeros(NS)
            s[S_XC], s[S_PQ], s[S_VQ] = x[XC], x[POS], x[VEL]
            s[S_PL] = payload_position(x, self.vehicle)
            s[S_VL] = x[VEL] + self._jac(x) @ x[SWING_RATE]
            self._s = s

    def _jac(self, x: np.ndarray) -> np.ndarray:
        return np.asarray(_cable_jacobian()(x[IDX["theta_l_rad"]], x[IDX["phi_l_rad"]],
                                            self.vehicle.cable_length_m), float)

    @property
    def pos_enu_m(self) -> np.ndarray:
        return (self._s[S_PQ] if self._slack else self._x[POS]).copy()

    @property
    def vel_enu_m_s(self) -> np.ndarray:
        return (self._s[S_VQ] if self._slack else self._x[VEL]).copy()

    @property
    def payload_pos_enu_m(self) -> np.ndarray:
        if self._slack:
            return self._s[S_PL].copy()
        p = payload_position(self._x, self.vehicle)
        p[2] = max(p[2], 0.0)  # a payload below the floor rests on it (slack cable)
        return p

    @property
    def payload_vel_enu_m_s(self) -> np.ndarray:
        if self._slack:
            return self._s[S_VL].copy()
        if self._payload_on_floor():
            return np.zeros(3)
        return self._x[VEL] + self._jac(self._x) @ self._x[SWING_RATE]

    @property
    def cable_taut(self) -> bool:
        """Slack mode: the cable is stretched (pulls); rigid mode: the payload is not lying on the floor."""
        if self._slack:
            d = np.linalg.norm(self._s[S_PL] - self._s[S_PQ])
            return bool(d > self.vehicle.cable_length_m)
        return not self._payload_on_floor()

    @property
    def cable_tension_n(self) -> float:
        """Slack mode: the spring-damper's pull [N]; rigid mode: NaN (a constraint force, not computed)."""
        if not self._slack:
            return float("nan")
        return float(slack_functions()["tension"](self._s, self._p, self._kc))

    @property
    def attitude_rad(self) -> tuple[float, float, float]:
        """(roll, pitch, yaw) of the airframe, ENU/FLU convention of the model (pitch > 0 accelerates +x)."""
        xc = self._s[S_XC] if self._slack else self._x[XC]
        x = np.zeros(NX)
        x[XC] = xc
        o = np.asarray(casadi_functions()["outputs"](x, np.zeros(NU), self._p), float).ravel()
        return float(o[1]), float(o[0]), self.yaw_rad

    @property
    def q_wxyz_body_to_enu(self) -> np.ndarray:
        return body_to_enu_quaternion(*self.attitude_rad)

    @property
    def on_ground(self) -> bool:
        return bool(self.pos_enu_m[2] <= 1e-3)

    def _payload_on_floor(self) -> bool:
        x = self._x
        return bool(x[IDX["z_q_m"]] < self.vehicle.cable_length_m
                    and payload_position(x, self.vehicle)[2] <= 1e-9)

    # --- integration -----------------------------------------------------------------------------
    def step(self, u: np.ndarray, dt: float, disturbance: np.ndarray | None = None) -> None:
        """Advance ``dt`` s; ``u`` is commanded now and executed ``actuation_lag_s`` later."""
        u = np.asarray(u, float).ravel()
        if u.size != NU or not np.all(np.isfinite(u)):
            raise PlantInputError(f"input u must be {NU} finite numbers, got {u}")
        if not (math.isfinite(dt) and dt > 0):
            raise PlantInputError(f"dt must be a positive finite number of seconds, got {dt}")
        w_extra = np.zeros(NW) if disturbance is None else np.asarray(disturbance, float).ravel()
        if w_extra.size != NW or not np.all(np.isfinite(w_extra)):
            raise PlantInputError(f"disturbance must be {NW} finite numbers, got {w_extra}")
        self._commands.append((self.t_s + self.fidelity.actuation_lag_s, u.copy()))
        t_end = self.t_s + dt
        while self.t_s < t_end - _TIME_EPS:
            while self._commands and self._commands[0][0] <= self.t_s + _TIME_EPS:
                self._u_applied = self._commands.popleft()[1]
            t_next = min(t_end, self._commands[0][0]) if self._commands else t_end
            self._integrate(self._u_applied, t_next - self.t_s, w_extra)
        self.t_s = t_end

    def set_payload(self, pos_enu_m: ArrayLike, vel_enu_m_s: ArrayLike = (0.0, 0.0, 0.0)) -> None:
        """Slack mode only: put the free payload anywhere (e.g. lying on the floor, or thrown)."""
        if not self._slack:
            raise PlantInputError("set_payload needs slack_cable: the rigid model fixes |p_l - p_q| = l")
        pos, vel = np.asarray(pos_enu_m, float).ravel(), np.asarray(vel_enu_m_s, float).ravel()
        if pos.size != 3 or vel.size != 3 or not np.all(np.isfinite(np.r_[pos, vel])):
            raise PlantInputError(f"payload position and velocity must be 3 finite numbers each: {pos}, {vel}")
        self._s[S_PL], self._s[S_VL] = pos, vel
        self._apply_floor()

    @property
    def applied_input(self) -> np.ndarray:
        """The input being executed now (the command of ``actuation_lag_s`` ago)."""
        return self._u_applied.copy()

    def _max_substep(self) -> float:
        h = self.fidelity.max_substep_s
        if self._slack:
            mq, ml = self.vehicle.mass_quad_kg, self.vehicle.mass_payload_kg
            m_red = mq * ml / (mq + ml)
            h = min(h, 0.3 / math.sqrt(self._kc[0] / m_red))
            if self._kc[1] > 0:
                h = min(h, 0.5 * m_red / self._kc[1])
        return h

    def _integrate(self, u: np.ndarray, span: float, w_extra: np.ndarray) -> None:
        n = max(1, math.ceil(span / self._max_substep() - 1e-9))
        h = span / n
        step_rk4 = slack_functions()["step"] if self._slack else step_function("rk4")
        tau = self.fidelity.climb_loop_rejection_tau_s
        for _ in range(n):
            w = self._disturbance(h) + w_extra
            if tau is not None and self.motors_on and not self.on_ground:
                a = math.exp(-h / tau)  # the climb loop's integrator, first order, exact for held w
                self._fz_rejected = a * self._fz_rejected + (1.0 - a) * float(w[2] + w[5])
                w[2] -= self._fz_rejected
            else:
                self._fz_rejected = 0.0
            uu = u
            # ground idle (module docstring): wound up against the floor, the input model made a take-off
            # after 2.5 s of idle rise to 1.27 m instead of 1.08 m
            if not self.motors_on or (self.on_ground and u[2] <= 0.0):
                uu = np.zeros(NU)
                self._set_xc(np.zeros(6))
                w[2] -= self.vehicle.mass_total_kg * self.vehicle.gravity_m_s2
            self.last_disturbance_n = w
            grounded, xy = self.on_ground, self.pos_enu_m[:2]
            if self._slack:
                self._s = np.asarray(step_rk4(self._s, uu, self._p, w, self._kc, h), float).ravel()
            else:
                self._x = np.asarray(step_rk4(self._x, uu, self._p, w, h), float).ravel()
            self.t_s += h
            self.substeps_taken += 1
            self.last_substep_s = h
            self._apply_floor()
            if grounded and self.on_ground:  # friction: a vehicle standing on the floor does not slide
                (self._s[S_PQ] if self._slack else self._x[POS])[:2] = xy

    def _set_xc(self, xc: np.ndarray) -> None:
        if self._slack:
            self._s[S_XC] = xc
        else:
            self._x[XC] = xc

    def _disturbance(self, h: float) -> np.ndarray:
        """w = [f_q, f_l] of wind (mean + OU gust) and rotor wash for the next substep, ENU [N]."""
        f = self.fidelity
        if f.wind_gust_std_m_s > 0:
            a = math.exp(-h / f.wind_gust_tau_s)
            self._gust = a * self._gust + f.wind_gust_std_m_s * math.sqrt(1 - a * a) * self._rng.normal(
                size=3)
        v_w = f.wind_mean + self._gust
        self.wind_enu_m_s = v_w
        w = np.zeros(NW)
        if np.any(v_w != 0.0):
            w[0:3] = self.vehicle.drag_quad_n_s_m * v_w
            v_l = self.payload_vel_enu_m_s
            v_r = v_w - v_l
            w[3:6] = self.vehicle.drag_payload_n_s2_m2 * (np.linalg.norm(v_r) * v_r + np.linalg.norm(v_l) * v_l)
        if self.motors_on and f.rotor_wash_force_n > 0:
            w[5] -= f.rotor_wash_force_n
        return w

    def _apply_floor(self) -> None:
        """Floor contact: the airframe cannot sink below z = 0; a payload that would is lying on it."""
        if self._slack:
            s = self._s
            for pos, vel in ((S_PQ, S_VQ), (S_PL, S_VL)):
                if s[pos][2] <= 0.0:
                    s[pos.start + 2] = 0.0
                    s[vel] = (0.0, 0.0, max(s[vel.start + 2], 0.0))
            if not self.motors_on and s[S_PQ][2] <= 1e-9:
                s[S_XC] = 0.0
            return
        x = self._x
        if x[IDX["z_q_m"]] <= 0.0:
            x[IDX["z_q_m"]] = 0.0
            x[VEL] = (0.0, 0.0, max(x[IDX["vz_q_m_s"]], 0.0))
            if not self.motors_on:
                x[XC] = 0.0  # resting, motors off: the input model is at rest too
        if x[IDX["z_q_m"]] < self.vehicle.cable_length_m and payload_position(x, self.vehicle)[2] <= 0.0:
            # the payload lies on the floor: the cable is slack, the swing is held at rest
            x[SWING] = 0.0
            x[SWING_RATE] = 0.0
