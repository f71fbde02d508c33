"""``mavp onboard``: the companion-computer process (estimator + NMPC + failsafes over MAVLink and Zenoh).

Each control cycle (1 / ``rate_hz``, 20 Hz by default), with deadline monitoring:

    newest mocap -> estimator (and people tracks) -> flight state machine -> planner
    -> SET_ATTITUDE_TARGET (pymavlink) -> state / plan / status over Zenoh -> one log record

Clocks. In real time the loop runs on the wall clock and tells time on the mocap clock as the newest
frame's stamp plus the wall time since it arrived. In lock-step (``lockstep: true``, against
``mavp bridge --lockstep``) the simulator's time advances only when we answer: every
SET_ATTITUDE_TARGET advances one period, and in cycles that command nothing the loop sends the bridge's
step command (MAV_CMD_USER_1); the period ends with LOCAL_POSITION_NED, whose ``time_boot_ms`` is the
new time. While idle (never armed) the loop does not step, so the simulator waits for the operator.

End-to-end latency is measured every cycle: wall time at the setpoint write minus the newest vehicle
frame's ``capture_unix_s`` (the time the mocap system delivered it; same clock on one machine).
"""

from __future__ import annotations

import math
import queue
import sys
import threading
import time
import traceback
from collections import deque
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mavp import wire
from mavp.flightlog import FlightLog
from mavp.mocaplog import log_mocap
from onboard.config import OnboardConfig
from onboard.estimation.config import load_estimator_config
from onboard.estimation.people import PeopleTracker
from onboard.estimation.vehicle import Estimate, EstimatorInputError, VehicleEstimator
from onboard.ground_link import GroundLink
from onboard.link.session import CommandResult, CopterMode, LinkError, VehicleSession
from onboard.model.geometry import ellipsoid_axes_from_cuboid, quadric
from onboard.model.params import load_vehicle
from onboard.planner.config import load_planner_config
from onboard.planner.planner import Planner, PlannerInputError
from onboard.planner.types import OBSTACLE_KINDS, ObstacleEstimate, PlanResult, Setpoint
from onboard.safety.arrival_lag import ArrivalLag
from onboard.safety.fsm import Command, Decision, FlightState, FlightStateMachine, Inputs, Request, SetpointSource
from onboard.scene import SceneLogger, log_event

MAV_CMD_USER_1 = 31010
LOCKSTEP_MOCAP_WAIT_S = 3.0        # lock-step: longest wall-clock wait for the period's mocap to arrive
LOCKSTEP_MOCAP_WAIT_SHORT_S = 0.05  # ... once a wait has timed out, until mocap flows again
PHASE_LOCK_WAIT_S = 0.012  # longest wait for a mocap frame after the nominal tick (one 120 Hz frame + margin)
DEFAULT_PERSON_SIZE_M = (0.5, 0.5, 1.8)
ORBIT_CHECK_POINTS = 72         # points of a moving goal's ellipse checked against the workspace


def _v3(a: Any) -> tuple[float, float, float]:
    return (float(a[0]), float(a[1]), float(a[2]))


class Window:
    """The last ``size`` samples in a preallocated array: the statistics of a long flight in fixed memory
    (a deque of floats grew the process by ~3.5 MB over a 30-minute soak)."""

    def __init__(self, size: int = 100_000) -> None:
        self._a = np.full(size, np.nan)
        self._n = 0

    def append(self, v: float) -> None:
        self._a[self._n % self._a.size] = v
        self._n += 1

    def __len__(self) -> int:
        return min(self._n, self._a.size)

    def values(self) -> np.ndarray:
        return self._a[:len(self)]


@dataclass
class LoopStats:
    cycles: int = 0
    deadline_misses: int = 0
    loop_ms: Window = field(default_factory=Window)
    solve_ms: Window = field(default_factory=Window)
    latency_ms: Window = field(default_factory=Window)
    mocap_lag_ms: Window = field(default_factory=Window)  # real time: how late the newest pose arrived
    planner_failures: int = 0
    setpoints_sent: int = 0

    def summary(self) -> dict[str, Any]:
        def pct(d: Window, q: float) -> float | None:
            return float(np.percentile(d.values(), q)) if len(d) else None

        def top(d: Window) -> float | None:
            return float(np.max(d.values())) if len(d) else None

        return {
            "cycles": self.cycles, "deadline_misses": self.deadline_misses, "setpoints_sent": self.setpoints_sent,
            "loop_ms": {"median": pct(self.loop_ms, 50), "p99": pct(self.loop_ms, 99), "max": top(self.loop_ms)},
            "solve_ms": {"median": pct(self.solve_ms, 50), "p99": pct(self.solve_ms, 99), "max": top(self.solve_ms)},
            "latency_ms": {"median": pct(self.latency_ms, 50), "p99": pct(self.latency_ms, 99)},
            "mocap_lag_ms": {"median": pct(self.mocap_lag_ms, 50), "p99": pct(self.mocap_lag_ms, 99),
                             "max": top(self.mocap_lag_ms)},
            "planner_failures": self.planner_failures,
        }


class Onboard:
    """The onboard process. ``Onboard(config).run(stop_event)``; everything it owns is closed on return."""

    def __init__(self, config: OnboardConfig, progress: bool = True) -> None:
        self.cfg = config
        self.vehicle = load_vehicle(config.vehicle)
        pcfg = load_planner_config(config.planner)
        if config.planner_overrides:
            pcfg = pcfg.replace(**config.planner_overrides)
        self.planner_config = pcfg
        self.planner = Planner(pcfg, self.vehicle, progress=progress)
        est_cfg = load_estimator_config(config.estimator)
        if config.actuation_lag_s > 0:  # the setpoints act this much later (lag compensation, see cycle())
            est_cfg = est_cfg.model_copy(update={"command_latency_s": config.actuation_lag_s})
        self.estimator = VehicleEstimator(est_cfg, self.vehicle)
        self.tracker = PeopleTracker()
        self.fsm = FlightStateMachine(config.failsafe)
        key = bytes.fromhex(config.link_signing_key_hex) if config.link_signing_key_hex else None
        self.link = VehicleSession(config.link, signing_key=key)
        self.ground = GroundLink(config.namespace, config.zenoh_listen, config.zenoh_connect,
                                 validate_goal=self._validate_goal,
                                 mocap_keep_latest=None if config.lockstep else config.mocap_keep_latest)
        self.ground.on_mocap = self._on_mocap
        self.log = FlightLog(config.log, "onboard") if config.log else None
        self.scene = SceneLogger(self.log, pcfg, self.vehicle)  # Foxglove 3D scene at 10 Hz (no-op without a log)
        self.stats = LoopStats()
        self.period_s = 1.0 / config.rate_hz
        self._planner_budget_s = config.planner_budget_s(pcfg.solver.time_budget_s)
        self.goal: np.ndarray | None = None
        self.goal_id = -1
        self.goal_orbit: wire.GoalOrbit | None = None   # a moving goal, evaluated every cycle (_move_goal)
        self.goal_route: wire.GoalRoute | None = None   # waypoints, the legs switched here (_advance_route)
        self._route_leg = 0
        self._orbit_t0: float | None = None              # when it started moving
        self.hold_point: np.ndarray | None = None
        self._ground_xy: np.ndarray | None = None         # where the vehicle stood before its take-off (ENU, m)
        self._cable_told: set[str] = set()               # the cable-length events already given
        self.last_plan: PlanResult | None = None
        self._tail: tuple[float, np.ndarray] | None = None  # the last fresh plan's time and inputs (HOLD)
        self.events: deque[tuple[float, str]] = deque(maxlen=1000)  # the log keeps them all
        self._pending: dict[int, dict[str, wire.MocapPose]] = {}
        self._lock = threading.RLock()          # estimator, tracker, pending frames: mocap thread vs loop
        self._frame_event = threading.Event()   # set when a new vehicle frame reached the estimator
        self._now_s = -math.inf
        self._mocap_wait_s = LOCKSTEP_MOCAP_WAIT_S
        self._last_vehicle_pose: wire.MocapPose | None = None
        self._last_vehicle_rx = -math.inf
        self._arrival = ArrivalLag()  # real time: how late the vehicle's poses arrive (the mocap age adds it)
        self._warned_no_heading = False
        self._yaw_ned: float | None = (math.radians(config.hold_yaw_ned_deg)
                                       if config.hold_yaw_ned_deg is not None else None)
        self._requests: queue.Queue[Request] = queue.Queue()
        self._request_busy = threading.Event()
        self._last_forward = 0.0
        self._stepping = False
        self._sim_t = 0.0
        self.vision_send_errors = 0
        self._last_overrun_event = -math.inf
        self._raised_in_a_row = 0          # planner solves that raised, in a row (counted as failures)
        self._raised_now: str | None = None  # this cycle's solve raised this (logged with the cycle)
        self._last_raised_event = -math.inf

    # --- goal validation (runs on a Zenoh thread) ----------------------------------------------------
    def _validate_goal(self, goal: wire.GoalRequest) -> str | None:
        """None to accept; else why not. A moving goal (``orbit``) must keep every point of its ellipse in
        the workspace and out of the static obstacles (people move: where it meets them is the planner's);
        so must every waypoint of a ``route`` after its first, which is checked as a point goal."""
        if goal.orbit is not None and goal.route is not None:
            return "a goal is either moving (orbit) or a route, not both"
        if goal.route is not None:
            why = goal.route.problem()
            if why is not None:
                return why
            if tuple(goal.pos_enu_m) != tuple(goal.route.waypoints_m[0]):
                return "a route's goal position must be its first waypoint"
            for i, w in enumerate(goal.route.waypoints_m):
                why = self._validate_goal_point(np.asarray(w, float), static_only=i > 0)
                if why is not None:
                    return f"route waypoint {i + 1}: {why}"
            return None
        if goal.orbit is None:
            return self._validate_goal_point(np.asarray(goal.pos_enu_m, float))
        why = goal.orbit.problem()
        if why is not None:
            return why
        for k in range(ORBIT_CHECK_POINTS):
            tau = goal.orbit.period_s * k / ORBIT_CHECK_POINTS
            why = self._validate_goal_point(np.asarray(goal.orbit.position(tau), float), static_only=True)
            if why is not None:
                return f"moving goal: {why}"
        return None

    def _validate_goal_point(self, p: np.ndarray, static_only: bool = False) -> str | None:
        ws = self.planner_config.workspace
        lo, hi = np.asarray(ws.min_enu_m, float), np.asarray(ws.max_enu_m, float)
        margin = self.vehicle.quad_radius_m
        lo_ok = lo + margin
        lo_ok[2] = max(lo[2] + self.vehicle.cable_length_m, lo[2] + margin)  # the payload hangs below
        if np.any(p < lo_ok) or np.any(p > hi - margin):
            return (f"goal {tuple(round(float(c), 3) for c in p)} is outside the workspace "
                    f"[{', '.join(f'{a:.2f}..{b:.2f}' for a, b in zip(lo_ok, hi - margin, strict=True))}] m")
        info = self.ground.obstacle_info()
        now = self._now()
        with self._lock:
            tracks = self.tracker.tracks(now if now is not None else 0.0)
        for tr in tracks:
            size = info[tr.name].size_m if tr.name in info else DEFAULT_PERSON_SIZE_M
            kind = info[tr.name].kind if tr.name in info else "person"
            if static_only and kind != "static":
                continue
            axes = ellipsoid_axes_from_cuboid(size, self.planner_config.obstacles.buffer_for(kind))
            if float(quadric(p, tr.center_enu_m, axes)) <= 0.0:
                return f"goal is inside obstacle '{tr.name}' (its bounding ellipsoid S_o)"
        return None

    def _sync_cable_length(self, est: Estimate) -> None:
        """Plan with the cable length the estimator uses (measured online, estimation.cable); the first
        change and a refused value are told once each as events."""
        length = est.cable_length_m
        if not math.isfinite(length) or abs(length - self.planner.cable_length_m) < 1e-6:
            return
        try:
            self.planner.set_cable_length(length)
        except PlannerInputError as exc:
            if "refused" not in self._cable_told:
                self._cable_told.add("refused")
                self._event(f"cable length estimate not used: {exc}")
            return
        if "measured" not in self._cable_told:
            self._cable_told.add("measured")
            self._event(f"cable length measured: {length:.3f} m (configured {self.vehicle.cable_length_m:.3f} m); "
                        "the planner uses it from now on")

    # --- mocap ---------------------------------------------------------------------------------------
    def _forward_mocap(self, pose: wire.MocapPose) -> None:
        """VISION_POSITION_ESTIMATE to the autopilot's EKF at ``forward_mocap_hz`` (Zenoh thread)."""
        if pose.body != "vehicle" or self.cfg.forward_mocap_hz <= 0 or pose.q_wxyz_body_to_enu is None:
            return
        now = time.monotonic()
        if now - self._last_forward < 1.0 / self.cfg.forward_mocap_hz:
            return
        self._last_forward = now
        try:
            self.link.send_vision_position(int(pose.stamp_s * 1e6), pose.pos_enu_m, pose.q_wxyz_body_to_enu)
        except (LinkError, ValueError):
            self.vision_send_errors += 1  # never let the mocap thread die on a link hiccup

    def _on_mocap(self, pose: wire.MocapPose) -> None:
        """Every mocap pose, on arrival (Zenoh's thread): log it, feed the estimator or a person's track.

        The estimator is updated as frames come in, so a control cycle starts from an estimate that is
        already current: only the prediction to "now" and the planner remain (end-to-end latency).
        A vehicle pose is used with the payload marker of the same frame; one whose payload never comes
        (occluded) is used alone when the next frame's vehicle pose arrives.
        """
        self._forward_mocap(pose)
        if self.log is not None:
            log_mocap(self.log, pose)  # as received; the format `mavp ground --replay` reads
        with self._lock:
            if pose.body not in ("vehicle", "payload"):
                self.tracker.update(pose)
                return
            self._pending.setdefault(pose.frame_seq, {})[pose.body] = pose
            if pose.body == "vehicle":
                last = self._last_vehicle_pose
                if last is None or pose.stamp_s > last.stamp_s:
                    self._last_vehicle_pose = pose
                    self._last_vehicle_rx = time.monotonic()
                    if not self.cfg.lockstep:  # (lock-step time runs at no fixed rate against the wall clock)
                        self._arrival.update(pose.stamp_s, self._last_vehicle_rx)
            newest = max(self._pending)
            used = False
            for seq in sorted(self._pending):
                frame = self._pending[seq]
                if "vehicle" in frame and ("payload" in frame or seq < newest):
                    self.estimator.update_mocap(frame["vehicle"], frame.get("payload"))
                    del self._pending[seq]
                    used = True
                elif seq < newest - 10:
                    del self._pending[seq]  # a payload without its vehicle pose: nothing to do
        if used:
            self._frame_event.set()

    def _now(self) -> float | None:
        """Now on the mocap clock."""
        if self.cfg.lockstep:
            return self._sim_t
        pose = self._last_vehicle_pose
        if pose is None:
            return None
        # the newest stamp plus the wall time since it arrived, never running backwards (a mocap clock that
        # runs slow against the wall clock would otherwise step "now" back when its next frame arrives)
        self._now_s = max(self._now_s, pose.stamp_s + (time.monotonic() - self._last_vehicle_rx))
        return self._now_s

    def _mocap_age_s(self, now: float | None) -> float:
        pose = self._last_vehicle_pose
        if pose is None or now is None:
            return math.inf
        if self.cfg.lockstep:
            return max(0.0, now - pose.stamp_s)
        # the time since the newest pose arrived, plus how late it arrived (an intake that fell behind
        # delivers fresh arrivals of old poses: onboard.safety.arrival_lag)
        return time.monotonic() - self._last_vehicle_rx + self._arrival.lag_s

    # --- autopilot requests ----------------------------------------------------------------------------
    def _do_request(self, req: Request) -> None:
        mode = CopterMode.GUIDED if self.cfg.guided_mode == "GUIDED" else CopterMode.GUIDED_NOGPS
        res: CommandResult | None = None
        if req is Request.SET_GUIDED:
            res = self.link.set_mode(mode)
        elif req is Request.ARM:
            res = self.link.arm()
        elif req is Request.TAKEOFF:
            res = self.link.takeoff(self.cfg.failsafe.takeoff_altitude_m)
        elif req is Request.LAND:
            res = self.link.land()
        if res is not None and res is not CommandResult.ACCEPTED:
            self._event(f"autopilot {req.value}: {res.value}")

    def _request_worker(self, stop: threading.Event) -> None:
        while not stop.is_set():
            try:
                req = self._requests.get(timeout=0.1)
            except queue.Empty:
                continue
            try:
                self._do_request(req)
            except LinkError as exc:
                self._event(f"autopilot {req.value} failed: {exc}")
            finally:
                self._request_busy.clear()

    def _request(self, req: Request) -> None:
        if req is Request.NONE:
            return
        if self.cfg.lockstep:  # the bridge answers at once without advancing time
            self._do_request(req)
            return
        if not self._request_busy.is_set():
            self._request_busy.set()
            self._requests.put(req)

    # --- one cycle -------------------------------------------------------------------------------------
    def _event(self, text: str) -> None:
        now = self._now() or 0.0
        self.events.append((now, text))
        self.ground.event(now, text)
        if self.log is not None:
            self.log.record("/events", {"t_s": now, "source": "onboard", "text": text})
            log_event(self.log, now, "onboard", text)

    def _obstacles(self, now: float) -> list[ObstacleEstimate]:
        info = self.ground.obstacle_info()
        out = []
        with self._lock:
            tracks = self.tracker.tracks(now)
        for tr in tracks:
            o = info.get(tr.name)
            size = o.size_m if o is not None else DEFAULT_PERSON_SIZE_M
            vel = np.zeros(3) if (o is not None and o.kind == "static") else tr.vel_enu_m_s
            kind = o.kind if o is not None and o.kind in OBSTACLE_KINDS else "person"
            out.append(ObstacleEstimate(tr.name, tr.center_enu_m, vel, np.asarray(size, float), kind))
        return out

    def _take_operator_input(self) -> Command | None:
        while True:
            try:
                g = self.ground.goals.get_nowait()
            except queue.Empty:
                break
            new = g.goal_id != self.goal_id or g.orbit != self.goal_orbit or g.route != self.goal_route
            if new or (g.orbit is None and g.route is None):  # a re-send keeps a moving goal / a route's leg
                self.goal, self.goal_id = np.asarray(g.pos_enu_m, float), g.goal_id
            if new:
                self.goal_orbit, self._orbit_t0 = g.orbit, None
                self.goal_route, self._route_leg = g.route, 0
                what = ""
                if g.orbit is not None:
                    what = (f" moving on an ellipse {g.orbit.semi_axes_m[0]:g} x {g.orbit.semi_axes_m[1]:g} m, "
                            f"period {g.orbit.period_s:g} s, from")
                elif g.route is not None:
                    what = (f" a route of {len(g.route.waypoints_m)} waypoints"
                            f"{' (looped)' if g.route.loop else ''}, the first")
                self._event(f"goal {g.goal_id} accepted:{what} {tuple(round(c, 3) for c in g.pos_enu_m)}")
        cmd: Command | None = None
        while True:
            try:
                c = self.ground.commands.get_nowait()
            except queue.Empty:
                break
            cmd = Command(c.command)
            self._event(f"operator command {c.command}")
        return cmd

    def _move_goal(self, now: float | None) -> None:
        """A moving goal (``GoalOrbit``) at ``now``: it starts moving on the first cycle after the planner
        took over with it (simulated time in lock-step, so a seed repeats), and waits at its start before."""
        orbit = self.goal_orbit
        if orbit is None or now is None:
            return
        if self._orbit_t0 is None and self.fsm.state is FlightState.NMPC:
            self._orbit_t0 = now
        tau = 0.0 if self._orbit_t0 is None else now - self._orbit_t0
        self.goal = np.asarray(orbit.position(tau), float)

    def _advance_route(self, est: Estimate | None) -> None:
        """A route's next leg once the estimate is within its tolerance of this leg's waypoint (the
        vehicle's own clock: a lock-step run repeats). Without ``loop`` the last waypoint stays the goal."""
        route = self.goal_route
        if route is None or est is None or self.goal is None or self.fsm.state is not FlightState.NMPC:
            return
        if float(np.linalg.norm(est.pos_enu_m - np.asarray(route.waypoints_m[self._route_leg], float))) \
                > route.tolerance_m:
            return
        n = len(route.waypoints_m)
        if self._route_leg + 1 >= n and not route.loop:
            return
        self._route_leg = (self._route_leg + 1) % n
        self.goal = np.asarray(route.waypoints_m[self._route_leg], float)
        self._event(f"route leg {self._route_leg + 1}/{n}: {tuple(round(float(c), 3) for c in self.goal)}")

    def cycle(self) -> Decision:
        t0 = time.perf_counter()
        now = self._now()
        cmd = self._take_operator_input()
        self._move_goal(now)
        tel = self.link.telemetry()
        est: Estimate | None = None
        est_plan: Estimate | None = None
        with self._lock:
            if now is not None and self.estimator.initialised:
                # a look-ahead that commits nothing: frames stamped before `now` may still be on their way
                est = self.estimator.estimate(now)
                # lag compensation: the setpoint sent now acts at now + lag, on the state the setpoints
                # already sent lead to by then (they are in the estimator's command record)
                est_plan = self.estimator.estimate(now + self.cfg.actuation_lag_s) \
                    if self.cfg.actuation_lag_s > 0 else est
        if self._yaw_ned is None and tel.attitude_t_s > -math.inf:
            # the heading at start, from ATTITUDE itself: taken at the first HEARTBEAT (before any ATTITUDE
            # had come) it read 0, and every flight began with an unasked 90-degree yaw after the take-off
            self._yaw_ned = tel.attitude_ned_rad[2]
        self._advance_route(est)
        # a moving goal that has not started is never reached: it starts when the planner takes over, and a
        # vehicle hovering at its start point (VI-B.2 takes off there) otherwise waited for a drift of 0.2 m
        # (two people: the task began 3.75 to 16 s into the flight, once 43.5 s, instead of by 4.2 s)
        waiting_orbit = self.goal_orbit is not None and self._orbit_t0 is None
        goal_reached = bool(est is not None and self.goal is not None and not waiting_orbit
                            and np.linalg.norm(est.pos_enu_m - self.goal) < self.cfg.goal_tolerance_m)
        link_age = self.ground.ground_link_age_s()
        link_lost = link_age > self.cfg.failsafe.link_lost_after_s
        has_goal = self.goal is not None and not (link_lost and goal_reached)
        ws = self.planner_config.workspace
        ws_lo, ws_hi = np.asarray(ws.min_enu_m, float), np.asarray(ws.max_enu_m, float)
        outside = 0.0
        if est is not None:
            outside = float(np.linalg.norm(np.maximum(ws_lo - est.pos_enu_m, 0.0)
                                           + np.maximum(est.pos_enu_m - ws_hi, 0.0)))
        inputs = Inputs(
            t_s=now if now is not None else time.monotonic(), autopilot_mode=tel.mode, armed=tel.armed,
            landed=tel.landed, altitude_m=float(est.pos_enu_m[2]) if est is not None else None,
            mocap_age_s=self._mocap_age_s(now),
            planner_failures=max(self.planner.consecutive_failures, self._raised_in_a_row),
            ground_link_age_s=link_age, goal_reached=goal_reached, has_goal=has_goal,
            outside_workspace_m=outside, battery_low=0 <= tel.battery_remaining_pct < 15, command=cmd,
            speed_m_s=float(np.linalg.norm(est.vel_enu_m_s)) if est is not None else 0.0,
            hold_distance_m=float(np.linalg.norm(est.pos_enu_m - self.hold_point))
            if est is not None and self.hold_point is not None and self.fsm.state is FlightState.HOVER else math.inf)
        prev_state = self.fsm.state
        if prev_state in (FlightState.IDLE, FlightState.ARMING) and est is not None:
            self._ground_xy = est.pos_enu_m[0:2].copy()
        decision = self.fsm.update(inputs)
        for e in decision.events:
            self._event(e)
        if decision.state is FlightState.HOVER and prev_state is not FlightState.HOVER and est is not None \
                and not (prev_state is FlightState.RETURN and self.hold_point is not None):  # that one is inside
            self.hold_point = self.goal.copy() if (self.goal is not None and goal_reached) \
                else est.pos_enu_m.copy()
            if prev_state is FlightState.TAKEOFF:  # settle at the take-off height, not where take-off ended,
                self.hold_point[2] = self.cfg.failsafe.takeoff_altitude_m
                if self._ground_xy is not None:  # and above the spot it took off from (wind drifts the climb)
                    self.hold_point[0:2] = self._ground_xy
        if decision.state is FlightState.RETURN and prev_state is not FlightState.RETURN and est is not None:
            inset = np.minimum(self.cfg.failsafe.geofence_return_inset_m, (ws_hi - ws_lo) / 2)
            self.hold_point = np.clip(est.pos_enu_m, ws_lo + inset, ws_hi - inset)
        if decision.state is FlightState.NMPC and link_lost and goal_reached:
            self.hold_point = self.goal
        self._request(decision.request)

        setpoint: Setpoint | None = None
        plan: PlanResult | None = None
        self._raised_now = None
        if decision.setpoint is SetpointSource.LEVEL_HOLD:
            setpoint = self._hold_setpoint(now)
        elif decision.setpoint in (SetpointSource.PLANNER, SetpointSource.POSITION_HOLD) and est is not None:
            target = self.goal if decision.setpoint is SetpointSource.PLANNER else self.hold_point
            if target is None:
                target = est.pos_enu_m
            assert est_plan is not None
            lag = self.cfg.actuation_lag_s
            force = est_plan.disturbance_n if self.cfg.use_disturbance_estimate else None
            self._sync_cable_length(est_plan)
            try:
                if any(a <= (now or 0.0) < b for a, b in self.cfg.inject_planner_error):
                    raise RuntimeError("injected planner fault")
                plan = self.planner.solve(est_plan.x, target, self._obstacles((now or 0.0) + lag),
                                          disturbance_n=force, t_budget_s=self._planner_budget_s)
            except Exception as exc:  # a planner fault must not end the process in flight: a failed solve
                self._planner_raised(exc)
                setpoint = self._hold_setpoint(now)
            else:
                self._raised_in_a_row = 0
                extra = sum(x for a, b, x in self.cfg.inject_planner_overrun if a <= (now or 0.0) < b)
                if extra > 0:  # an injected fault: the planner step overruns
                    time.sleep(extra / 1000.0)
                self.stats.solve_ms.append(plan.solve_time_s * 1e3)
                if not plan.status.fresh:
                    self.stats.planner_failures += 1
                setpoint = plan.u0
                self.last_plan = plan
                if plan.status.fresh:
                    self._tail = (now or 0.0, plan.u_traj.copy())
        sent = False
        if setpoint is not None and self._yaw_ned is not None:
            error = refused = ""
            # the mocap thread waits while the setpoint is sent and recorded: a frame that the setpoint
            # lets the (lock-step) simulator produce must not be fused before the estimator knows of it
            with self._lock:
                try:
                    t_boot_ms = int((now or 0.0) * 1000)
                    self.link.send_attitude(setpoint, self._yaw_ned, t_boot_ms)
                    sent = True
                except (LinkError, ValueError) as exc:
                    error = f"setpoint not sent: {exc}"
                if sent:
                    self.stats.setpoints_sent += 1
                    refused = self._record_command_locked(now, setpoint.as_array())
            if not sent:
                self._event(error)
            elif refused:
                self._event(refused)
        else:
            if setpoint is not None and not self._warned_no_heading:
                self._warned_no_heading = True
                self._event("no setpoint sent: no ATTITUDE from the autopilot yet, so no heading to hold "
                            "(stream it: SRn_EXTRA1, deploy/ardupilot; or set hold_yaw_ned_deg)")
            self._record_command(now, self._autopilot_own_command(est))
        latency_ms = math.nan
        pose = self._last_vehicle_pose
        if sent and pose is not None and pose.capture_unix_s is not None:
            latency_ms = (time.time() - pose.capture_unix_s) * 1e3
            self.stats.latency_ms.append(latency_ms)
        if not self.cfg.lockstep and pose is not None:
            self.stats.mocap_lag_ms.append(self._arrival.lag_s * 1e3)
        loop_ms = (time.perf_counter() - t0) * 1e3
        self.stats.loop_ms.append(loop_ms)
        self.stats.cycles += 1
        if loop_ms > self.period_s * 1e3:
            self.stats.deadline_misses += 1
            if time.monotonic() - self._last_overrun_event > 1.0:  # at most one event a second
                self._last_overrun_event = time.monotonic()
                self._event(f"deadline missed: cycle took {loop_ms:.0f} ms of {self.period_s * 1e3:.0f} ms "
                            f"({self.stats.deadline_misses} misses)")
        self._publish(now, decision, tel.mode, tel.armed, est, plan, loop_ms, latency_ms, link_age)
        self._log_cycle(now, decision, est, plan, setpoint, loop_ms, latency_ms, tel.mode, sent)
        # lock-step: advance simulated time once there is a flight (or an armed vehicle to take over)
        self._stepping = self._stepping or decision.state is not FlightState.IDLE or tel.armed
        return decision

    def _planner_raised(self, exc: Exception) -> None:
        """A solve that raised (a bug, a numerical fault, a state the planner refuses): counted as a failed
        solve, so that the failsafe's planner rule applies (HOLD after ``planner_fail_hold_count`` in a row, then
        LAND); reported as an event (the first of a run of them, then at most one a second) with its traceback
        on stderr. The caller flies HOLD's setpoint meanwhile."""
        self._raised_in_a_row += 1
        self._raised_now = f"{type(exc).__name__}: {str(exc)[:200]}"
        self.stats.planner_failures += 1
        if self._raised_in_a_row == 1 or time.monotonic() - self._last_raised_event > 1.0:
            self._last_raised_event = time.monotonic()
            self._event(f"planner raised {self._raised_now} ({self._raised_in_a_row} in a row)")
            traceback.print_exception(exc, file=sys.stderr)

    def _hold_setpoint(self, now: float | None) -> Setpoint:
        """HOLD: the rest of the last fresh plan while it lasts, then level at zero climb rate.

        The plan was made from a trusted state at most a few cycles ago and brakes inside the workspace and
        clear of the obstacles as predicted; levelling at once let a vehicle caught at 2 m/s drift 2 m under
        drag in a 1.5 s mocap outage, its payload to the end wall."""
        if self._tail is not None and now is not None:
            t_plan, u = self._tail
            k = round((now - t_plan) / self.planner_config.dt_s)
            if 1 <= k < len(u):
                return Setpoint(*(float(v) for v in u[k]))
        return Setpoint(0.0, 0.0, 0.0)

    def _autopilot_own_command(self, est: Estimate | None) -> np.ndarray:
        """What the estimator's input model is told while we send no setpoint (take-off, landing, the
        pilot): level, and a climb-rate command equal to the climb rate seen. The autopilot then flies its
        own position controller; a zero command told the input model that a take-off climbing at 0.8 m/s
        was about to stop, and the plan that took over from that state braked too hard (the vehicle sank
        0.2 m after the take-off, the payload to the floor)."""
        if est is None:
            return np.zeros(3)
        lim = self.planner_config.limits.climb_rate_max_m_s
        return np.array([0.0, 0.0, float(np.clip(est.vel_enu_m_s[2], -lim, lim))])

    def _record_command(self, now: float | None, u: np.ndarray) -> None:
        """Tell the estimator what was commanded; a refused command is an event, never a crash."""
        with self._lock:
            refused = self._record_command_locked(now, u)
        if refused:
            self._event(refused)

    def _record_command_locked(self, now: float | None, u: np.ndarray) -> str:
        """:meth:`_record_command` with ``self._lock`` held; returns the refusal ("" if kept)."""
        try:
            self.estimator.record_command(now if now is not None else 0.0, u)
        except EstimatorInputError as exc:
            return f"estimator refused the command record: {exc}"
        return ""

    # --- output ----------------------------------------------------------------------------------------
    def _nearest_clearance(self, est: Estimate | None, now: float) -> float:
        if est is None:
            return math.inf
        from onboard.model import payload_position

        best = math.inf
        p_l = payload_position(est.x, self.vehicle)
        for ob in self._obstacles(now):
            half = ob.size_m / 2
            for p in (est.pos_enu_m, p_l):
                d = np.maximum(np.abs(p - ob.center_enu_m) - half, 0.0)
                best = min(best, float(np.linalg.norm(d)))
        return best

    def _publish(self, now: float | None, d: Decision, mode: str, armed: bool, est: Estimate | None,
                 plan: PlanResult | None, loop_ms: float, latency_ms: float, link_age: float) -> None:
        stamp = now if now is not None else 0.0
        if est is not None:
            from onboard.model import payload_position

            p_l = payload_position(est.x, self.vehicle)
            self.ground.publish("state", wire.VehicleState(
                stamp_s=stamp, flight_state=d.state.value, autopilot_mode=mode, armed=armed,
                pos_enu_m=_v3(est.pos_enu_m), vel_enu_m_s=_v3(est.vel_enu_m_s),
                payload_pos_enu_m=_v3(p_l), swing_rad=(float(est.swing_rad[0]),
                                                                     float(est.swing_rad[1])),
                estimator_healthy=est.healthy,
                goal_enu_m=_v3(self.goal) if self.goal is not None else None,
                goal_id=self.goal_id))
        if plan is not None:
            self.ground.publish("plan", wire.PlanMsg(
                stamp_s=stamp, dt_s=self.planner_config.dt_s,
                quad_enu_m=[_v3(r) for r in plan.x_traj[:, 6:9]],
                payload_enu_m=[_v3(r) for r in plan.payload_traj],
                status=plan.status.name))
        age = self._mocap_age_s(now)
        self.ground.publish("status", wire.StatusMsg(
            stamp_s=stamp, flight_state=d.state.value, link_ok=link_age <= self.cfg.failsafe.link_lost_after_s,
            mocap_age_s=min(age, 1e9), solve_ms=plan.solve_time_s * 1e3 if plan is not None else 0.0,
            planner_status=plan.status.name if plan is not None else "RAISED" if self._raised_now else "NONE",
            planner_failures=max(self.planner.consecutive_failures, self._raised_in_a_row), loop_ms=loop_ms,
            deadline_misses=self.stats.deadline_misses,
            latency_ms=latency_ms if math.isfinite(latency_ms) else 0.0,
            nearest_clearance_m=min(self._nearest_clearance(est, stamp), 1e9),
            wire_malformed=self.ground.mocap_malformed() + self.ground.counters.queries_malformed,
            goal_id=self.goal_id))

    def _log_cycle(self, now: float | None, d: Decision, est: Estimate | None, plan: PlanResult | None,
                   sp: Setpoint | None, loop_ms: float, latency_ms: float, mode: str, sent: bool) -> None:
        if self.log is None:
            return
        tel = self.link.telemetry()
        rec: dict[str, Any] = {
            "autopilot_attitude_ned_rad": tel.attitude_ned_rad if tel.attitude_t_s > -math.inf else None,
            "autopilot_vel_ned_m_s": tel.vel_ned_m_s,
            "t_s": now, "wall_unix_s": time.time(), "state": d.state.value, "setpoint_source": d.setpoint.value,
            "autopilot_mode": mode, "loop_ms": loop_ms, "latency_ms": latency_ms,
            "deadline_misses": self.stats.deadline_misses,
            "goal_enu_m": self.goal, "goal_id": self.goal_id,
            "setpoint": None if sp is None else {"pitch_cmd_rad": sp.pitch_cmd_rad, "roll_cmd_rad": sp.roll_cmd_rad,
                                                 "climb_rate_cmd_m_s": sp.climb_rate_cmd_m_s},
            "setpoint_sent": sent,  # false: computed, not sent (no heading yet, a link error, or none due)
            "mocap_age_s": self._mocap_age_s(now),
        }
        if not self.cfg.lockstep:
            rec["mocap_lag_s"] = self._arrival.lag_s  # how late the newest pose arrived (in the age above)
        if est is not None:
            rec["estimate"] = {"x": est.x, "cov_diag": est.cov_diag, "healthy": est.healthy, "nis": est.nis,
                               "age_s": est.age_s, "disturbance_n": est.disturbance_n,
                               "cable_length_m": est.cable_length_m}
        if self._raised_now is not None and plan is None:
            rec["planner_error"] = self._raised_now  # counted as a failed solve (mavp.sim.metrics)
        if plan is not None:
            rec["plan"] = {"status": plan.status.name, "iterations": plan.iterations,
                           "solve_ms": plan.solve_time_s * 1e3, "max_slack": plan.max_slack,
                           "physical_violation": plan.physical_violation,
                           "consecutive_failures": plan.consecutive_failures, "cost": plan.cost,
                           "quad_enu_m": plan.x_traj[:, 6:9], "payload_enu_m": plan.payload_traj,
                           "obstacles_used": list(plan.obstacles_used),
                           "message": plan.message}  # the method's note, and a refuge or detour taken
        self.log.record("/onboard/cycle", rec)
        self.scene(now, est, plan, self._obstacles(now) if now is not None else [], self.goal,
                   self._last_vehicle_pose)

    # --- main ------------------------------------------------------------------------------------------
    def open(self, timeout_s: float = 30.0) -> None:
        self.ground.open()
        self.link.open(timeout_s=timeout_s)
        if self.cfg.ekf_origin_lat_lon_alt is not None:
            self.link.send_ekf_origin(*self.cfg.ekf_origin_lat_lon_alt)
        try:
            self.link.load_climb_mapping()
        except LinkError as exc:
            self._event(f"WPNAV_SPEED_UP/DN not read ({exc}); using ArduCopter defaults 250/150 cm/s")

    def close(self) -> None:
        self.link.close()
        self.ground.close()
        if self.log is not None:
            self.log.record("/onboard/summary", self.stats.summary())
            self.log.close()

    def _lockstep_advance(self, sent_setpoint: bool) -> None:
        """Wait for the bridge's end-of-period marker (and step it when we sent no setpoint)."""
        before = self._sim_t  # the last period's marker: the new one may already be in (no race)
        if not sent_setpoint:
            self.link.command(MAV_CMD_USER_1, (1.0,), timeout_s=5.0, retries=0)
        deadline = time.monotonic() + 5.0
        while self.link.telemetry().time_boot_s <= before and time.monotonic() < deadline:
            time.sleep(0.0005)
        tel = self.link.telemetry()
        self._sim_t = tel.time_boot_s
        # the period's mocap frames were published before the marker (MOCAP_SEQ says up to which one):
        # wait until they have come through (the ground station relays them), so that simulated time never
        # runs ahead of the mocap stream however loaded the machine is
        wait_until = time.monotonic() + self._mocap_wait_s
        while self.ground.max_frame_seq < tel.mocap_seq and time.monotonic() < wait_until:
            time.sleep(0.0002)
        if self.ground.max_frame_seq < tel.mocap_seq:
            if self._mocap_wait_s > LOCKSTEP_MOCAP_WAIT_SHORT_S:
                self._event(f"lock-step: mocap frame {tel.mocap_seq} not delivered within "
                            f"{self._mocap_wait_s:.0f} s (relay down?): waiting briefly from now on")
            self._mocap_wait_s = LOCKSTEP_MOCAP_WAIT_SHORT_S  # a dead relay must not stall simulated time
        else:
            self._mocap_wait_s = LOCKSTEP_MOCAP_WAIT_S

    def run(self, stop: threading.Event, duration_s: float | None = None) -> dict[str, Any]:
        worker = threading.Thread(target=self._request_worker, args=(stop,), daemon=True)
        self.open()
        worker.start()
        self._sim_t = self.link.telemetry().time_boot_s
        self._event(f"onboard up: {self.cfg.namespace} on {self.cfg.link}, lockstep={self.cfg.lockstep}")
        t_start = time.monotonic()
        next_t = time.monotonic()
        try:
            while not stop.is_set():
                sent_before = self.stats.setpoints_sent
                self.cycle()
                if duration_s is not None and (self._now() or 0.0) >= duration_s and self.cfg.lockstep:
                    break
                if duration_s is not None and not self.cfg.lockstep and time.monotonic() - t_start > duration_s:
                    break
                if self.cfg.lockstep:
                    if self._stepping:
                        self._lockstep_advance(self.stats.setpoints_sent > sent_before)
                    else:
                        time.sleep(self.period_s / 4)
                else:
                    next_t += self.period_s
                    delay = next_t - time.monotonic()
                    if delay > 0:
                        time.sleep(delay)
                    else:
                        next_t = time.monotonic()  # fell behind: do not burst to catch up
                    # phase-lock to the mocap stream: start the cycle on the next vehicle frame (at most one
                    # 120 Hz frame period later), so the setpoint is computed from a fresh measurement
                    self._frame_event.clear()
                    self._frame_event.wait(timeout=PHASE_LOCK_WAIT_S)
        finally:
            self.close()
        return self.stats.summary()
