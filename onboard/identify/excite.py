"""``mavp excite``: fly the identification inputs in GUIDED and log them for ``mavp identify``.

A standalone MAVLink client (:class:`onboard.link.session.VehicleSession`) with mocap over Zenoh
(:class:`mavp.wire.MocapSubscriber`). The flight, after :class:`~onboard.identify.signals.ExcitationConfig`:

    GUIDED, arm, take off to takeoff_alt_m;  hold settle_s at the hold point;
    for each channel, for each run:  hold settle_s  ->  excite  ->  recover (hold until back within
        recover_tolerance_m of the hold point, or recover_timeout_s);
    LAND

While one channel is excited (its command is the excitation signal alone, open loop), the other two hold
the hold point with a simple outer loop (:class:`~onboard.identify.signals.HoldGains`) on mocap position
and a velocity from a line fit to the last 0.15 s of poses. Every cycle is checked: the vehicle inside
the safety box, mocap fresher than ``mocap_timeout_s``, tilt below ``max_tilt_abort_deg``, the autopilot
in GUIDED and armed. Any failure aborts: LAND is commanded at once and :class:`ExciteAborted` raised
(the log keeps the runs flown so far).

The log (:class:`mavp.flightlog.FlightLog`, process ``excite``) uses the onboard log's records, so
``mavp identify`` reads either: ``/onboard/cycle`` with ``t_s`` (mocap clock), ``setpoint``, plus
``excitation: {channel, run, phase}``; every mocap pose as ``/mocap/<body>`` (:func:`mavp.mocaplog.log_mocap`);
``/events``; ``/meta/excite`` (the configuration).

Clocks: in lock-step (``mavp bridge --lockstep``) each SET_ATTITUDE_TARGET advances the simulator one
period and the period's end (LOCAL_POSITION_NED) is awaited; take-off and landing are stepped with
MAV_CMD_USER_1. ``t_s`` is then the simulated time at which the setpoint was applied. In real time the
loop runs at ``rate_hz`` and tells time as the newest vehicle pose's stamp plus the wall time since.
"""

from __future__ import annotations

import math
import queue
import time
from collections import deque
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from mavp import frames
from mavp.flightlog import FlightLog
from mavp.mocaplog import log_mocap
from mavp.wire import MocapPose, MocapSubscriber
from onboard.identify.signals import ExcitationConfig
from onboard.link.session import CommandResult, CopterMode, LinkError, VehicleSession
from onboard.planner.types import Setpoint

MAV_CMD_USER_1 = 31010
G_M_S2 = 9.81
VEL_WINDOW_S = 0.15
STEP_CHUNK = 10        # lock-step periods per MAV_CMD_USER_1 during take-off and landing


class ExciteAborted(RuntimeError):
    """The excitation flight was aborted (left the safety box, lost mocap or the link, ...); LAND sent."""


@dataclass(frozen=True)
class VehicleFix:
    t_s: float
    pos_enu_m: np.ndarray
    vel_enu_m_s: np.ndarray
    tilt_rad: float


class MocapTracker:
    """Latest vehicle pose, velocity by a line fit over the last VEL_WINDOW_S; every pose kept for logging."""

    def __init__(self, body: str = "vehicle") -> None:
        self.body = body
        self.inbox: queue.Queue[MocapPose] = queue.Queue()
        self._hist: deque[tuple[float, np.ndarray]] = deque()
        self.last: MocapPose | None = None
        self.last_rx_monotonic = -math.inf

    def on_pose(self, pose: MocapPose) -> None:   # Zenoh thread: just queue
        self.inbox.put(pose)

    def drain(self, log: FlightLog | None) -> int:
        n = 0
        while True:
            try:
                pose = self.inbox.get_nowait()
            except queue.Empty:
                return n
            n += 1
            if log is not None:
                log_mocap(log, pose)
            if pose.body != self.body or pose.q_wxyz_body_to_enu is None:
                continue
            if self.last is not None and pose.stamp_s <= self.last.stamp_s:
                continue
            self.last, self.last_rx_monotonic = pose, time.monotonic()
            self._hist.append((pose.stamp_s, np.asarray(pose.pos_enu_m, float)))
            while self._hist and self._hist[0][0] < pose.stamp_s - VEL_WINDOW_S:
                self._hist.popleft()

    def fix(self) -> VehicleFix | None:
        if self.last is None:
            return None
        ts = np.array([h[0] for h in self._hist])
        ps = np.array([h[1] for h in self._hist])
        vel = np.polyfit(ts - ts[-1], ps, 1)[0] if ts.size >= 3 else np.zeros(3)
        q = self.last.q_wxyz_body_to_enu
        assert q is not None
        up = frames.quat_to_rotmat(frames.quat_normalize(q)) @ np.array([0.0, 0.0, 1.0])
        return VehicleFix(self.last.stamp_s, np.asarray(self.last.pos_enu_m, float), vel,
                          math.acos(max(-1.0, min(1.0, float(up[2])))))


class ExcitationFlight:
    """One excitation flight over an open :class:`VehicleSession` and a Zenoh session (see module doc)."""

    def __init__(self, cfg: ExcitationConfig, session: VehicleSession, zenoh_session: Any, vehicle_name: str,
                 log: FlightLog, lockstep: bool = False, echo: Any = print) -> None:
        self.cfg, self.link, self.log, self.lockstep, self.echo = cfg, session, log, lockstep, echo
        self.mocap = MocapTracker()
        self._sub = MocapSubscriber(zenoh_session, vehicle_name, callback=self.mocap.on_pose)
        self.hold_point = np.zeros(3)
        self.yaw_ned_rad = 0.0
        self.cycles = 0
        self._next_wall = time.monotonic()
        self._last_hb = -math.inf

    def close(self) -> None:
        self._sub.close()

    # --- clock and state -------------------------------------------------------------------------------
    def _sim_t(self) -> float:
        return self.link.telemetry().time_boot_s

    def now(self) -> float:
        if self.lockstep:
            return self._sim_t()
        last = self.mocap.last
        if last is None:
            return math.nan
        return last.stamp_s + (time.monotonic() - self.mocap.last_rx_monotonic)

    def _wait_mocap(self, t_s: float, timeout_s: float) -> None:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            self.mocap.drain(self.log)
            if self.mocap.last is not None and self.mocap.last.stamp_s >= t_s - 1e-3:
                return
            time.sleep(0.0005)

    def _advance(self, sent_setpoint: bool, periods: int = 1, before: float | None = None) -> None:
        """Lock-step: step (unless a setpoint already did), await the marker and the period's mocap.
        ``before`` is the simulated time read before the setpoint was sent (its marker may already be in).
        Real time: sleep to the next tick."""
        if time.monotonic() - self._last_hb > 1.0:
            self._last_hb = time.monotonic()
            self.link.heartbeat()
        if self.lockstep:
            if before is None:
                before = self._sim_t()
            if not sent_setpoint and self.link.command(MAV_CMD_USER_1, (float(periods),), timeout_s=10.0,
                                                       retries=0) is not CommandResult.ACCEPTED:
                raise LinkError("the simulator did not acknowledge a lock-step step command")
            deadline = time.monotonic() + 5.0
            while self._sim_t() <= before + 1e-6 and time.monotonic() < deadline:
                time.sleep(0.0002)
            if self._sim_t() <= before + 1e-6:
                raise LinkError("no end-of-period marker (LOCAL_POSITION_NED) from the lock-step simulator")
            self._wait_mocap(self._sim_t(), 0.1)
        else:
            self._next_wall += periods / self.cfg.rate_hz
            time.sleep(max(0.0, self._next_wall - time.monotonic()))
            self.mocap.drain(self.log)

    def _fix(self) -> VehicleFix:
        self.mocap.drain(self.log)
        fix = self.mocap.fix()
        if fix is None:
            raise ExciteAborted("no mocap pose of the vehicle")
        age = (self._sim_t() - fix.t_s) if self.lockstep else (time.monotonic() - self.mocap.last_rx_monotonic)
        if age > self.cfg.mocap_timeout_s:
            raise ExciteAborted(f"mocap is {age:.2f} s old (limit {self.cfg.mocap_timeout_s} s)")
        return fix

    def _check(self, fix: VehicleFix) -> None:
        box = self.cfg.safety_box
        if not box.contains([float(v) for v in fix.pos_enu_m]):
            raise ExciteAborted(f"left the safety box at {np.round(fix.pos_enu_m, 2).tolist()} "
                                f"(box {box.min_m} .. {box.max_m})")
        if fix.tilt_rad > math.radians(self.cfg.max_tilt_abort_deg):
            raise ExciteAborted(f"tilt {math.degrees(fix.tilt_rad):.1f} deg above {self.cfg.max_tilt_abort_deg}")
        tel = self.link.telemetry()
        if tel.mode != CopterMode.GUIDED.name or not tel.armed:
            raise ExciteAborted(f"autopilot left GUIDED/armed (mode {tel.mode}, armed {tel.armed})")

    # --- control ---------------------------------------------------------------------------------------
    def hold_command(self, fix: VehicleFix) -> Setpoint:
        """Position hold at the hold point (HoldGains), model convention."""
        g = self.cfg.hold
        a = g.kp_xy * (self.hold_point[:2] - fix.pos_enu_m[:2]) - g.kd_xy * fix.vel_enu_m_s[:2]
        pitch, roll = math.atan(a[0] / G_M_S2), -math.atan(a[1] / G_M_S2)
        lim = math.radians(g.max_tilt_deg)
        tilt = math.hypot(pitch, roll)
        if tilt > lim:
            pitch, roll = pitch * lim / tilt, roll * lim / tilt
        climb = float(np.clip(g.kp_z * (self.hold_point[2] - fix.pos_enu_m[2]), -g.max_climb_m_s, g.max_climb_m_s))
        return Setpoint(pitch, roll, climb)

    def _cycle(self, channel: str | None, run: int, phase: str, excitation: float | None) -> VehicleFix:
        fix = self._fix()
        self._check(fix)
        t = self.now()
        sp = self.hold_command(fix)
        if channel is not None and excitation is not None:
            u = sp.as_array()
            u[("pitch", "roll", "climb").index(channel)] = excitation
            sp = Setpoint.from_array(u)
        before = self._sim_t()
        self.link.send_attitude(sp, self.yaw_ned_rad, time_boot_ms=int(max(t, 0.0) * 1000))
        self.log.record("/onboard/cycle", {
            "t_s": t, "wall_unix_s": time.time(), "state": "excite", "setpoint_source": "excite",
            "setpoint": {"pitch_cmd_rad": sp.pitch_cmd_rad, "roll_cmd_rad": sp.roll_cmd_rad,
                         "climb_rate_cmd_m_s": sp.climb_rate_cmd_m_s},
            "excitation": {"channel": channel, "run": run, "phase": phase},
            "pos_enu_m": fix.pos_enu_m, "vel_enu_m_s": fix.vel_enu_m_s})
        self.cycles += 1
        self._advance(sent_setpoint=True, before=before)
        return fix

    def _hold_for(self, duration_s: float, channel: str | None, run: int, phase: str) -> None:
        t0 = self.now()
        while self.now() - t0 < duration_s - 1e-6:
            self._cycle(channel, run, phase, None)

    def _excite(self, channel: str, run: int) -> None:
        t0 = self.now()
        dur = self.cfg.excitation_duration_s(channel)
        while (tr := self.now() - t0) < dur - 1e-6:
            self._cycle(channel, run, "excite", self.cfg.excitation(channel, tr))

    def _recover(self, channel: str, run: int) -> None:
        t0 = self.now()
        while self.now() - t0 < self.cfg.recover_timeout_s:
            fix = self._cycle(channel, run, "recover", None)
            if (np.linalg.norm(fix.pos_enu_m - self.hold_point) < self.cfg.recover_tolerance_m
                    and np.linalg.norm(fix.vel_enu_m_s) < 0.1):
                return
        self.event(f"{channel} run {run}: not back at the hold point after {self.cfg.recover_timeout_s} s")

    # --- phases ----------------------------------------------------------------------------------------
    def event(self, text: str) -> None:
        t = self.now()
        self.log.record("/events", {"t_s": t if math.isfinite(t) else None, "source": "excite", "text": text})
        self.echo(f"[excite] {text}")

    def _expect(self, what: str, result: CommandResult) -> None:
        if result is not CommandResult.ACCEPTED:
            raise LinkError(f"{what}: {result.value}")

    def take_off(self) -> None:
        self.link.load_climb_mapping()
        self._expect("GUIDED", self.link.set_mode(CopterMode.GUIDED))
        self._expect("arm", self.link.arm())
        self._expect("take-off", self.link.takeoff(self.cfg.takeoff_alt_m))
        self.yaw_ned_rad = self.link.telemetry().attitude_ned_rad[2]
        self.event(f"take-off to {self.cfg.takeoff_alt_m} m")
        t0 = time.monotonic()
        while True:
            self._advance(sent_setpoint=False, periods=STEP_CHUNK)
            fix = self.mocap.fix()
            if fix is not None and fix.pos_enu_m[2] >= 0.95 * self.cfg.takeoff_alt_m \
                    and abs(fix.vel_enu_m_s[2]) < 0.1:
                break
            if time.monotonic() - t0 > 60.0:
                raise ExciteAborted("take-off did not reach its altitude")
        self.hold_point = (np.asarray(self.cfg.hold_point_enu_m, float) if self.cfg.hold_point_enu_m is not None
                           else np.array([fix.pos_enu_m[0], fix.pos_enu_m[1], self.cfg.takeoff_alt_m]))
        if not self.cfg.safety_box.contains([float(v) for v in self.hold_point]):
            raise ExciteAborted(f"hold point {self.hold_point.tolist()} is outside the safety box")

    def land(self, timeout_s: float = 60.0) -> None:
        self.link.set_mode(CopterMode.LAND)
        t0 = time.monotonic()
        while self.link.telemetry().armed and time.monotonic() - t0 < timeout_s:
            self._advance(sent_setpoint=False, periods=STEP_CHUNK)
        self.event("landed" if not self.link.telemetry().armed else "landing: still armed at the timeout")

    def fly(self) -> None:
        """The whole flight; raises :class:`ExciteAborted` (after commanding LAND) on any safety failure."""
        self.log.record("/meta/excite", {"config": self.cfg.model_dump(mode="json"), "lockstep": self.lockstep})
        try:
            self.take_off()
            self._hold_for(self.cfg.settle_s, None, 0, "hold")
            for ch in self.cfg.channels:
                for run in range(self.cfg.runs):
                    self.event(f"{ch} run {run}")
                    self._hold_for(self.cfg.settle_s, ch, run, "settle")
                    self._excite(ch, run)
                    self._recover(ch, run)
        except (ExciteAborted, LinkError) as exc:
            self.event(f"ABORT: {exc}; landing")
            try:
                self.land(timeout_s=30.0)
            except (LinkError, ExciteAborted) as exc2:   # pragma: no cover - the link is gone
                self.event(f"landing after the abort failed: {exc2}")
            raise ExciteAborted(str(exc)) from exc
        if self.cfg.land_at_end:
            self.land()


def run_excitation(cfg: ExcitationConfig, link_uri: str, zenoh_connect: list[str], vehicle_name: str,
                   out: Path, lockstep: bool = False, zenoh_listen: list[str] | None = None,
                   signing_key: bytes | None = None, echo: Any = print) -> Path:
    """Open the links, fly, close; returns the log path (written even when the flight aborts)."""
    import zenoh

    from mavp.zenoh_config import peer_config

    session = VehicleSession(link_uri, signing_key=signing_key)
    session.open(timeout_s=30.0)
    log = FlightLog(out, process="excite")
    try:
        with zenoh.open(peer_config(listen=list(zenoh_listen or []), connect=list(zenoh_connect))) as z:
            flight = ExcitationFlight(cfg, session, z, vehicle_name, log, lockstep, echo)
            try:
                flight.fly()
            finally:
                flight.close()
                echo(f"[excite] {flight.cycles} cycles; log {out}")
    finally:
        log.close()
        session.close()
    return out
