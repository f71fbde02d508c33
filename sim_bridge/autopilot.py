"""An ArduCopter-like autopilot for the simulated vehicle: modes, arming, take-off, hold, land, GUIDED setpoints.

Pure logic on simulated time; no I/O (the MAVLink layer in :mod:`sim_bridge.mavlink_server` calls it). Its
state estimate is the plant's truth (SITL's EKF converges to truth; the onboard stack's estimators never
see this). Its output is the thesis model's input u = [pitch_cmd_rad, roll_cmd_rad, climb_rate_cmd_m_s]
(ENU convention, article II-B.1): positive pitch accelerates +x (east), positive roll accelerates -y.

Modes (custom_mode numbers of ArduCopter):

==============  ===========================================================================================
STABILIZE 0     no RC exists here: sticks centred (level) and throttle at minimum, i.e. descend at
                WPNAV_SPEED_DN until on the ground
ALT_HOLD 2      level, zero climb rate
GUIDED 4        take-off (NAV_TAKEOFF), position hold, SET_POSITION_TARGET_LOCAL_NED positions, and
                SET_ATTITUDE_TARGET attitude control
LOITER 5        position hold where the mode was entered
LAND 9          hold x, y; descend at LAND_SPEED; disarm once on the ground for LAND_DISARM_S
GUIDED_NOGPS 20 SET_ATTITUDE_TARGET only; starts level with zero climb
==============  ===========================================================================================

Arming is allowed in every mode except LAND (ArduCopter's ``allows_arming``); ``ARMING_CHECK = 0`` or the
force magic 2989 skips the check. Disarm in flight needs the force magic 21196. Armed on the ground with no
climb demanded for DISARM_DELAY seconds, the vehicle disarms itself.

Built-in position hold (a cascade like ArduCopter's AC_PosControl, on truth):

    v_cmd = sat(K_p,xy (p_t - p), WPNAV_SPEED)            (PSC_POSXY_P)
    a_cmd = K_v (v_cmd - v) + K_i ∫(v_cmd - v) dt           (PSC_VELXY_P, PSC_VELXY_I, |K_i ∫| <= 2 m/s^2)
    roll  = -atan(a_y / g),  pitch = atan(a_x cos(roll) / g)  (inverse of eq 3's F_u at hover thrust)
    climb = sat(K_p,z (z_t - z), [-WPNAV_SPEED_DN, WPNAV_SPEED_UP])   (PSC_POSZ_P)

and the tilt is limited to min(ANGLE_MAX, ``max_tilt_rad``) by scaling both angles.

SET_ATTITUDE_TARGET (GUIDED, GUIDED_NOGPS), as ArduCopter's GCS_MAVLink handler:

* type_mask bit 64 (throttle ignore) set, or a quaternion not unit within 1e-3, or any NaN/inf used field:
  refused with a STATUSTEXT, and the mode's hold starts (ArduCopter re-initialises GUIDED to position
  hold; GUIDED_NOGPS levels with zero climb).
* bit 128 (attitude ignore) set: body-rate-only control, which the thesis model cannot take (it has no rate
  input): refused with a STATUSTEXT, nothing changes. (ArduCopter would fly the rates.)
* bit 4 (yaw rate ignore) clear: the heading follows ``body_yaw_rate`` instead of the quaternion's yaw, as
  ArduCopter's ``use_yaw_rate``. Roll and pitch rates (bits 1, 2) are always ignored (feed-forward only).
* The tilt is the quaternion's thrust axis mapped to the model's (pitch, roll) by
  :func:`mavp.frames.model_tilt_from_q_body_to_ned`; yaw is absolute.
* thrust, default (GUID_OPTIONS bit 3 clear): a climb rate, 0.5 holds altitude,
  ``climb = (t - 0.5)/0.5 * WPNAV_SPEED_UP`` above 0.5 and ``(t - 0.5)/0.5 * WPNAV_SPEED_DN`` below
  (cm/s -> m/s), t clamped to [0, 1].
* thrust with GUID_OPTIONS bit 3 (raw thrust): read as a vertical acceleration about hover,
  ``a_z = g (t / MOT_THST_HOVER - 1)``, integrated into the climb-rate command (limited to the speed limits;
  reset on the ground). This keeps the model's climb-rate input while a thrust above hover keeps
  accelerating the vehicle upward, as raw thrust does.
* GUID_TIMEOUT: no new valid setpoint for GUID_TIMEOUT s -> level, zero climb, heading held, mode
  unchanged, one STATUSTEXT; the next valid setpoint resumes attitude control.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from enum import Enum, IntEnum

import numpy as np

from mavp import frames
from sim_bridge.params import GUID_OPTIONS_SET_ATTITUDE_TARGET_THRUST, ParamServer

G_M_S2 = 9.81
FORCE_ARM_MAGIC = 2989
FORCE_DISARM_MAGIC = 21196
LAND_DISARM_S = 1.0           # on the ground this long in LAND -> disarm (ArduCopter's land detector ~1 s)
TAKEOFF_DONE_FRACTION = 0.9   # take-off hands over to position hold at 90 % of the target height
YAW_RATE_MAX_RAD_S = math.radians(90.0)
VEL_I_LIMIT_M_S2 = 2.0


class CopterMode(IntEnum):
    STABILIZE = 0
    ALT_HOLD = 2
    GUIDED = 4
    LOITER = 5
    LAND = 9
    GUIDED_NOGPS = 20


ARMABLE_MODES = frozenset({CopterMode.STABILIZE, CopterMode.ALT_HOLD, CopterMode.GUIDED,
                           CopterMode.LOITER, CopterMode.GUIDED_NOGPS})


class MavResult(IntEnum):
    """MAV_RESULT values."""

    ACCEPTED = 0
    TEMPORARILY_REJECTED = 1
    DENIED = 2
    UNSUPPORTED = 3
    FAILED = 4


class LandedState(IntEnum):
    """MAV_LANDED_STATE values."""

    UNDEFINED = 0
    ON_GROUND = 1
    IN_AIR = 2
    TAKEOFF = 3
    LANDING = 4


class Severity(IntEnum):
    """MAV_SEVERITY values."""

    CRITICAL = 2
    ERROR = 3
    WARNING = 4
    NOTICE = 5
    INFO = 6


class GuidedSub(Enum):
    IDLE = "idle"          # on the ground, waiting for take-off or a climbing setpoint
    TAKEOFF = "takeoff"
    POSITION = "position"
    ANGLE = "angle"


@dataclass(frozen=True)
class Outcome:
    result: MavResult
    text: str = ""

    @property
    def ok(self) -> bool:
        return self.result == MavResult.ACCEPTED


@dataclass(frozen=True)
class Truth:
    """What the autopilot's 'EKF' knows: the plant's truth at time t_s."""

    t_s: float
    pos_enu_m: np.ndarray
    vel_enu_m_s: np.ndarray
    on_ground: bool


@dataclass(frozen=True)
class AttitudeTarget:
    """A resolved SET_ATTITUDE_TARGET in model terms."""

    pitch_model_rad: float
    roll_model_rad: float
    yaw_ned_rad: float
    yaw_rate_rad_s: float | None
    thrust: float
    raw_thrust: bool


class Autopilot:
    """Mode logic and the built-in controllers; call :meth:`update` once per physics step."""

    def __init__(self, params: ParamServer, max_tilt_rad: float = math.radians(30.0),
                 initial_yaw_ned_rad: float = math.pi / 2) -> None:
        self.params = params
        self.max_tilt_rad = float(max_tilt_rad)
        self.mode = CopterMode.STABILIZE
        self.armed = False
        self.yaw_ned_rad = float(initial_yaw_ned_rad)
        self.home_enu_m = np.zeros(3)
        self.landed_state = LandedState.ON_GROUND
        self.u = np.zeros(3)
        self.statustexts: deque[tuple[Severity, str]] = deque(maxlen=64)
        self._sub = GuidedSub.IDLE
        self._pos_target = np.zeros(3)
        self._yaw_target = self.yaw_ned_rad
        self._att: AttitudeTarget | None = None
        self._att_t_s = -math.inf
        self._timed_out = False
        self._raw_climb_m_s = 0.0
        self._vel_i = np.zeros(2)
        self._ground_since: float | None = None
        self._truth: Truth | None = None
        self._ignored_text_t_s = -math.inf

    # --- helpers -----------------------------------------------------------------------------------
    def _text(self, severity: Severity, text: str) -> None:
        self.statustexts.append((severity, text[:50]))

    def _p(self, name: str) -> float:
        return self.params.get(name)

    @property
    def in_guided(self) -> bool:
        return self.mode in (CopterMode.GUIDED, CopterMode.GUIDED_NOGPS)

    @property
    def guided_submode(self) -> GuidedSub:
        return self._sub

    @property
    def flying(self) -> bool:
        return self._truth is not None and not self._truth.on_ground

    def _here(self) -> np.ndarray:
        return self._truth.pos_enu_m.copy() if self._truth is not None else np.zeros(3)

    def _level_hold(self) -> None:
        """Angle control with level attitude and zero climb (GUIDED_NOGPS entry, ArduCopter's
        angle_control_start)."""
        self._sub = GuidedSub.ANGLE
        self._att = AttitudeTarget(0.0, 0.0, self.yaw_ned_rad, None, 0.5, False)
        self._att_t_s = -math.inf
        self._timed_out = True
        self._raw_climb_m_s = 0.0

    def _position_hold_here(self) -> None:
        self._sub = GuidedSub.POSITION if self.flying else GuidedSub.IDLE
        self._pos_target = self._here()
        self._yaw_target = self.yaw_ned_rad
        self._vel_i[:] = 0.0

    # --- commands ----------------------------------------------------------------------------------
    def set_mode(self, mode: int) -> Outcome:
        try:
            m = CopterMode(int(mode))
        except ValueError:
            return Outcome(MavResult.FAILED, f"Mode change failed: unsupported mode {mode}")
        if m == self.mode:
            return Outcome(MavResult.ACCEPTED)
        self.mode = m
        self._vel_i[:] = 0.0
        if m in (CopterMode.GUIDED, CopterMode.LOITER, CopterMode.LAND):
            self._position_hold_here()
        elif m == CopterMode.GUIDED_NOGPS:
            self._level_hold()
        self._ground_since = None
        return Outcome(MavResult.ACCEPTED, f"Mode {m.name}")

    def arm(self, force: bool = False) -> Outcome:
        if self.armed:
            return Outcome(MavResult.ACCEPTED)
        checks = self._p("ARMING_CHECK") >= 1 and not force
        if checks and self.mode not in ARMABLE_MODES:
            return Outcome(MavResult.FAILED, f"Arm: Mode not armable ({self.mode.name})")
        self.armed = True
        self.home_enu_m = self._here()
        self.home_enu_m[2] = 0.0
        self._ground_since = None
        if self.in_guided and self.mode == CopterMode.GUIDED:
            self._position_hold_here()
        return Outcome(MavResult.ACCEPTED, "Arming motors")

    def disarm(self, force: bool = False) -> Outcome:
        if not self.armed:
            return Outcome(MavResult.ACCEPTED)
        if self.flying and not force:
            return Outcome(MavResult.FAILED, "Disarm: vehicle is flying (force 21196)")
        self._do_disarm("Disarming motors")
        return Outcome(MavResult.ACCEPTED)

    def _do_disarm(self, why: str) -> None:
        self.armed = False
        self._sub = GuidedSub.IDLE
        self._att = None
        self._text(Severity.INFO, why)

    def takeoff(self, alt_m: float) -> Outcome:
        if not math.isfinite(alt_m):
            return Outcome(MavResult.DENIED, "Takeoff: altitude is not finite")
        if self.mode != CopterMode.GUIDED:
            return Outcome(MavResult.FAILED, f"Takeoff: not in GUIDED ({self.mode.name})")
        if not self.armed:
            return Outcome(MavResult.FAILED, "Takeoff: not armed")
        if self.flying:
            return Outcome(MavResult.FAILED, "Takeoff: already flying")
        if alt_m <= 0:
            alt_m = self._p("PILOT_TKOFF_ALT") / 100.0
        if alt_m <= 0:
            return Outcome(MavResult.DENIED, "Takeoff: no altitude given")
        self._pos_target = self._here()
        self._pos_target[2] = self.home_enu_m[2] + float(alt_m)
        self._yaw_target = self.yaw_ned_rad
        self._sub = GuidedSub.TAKEOFF
        self._vel_i[:] = 0.0
        return Outcome(MavResult.ACCEPTED, f"Takeoff to {alt_m:.2f} m")

    def land(self) -> Outcome:
        return self.set_mode(CopterMode.LAND)

    def set_position_target_enu(self, pos_enu_m: np.ndarray, yaw_ned_rad: float | None) -> Outcome:
        if self.mode != CopterMode.GUIDED:
            return Outcome(MavResult.DENIED, "Position target ignored: not GUIDED")
        p = np.asarray(pos_enu_m, float)
        if p.shape != (3,) or not np.all(np.isfinite(p)) or (yaw_ned_rad is not None
                                                               and not math.isfinite(yaw_ned_rad)):
            return Outcome(MavResult.DENIED, "Position target refused: NaN/inf")
        if not self.armed:
            return Outcome(MavResult.DENIED, "Position target ignored: disarmed")
        self._pos_target = p.copy()
        self._pos_target[2] = max(self._pos_target[2], 0.0)
        if yaw_ned_rad is not None:
            self._yaw_target = float(yaw_ned_rad)
        if self._sub != GuidedSub.POSITION:
            self._vel_i[:] = 0.0
        self._sub = GuidedSub.POSITION
        return Outcome(MavResult.ACCEPTED)

    def set_attitude_target(self, t_s: float, type_mask: int, q_wxyz_body_to_ned: np.ndarray,
                            body_yaw_rate_rad_s: float, thrust: float) -> Outcome:
        """Apply one SET_ATTITUDE_TARGET (rules in the module docstring). DENIED outcomes carry a text."""
        if not self.in_guided:
            if t_s - self._ignored_text_t_s > 5.0:
                self._ignored_text_t_s = t_s
                return Outcome(MavResult.DENIED, f"SET_ATTITUDE_TARGET ignored in {self.mode.name}")
            return Outcome(MavResult.DENIED)
        if type_mask & 128:
            return Outcome(MavResult.DENIED, "Attitude target: rate-only (mask 128) unsupported")
        bad = None
        if type_mask & 64:
            bad = "Attitude target: thrust ignored (mask 64)"
        elif not math.isfinite(thrust):
            bad = "Attitude target: thrust NaN/inf"
        elif not (type_mask & 4) and not math.isfinite(body_yaw_rate_rad_s):
            bad = "Attitude target: yaw rate NaN/inf"
        else:
            try:
                q = frames.quat_check(q_wxyz_body_to_ned, 1e-3)
            except frames.FrameError:
                bad = "Attitude target: quaternion not unit"
        if bad is not None:
            if self.mode == CopterMode.GUIDED and self.flying:
                self._position_hold_here()
            elif self._sub == GuidedSub.ANGLE or self.mode == CopterMode.GUIDED_NOGPS:
                self._level_hold()
            return Outcome(MavResult.DENIED, bad)
        pitch_m, roll_m, yaw = frames.model_tilt_from_q_body_to_ned(frames.quat_normalize(q))
        raw = bool(int(self._p("GUID_OPTIONS")) & GUID_OPTIONS_SET_ATTITUDE_TARGET_THRUST)
        yaw_rate = None if type_mask & 4 else float(body_yaw_rate_rad_s)
        self._att = AttitudeTarget(pitch_m, roll_m, yaw, yaw_rate, min(max(float(thrust), 0.0), 1.0), raw)
        if self._sub != GuidedSub.ANGLE:
            self._raw_climb_m_s = 0.0
        self._sub = GuidedSub.ANGLE
        self._att_t_s = t_s
        if self._timed_out and math.isfinite(t_s):
            self._timed_out = False
        return Outcome(MavResult.ACCEPTED)

    # --- control -----------------------------------------------------------------------------------
    def _climb_from_thrust(self, thrust: float) -> float:
        up = self._p("WPNAV_SPEED_UP") / 100.0
        dn = self._p("WPNAV_SPEED_DN") / 100.0
        return (thrust - 0.5) / 0.5 * (up if thrust >= 0.5 else dn)

    def _limit_tilt(self, pitch: float, roll: float) -> tuple[float, float]:
        limit = min(math.radians(self._p("ANGLE_MAX") / 100.0), self.max_tilt_rad)
        d = frames.thrust_axis_enu_from_model_tilt(pitch, roll)
        tilt = math.acos(max(-1.0, min(1.0, d[2])))
        if tilt > limit:
            s = limit / tilt
            return pitch * s, roll * s
        return pitch, roll

    def _position_control(self, truth: Truth, dt: float) -> tuple[float, float, float]:
        err = self._pos_target - truth.pos_enu_m
        v_max = self._p("WPNAV_SPEED") / 100.0
        v_cmd = self._p("PSC_POSXY_P") * err[:2]
        n = float(np.linalg.norm(v_cmd))
        if n > v_max:
            v_cmd *= v_max / n
        v_err = v_cmd - truth.vel_enu_m_s[:2]
        self._vel_i += self._p("PSC_VELXY_I") * v_err * dt
        ni = float(np.linalg.norm(self._vel_i))
        if ni > VEL_I_LIMIT_M_S2:
            self._vel_i *= VEL_I_LIMIT_M_S2 / ni
        a = self._p("PSC_VELXY_P") * v_err + self._vel_i
        roll = -math.atan(a[1] / G_M_S2)
        pitch = math.atan(a[0] * math.cos(roll) / G_M_S2)
        up = self._p("WPNAV_SPEED_UP") / 100.0
        dn = self._p("WPNAV_SPEED_DN") / 100.0
        climb = min(max(self._p("PSC_POSZ_P") * err[2], -dn), up)
        return pitch, roll, climb

    def _angle_control(self, truth: Truth, dt: float) -> tuple[float, float, float]:
        att = self._att
        if att is None or truth.t_s - self._att_t_s > self._p("GUID_TIMEOUT"):
            if not self._timed_out:
                self._timed_out = True
                self._text(Severity.WARNING, "GUIDED: setpoint timeout, levelling")
            self._raw_climb_m_s = 0.0
            return 0.0, 0.0, 0.0
        self._yaw_target = att.yaw_ned_rad
        if att.raw_thrust:
            hover = self._p("MOT_THST_HOVER")
            self._raw_climb_m_s += G_M_S2 * (att.thrust / hover - 1.0) * dt
            up = self._p("WPNAV_SPEED_UP") / 100.0
            dn = self._p("WPNAV_SPEED_DN") / 100.0
            self._raw_climb_m_s = min(max(self._raw_climb_m_s, -dn), up)
            if truth.on_ground and self._raw_climb_m_s < 0:
                self._raw_climb_m_s = 0.0
            climb = self._raw_climb_m_s
        else:
            climb = self._climb_from_thrust(att.thrust)
        return att.pitch_model_rad, att.roll_model_rad, climb

    def _update_yaw(self, dt: float, airborne: bool) -> None:
        if not airborne:
            return
        att = self._att
        if self._sub == GuidedSub.ANGLE and att is not None and att.yaw_rate_rad_s is not None \
                and not self._timed_out:
            rate = min(max(att.yaw_rate_rad_s, -YAW_RATE_MAX_RAD_S), YAW_RATE_MAX_RAD_S)
            self.yaw_ned_rad = frames.wrap_pi(self.yaw_ned_rad + rate * dt)
            return
        err = frames.wrap_pi(self._yaw_target - self.yaw_ned_rad)
        step = min(abs(err), YAW_RATE_MAX_RAD_S * dt)
        self.yaw_ned_rad = frames.wrap_pi(self.yaw_ned_rad + math.copysign(step, err))

    def update(self, truth: Truth, dt: float) -> np.ndarray:
        """One control step: the model input u to hold for the next ``dt`` seconds."""
        self._truth = truth
        pitch = roll = climb = 0.0
        if self.armed:
            m = self.mode
            if m == CopterMode.GUIDED and self._sub in (GuidedSub.TAKEOFF, GuidedSub.POSITION):
                pitch, roll, climb = self._position_control(truth, dt)
                if self._sub == GuidedSub.TAKEOFF and truth.pos_enu_m[2] >= TAKEOFF_DONE_FRACTION * (
                        self._pos_target[2] - self.home_enu_m[2]) + self.home_enu_m[2]:
                    self._sub = GuidedSub.POSITION
            elif self.in_guided and self._sub == GuidedSub.ANGLE:
                pitch, roll, climb = self._angle_control(truth, dt)
            elif m == CopterMode.GUIDED and self._sub == GuidedSub.IDLE and not truth.on_ground:
                self._position_hold_here()
            elif m == CopterMode.LOITER:
                pitch, roll, climb = self._position_control(truth, dt)
            elif m == CopterMode.LAND:
                pitch, roll, _ = self._position_control(truth, dt)
                climb = -self._p("LAND_SPEED") / 100.0
            elif m == CopterMode.ALT_HOLD:
                climb = 0.0
            elif m == CopterMode.STABILIZE:
                climb = -self._p("WPNAV_SPEED_DN") / 100.0
            if truth.on_ground and climb <= 0.0:
                # ground idle: no tilt, and keep pushing down (a zero command would unwind the climb
                # model and hop the vehicle off the floor; a real ground idle holds minimum throttle)
                pitch, roll, climb = 0.0, 0.0, -self._p("LAND_SPEED") / 100.0
                self._vel_i[:] = 0.0
            pitch, roll = self._limit_tilt(pitch, roll)
        else:
            climb = -self._p("LAND_SPEED") / 100.0 if truth.on_ground else -self._p("WPNAV_SPEED_DN") / 100.0
        self._update_yaw(dt, self.armed and not truth.on_ground)
        self._update_landed(truth, climb)
        self.u = np.array([pitch, roll, climb])
        return self.u.copy()

    def _update_landed(self, truth: Truth, climb: float) -> None:
        if not self.armed:
            self.landed_state = LandedState.ON_GROUND if truth.on_ground else LandedState.IN_AIR
            self._ground_since = None
            return
        if truth.on_ground and climb <= 0.0:
            if self._ground_since is None:
                self._ground_since = truth.t_s
            idle_s = truth.t_s - self._ground_since
            if self.mode == CopterMode.LAND and idle_s >= LAND_DISARM_S:
                self._do_disarm("Land complete, disarming")
            elif self.mode != CopterMode.LAND and self._p("DISARM_DELAY") > 0 \
                    and idle_s >= self._p("DISARM_DELAY"):
                self._do_disarm("Auto disarm: landed and idle")
        else:
            self._ground_since = None
        if truth.on_ground:
            self.landed_state = LandedState.ON_GROUND
        elif self.mode == CopterMode.LAND:
            self.landed_state = LandedState.LANDING
        elif self._sub == GuidedSub.TAKEOFF:
            self.landed_state = LandedState.TAKEOFF
        else:
            self.landed_state = LandedState.IN_AIR
