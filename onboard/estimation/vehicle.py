"""The vehicle estimator: the cascaded LKF + UKF of Chapter 11 behind a mocap-only interface.

Inputs are exactly what the onboard process has: mocap poses (:class:`mavp.wire.MocapPose`) and the
commands it sent (``record_command``). No ground truth can enter; the simulator's truth lives in
``sim_bridge`` and in test oracles.

Per mocap frame (stamp t_k from the mocap clock, so dt is variable):

1. Reject and count: NaN/inf (``rejected_nan``), a stamp before the filter's time
   (``rejected_out_of_order``), the same stamp or frame number again (``rejected_duplicate``).
2. Predict both filters from the filter time to t_k, split at command changes (each command is held,
   zero-order, from ``t_cmd + command_latency_s``) and into steps <= ``max_step_s``; Q grows with dt.
   A dropout is simply a long prediction: covariance grows, the estimate's ``age_s`` grows, and it turns
   unhealthy after ``healthy_max_age_s``.
3. Reconstruct q and pitch/roll (:mod:`onboard.estimation.measurement`), gate each filter's innovation by
   its NIS (chi-square, ``gate_probability``) and update. A frame the UKF gates out counts in
   ``rejected_outliers``; after ``max_consecutive_rejections`` such frames in a row the estimator
   re-initialises from the measurement (``reinitialisations``), as a real jump would otherwise lock it out.

With ``ukf.disturbance.enabled`` the UKF also estimates the external force on the quadrotor (a random
walk, :mod:`onboard.estimation.ukf`); it is reported as ``Estimate.disturbance_n`` and restarts at zero on
a re-initialisation. ``Estimate.x`` keeps the model's 16-state layout either way.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, field

import numpy as np
from scipy.stats import chi2

from mavp.wire import MocapPose
from onboard.estimation.cable import CableLengthEstimator
from onboard.estimation.config import EstimatorConfig
from onboard.estimation.lkf import InputModelKF
from onboard.estimation.measurement import (
    ConfigurationMeasurement,
    configuration_covariance,
    configuration_from_mocap,
)
from onboard.estimation.ukf import MechanicalUKF
from onboard.model.layout import NU, NX, POS, SWING, SWING_RATE, VEL, X_CLIMB, XC, XQ
from onboard.model.params import CABLE_LENGTH_INDEX, VehicleParams


class EstimatorInputError(ValueError):
    """A pose or command handed to the estimator is malformed (wrong body, wrong size)."""


class EstimatorNotReady(RuntimeError):
    """No mocap frame with the payload has been accepted yet, so there is no estimate."""


@dataclass(frozen=True, slots=True)
class EstimatorCounters:
    accepted: int = 0
    rejected_nan: int = 0
    rejected_out_of_order: int = 0
    rejected_duplicate: int = 0
    rejected_outliers: int = 0
    rejected_attitude_outliers: int = 0
    payload_missing: int = 0
    reinitialisations: int = 0


@dataclass(frozen=True, slots=True)
class Estimate:
    """The state estimate at ``t_s`` (mocap clock). ``x`` is the model's state vector (layout.STATE_NAMES);
    ``cov_diag`` its variances. ``age_s`` is the time since the last accepted mocap frame.
    ``disturbance_n`` is the estimated external force on the quadrotor, ENU [N] (the model's w[0:3]), and
    ``disturbance_cov_diag`` its variances [N^2]; both zeros when ``ukf.disturbance`` is disabled.
    ``cable_length_m`` is the cable length the filters use: measured online with ``cable.enabled``
    (:mod:`onboard.estimation.cable`), else the configured one."""

    t_s: float
    x: np.ndarray
    cov_diag: np.ndarray
    pos_enu_m: np.ndarray
    vel_enu_m_s: np.ndarray
    swing_rad: np.ndarray
    swing_rate_rad_s: np.ndarray
    pitch_rad: float
    roll_rad: float
    healthy: bool
    age_s: float
    nis: float
    nis_attitude: float
    counters: EstimatorCounters = field(default_factory=EstimatorCounters)
    disturbance_n: np.ndarray = field(default_factory=lambda: np.zeros(3))
    disturbance_cov_diag: np.ndarray = field(default_factory=lambda: np.zeros(3))
    cable_length_m: float = math.nan


@dataclass(frozen=True, slots=True)
class InitialState:
    """Start the filters from a given state (the thesis' evaluation) instead of the first frame."""

    x: np.ndarray


class VehicleEstimator:
    """Cascaded LKF (input model) + UKF (mechanics) on the one model; mocap and commands only."""

    def __init__(self, config: EstimatorConfig, vehicle: VehicleParams,
                 initial: InitialState | None = None) -> None:
        self.config = config
        self.vehicle = vehicle
        self.lkf = InputModelKF(config, vehicle)
        self.ukf = MechanicalUKF(config, vehicle.to_vector())
        self.cable = CableLengthEstimator(config.cable, vehicle.cable_length_m)
        self._initial = initial
        self._t: float | None = None          # filter time
        self._t_accepted: float | None = None
        self._last_seq: int | None = None
        self._last_stamp: float | None = None
        self._cmd_t: list[float] = []
        self._cmd_u: list[np.ndarray] = []
        self._counts = {f: 0 for f in EstimatorCounters.__dataclass_fields__}
        self._consecutive_rejections = 0
        self._payload_fused = False  # whether the last frame's payload marker was fused (the cable's samples)
        self._gate_q = float(chi2.ppf(config.gate_probability, 5))
        self._gate_pos = float(chi2.ppf(config.gate_probability, 3))
        self._gate_att = float(chi2.ppf(config.gate_probability, 2))
        self.nis = math.nan
        self.nis_attitude = math.nan

    # ------------------------------------------------------------------ inputs
    def record_command(self, t_s: float, u: np.ndarray | tuple[float, float, float]) -> None:
        """The command [pitch, roll, climb rate] sent at ``t_s``; held until the next one."""
        ua = np.asarray(u, float).ravel()
        if ua.size != NU or not np.all(np.isfinite(ua)) or not math.isfinite(t_s):
            raise EstimatorInputError(f"command must be {NU} finite numbers at a finite time, got {u}")
        # compared where they are stored, at their execution times (sent + latency): comparing the send time
        # with the last execution time refused ~1 in 5 commands by rounding when the latency equals the
        # control period (t_k+1 = t_k + 0.05 < fl(t_k + 0.05) on the k * 0.05 grid)
        t_exec = float(t_s) + self.config.command_latency_s
        if self._cmd_t and t_exec < self._cmd_t[-1]:
            raise EstimatorInputError(f"command at {t_s} s is older than the last one "
                                      f"({self._cmd_t[-1] - self.config.command_latency_s} s)")
        self._cmd_t.append(t_exec)
        self._cmd_u.append(ua)

    def update_mocap(self, vehicle_pose: MocapPose, payload: MocapPose | None = None) -> bool:
        """Fuse one mocap frame; returns True if it was used. Rejections are counted, never raised."""
        if vehicle_pose.body != self.config.vehicle_body:
            raise EstimatorInputError(f"vehicle pose is of body '{vehicle_pose.body}', "
                                      f"expected '{self.config.vehicle_body}'")
        if not _finite(vehicle_pose):
            return self._reject("rejected_nan")
        if payload is not None and (not _finite(payload) or payload.frame_seq != vehicle_pose.frame_seq):
            payload = None
            self._counts["payload_missing"] += 1
        elif payload is None:
            self._counts["payload_missing"] += 1
        t = float(vehicle_pose.stamp_s)
        if self._t is not None:
            if t == self._last_stamp or vehicle_pose.frame_seq == self._last_seq:
                return self._reject("rejected_duplicate")
            if t < self._t or (self._last_stamp is not None and t < self._last_stamp):
                return self._reject("rejected_out_of_order")
        meas = configuration_from_mocap(vehicle_pose, payload, self.vehicle)
        self._payload_fused = False   # set where the frame's payload marker is fused (not gated out)
        if self._t is None:
            used = self._initialise(meas)
        else:
            self._propagate(t)
            used = self._correct(meas)
        if self._payload_fused and payload is not None:
            self._measure_cable(t, meas, float(payload.pos_enu_m[2]))
        if self._t is not None:
            self._last_seq, self._last_stamp = vehicle_pose.frame_seq, t
        return used

    def predict_to(self, t_s: float) -> None:
        """Advance (and commit) the filters to ``t_s`` without a measurement. Frames stamped earlier are
        then out of order; for a look-ahead that commits nothing use :meth:`estimate`."""
        if self._t is not None and t_s > self._t:
            self._propagate(float(t_s))

    # ----------------------------------------------------------------- output
    @property
    def initialised(self) -> bool:
        return self._t is not None

    @property
    def counters(self) -> EstimatorCounters:
        return EstimatorCounters(**self._counts)

    def estimate(self, t_s: float | None = None) -> Estimate:
        """The estimate at ``t_s`` (default: the filter time). Later times are predicted on a copy of
        the filters (nothing committed); earlier times return the current estimate."""
        if self._t is None:
            raise EstimatorNotReady("no mocap frame with the payload accepted yet")
        t_now = self._t
        t = t_now if t_s is None or t_s <= t_now else float(t_s)
        saved = None
        if t > t_now:
            saved = (self.lkf.save(), self.ukf.save(), self._t)
            self._propagate(t, commit=False)
        try:
            return self._make_estimate(t)
        finally:
            if saved is not None:
                self.lkf.restore(saved[0])
                self.ukf.restore(saved[1])
                self._t = saved[2]

    # --------------------------------------------------------------- internals
    def _reject(self, counter: str) -> bool:
        self._counts[counter] += 1
        return False

    def _state_vector(self) -> tuple[np.ndarray, np.ndarray]:
        x, var = np.zeros(NX), np.zeros(NX)
        x[XC], var[XC] = self.lkf.xc, self.lkf.var
        s, sv = self.ukf.ukf.x, np.diag(self.ukf.ukf.P)
        if self.ukf.vertical_in_ukf:
            x[X_CLIMB], var[X_CLIMB] = s[0:2], sv[0:2]
        mech = slice(self.ukf.off, self.ukf.off + 10)  # q, q_dot; f_q (if carried) follows
        x[XQ], var[XQ] = s[mech], sv[mech]
        return x, var

    def _make_estimate(self, t: float) -> Estimate:
        x, var = self._state_vector()
        age = t - (self._t_accepted if self._t_accepted is not None else t)
        pos_std = float(np.sqrt(np.max(var[POS])))
        healthy = bool(self._t_accepted is not None and age <= self.config.healthy_max_age_s
                       and pos_std <= self.config.healthy_max_pos_std_m and np.all(np.isfinite(x)))
        pitch, roll = self.lkf.attitude
        return Estimate(t_s=t, x=x, cov_diag=var, pos_enu_m=x[POS].copy(), vel_enu_m_s=x[VEL].copy(),
                        swing_rad=x[SWING].copy(), swing_rate_rad_s=x[SWING_RATE].copy(),
                        pitch_rad=float(pitch), roll_rad=float(roll), healthy=healthy, age_s=float(age),
                        nis=self.nis, nis_attitude=self.nis_attitude, counters=self.counters,
                        disturbance_n=self.ukf.force, disturbance_cov_diag=self.ukf.force_var,
                        cable_length_m=self.cable.value_m)

    def _initialise(self, meas: ConfigurationMeasurement) -> bool:
        q = meas.q
        if self._initial is not None:
            x0 = np.asarray(self._initial.x, float).ravel()
            self.lkf.reset(x0[XC])
            s0 = np.concatenate([x0[X_CLIMB], x0[XQ]]) if self.ukf.vertical_in_ukf else x0[XQ]
            self.ukf.reset(np.concatenate([s0, np.zeros(self.ukf.iforce.size)]))  # f_q starts at zero
            self._t = meas.stamp_s
            return self._correct(meas)
        if q is None:
            return False  # wait for a frame that shows the payload
        self._reinitialise_from(meas)
        self._t = meas.stamp_s
        return self._accept(meas.stamp_s)

    def _reinitialise_from(self, meas: ConfigurationMeasurement) -> None:
        q = meas.q
        if q is None:
            raise EstimatorNotReady("re-initialisation needs a frame that shows the payload")
        n_extra = self.ukf.off
        # f_q (if carried) restarts at zero with its P0: a re-initialisation follows a divergence or a
        # jump, and a wrong force estimate may have been its cause
        s0 = np.concatenate([np.zeros(n_extra), q, np.zeros(5), np.zeros(self.ukf.iforce.size)])
        P0 = self.ukf.P0.copy()
        P0[n_extra:n_extra + 5, n_extra:n_extra + 5] = self.ukf.R_q
        rates = slice(n_extra + 5, n_extra + 10)
        P0[rates, rates] = np.eye(5) * self.config.init_rate_var
        self.ukf.reset(s0, P0)
        self.lkf.reset(np.zeros(6))
        self._consecutive_rejections = 0

    def _correct(self, meas: ConfigurationMeasurement) -> bool:
        if not self.ukf.finite:  # a prediction ran into the model's singularity (theta_l = +-90 deg)
            if meas.q is None:
                return self._reject("rejected_outliers")
            self._reinitialise_from(meas)
            self._counts["reinitialisations"] += 1
            return self._accept(meas.stamp_s)
        if meas.pitch_rad is not None:
            z_att = np.array([meas.pitch_rad, meas.roll_rad])
            _, self.nis_attitude = self.lkf.innovation(z_att)
            if self.nis_attitude <= self._gate_att:
                self.lkf.update(z_att)
            else:
                self._counts["rejected_attitude_outliers"] += 1
        position_only = meas.q is None
        z = meas.suspension_enu_m if meas.q is None else meas.q
        R = self._measurement_cov(meas)
        _, _, self.nis = self.ukf.innovation(z, position_only, R)
        if self.nis > (self._gate_pos if position_only else self._gate_q):
            self._consecutive_rejections += 1
            self._counts["rejected_outliers"] += 1
            if self._consecutive_rejections >= self.config.max_consecutive_rejections and meas.q is not None:
                self._reinitialise_from(meas)  # a persistent "outlier" is the truth having moved
                self._counts["reinitialisations"] += 1
                return self._accept(meas.stamp_s)
            if position_only:
                return False
            # the payload marker may be the culprit (swap, occlusion ghost): try the vehicle alone
            R3 = None if R is None else R[0:3, 0:3]
            _, _, nis_pos = self.ukf.innovation(meas.suspension_enu_m, True, R3)
            if nis_pos > self._gate_pos:
                return False
            self.ukf.update(meas.suspension_enu_m, True, R3)
            self._t_accepted = meas.stamp_s
            return True
        self.ukf.update(z, position_only, R)
        self._consecutive_rejections = 0
        self._payload_fused = not position_only
        return self._accept(meas.stamp_s)

    def _accept(self, stamp_s: float) -> bool:
        self._t_accepted = stamp_s
        self._counts["accepted"] += 1
        return True

    def _measurement_cov(self, meas: ConfigurationMeasurement) -> np.ndarray | None:
        std = self.config.ukf.marker_std_m
        if std is None:
            return None
        if meas.swing_rad is None:
            return np.eye(3) * std**2
        return configuration_covariance(meas.swing_rad, self.cable.value_m, std)

    def _measure_cable(self, t: float, meas: ConfigurationMeasurement, payload_z_m: float) -> None:
        """Feed the cable-length estimate; once it is ready the UKF's model swings on it."""
        if self.cable.update(t, meas.cable_length_m, payload_z_m):
            self.ukf.p[CABLE_LENGTH_INDEX] = self.cable.value_m

    def _command_at(self, t: float) -> tuple[np.ndarray, float]:
        """The command active at t and the time the next one takes over (inf if none)."""
        i = bisect.bisect_right(self._cmd_t, t) - 1
        u = self._cmd_u[i] if i >= 0 else np.zeros(NU)
        t_next = self._cmd_t[i + 1] if i + 1 < len(self._cmd_t) else math.inf
        return u, t_next

    def _propagate(self, t_target: float, commit: bool = True) -> None:
        """Predict the filters to ``t_target`` under the recorded commands. Only a committed prediction
        prunes the record: a look-ahead that pruned to its own horizon dropped the command still active at
        the restored filter time, so the next frame was predicted to under a zero command (and when that
        happened hung on how many commands the idle phase had recorded: one seed flew two ways)."""
        if self._t is None:
            raise EstimatorNotReady("cannot predict before the first frame")
        t = self._t
        eps = 1e-9
        while t < t_target - eps:
            u, t_next = self._command_at(t)
            t_end = min(t_target, t_next, t + self.config.max_step_s)
            dt = t_end - t
            xa = self.lkf.xc
            if self.ukf.finite:
                self.ukf.predict(dt, xa, u)
            self.lkf.predict(dt, u)
            t = t_end
        self._t = t_target
        if commit:
            self._prune_commands()

    def _prune_commands(self) -> None:
        i = bisect.bisect_right(self._cmd_t, self._t if self._t is not None else -math.inf) - 1
        if i > 64:  # keep the active command; drop the long past in one slice
            del self._cmd_t[:i], self._cmd_u[:i]


def _finite(pose: MocapPose) -> bool:
    vals = [pose.stamp_s, *pose.pos_enu_m]
    if pose.q_wxyz_body_to_enu is not None:
        vals += list(pose.q_wxyz_body_to_enu)
    return all(math.isfinite(v) for v in vals)

