"""The bridge process: plant + world + emulated mocap + ArduCopter-like autopilot behind MAVLink.

One loop owns simulated time. Each physics step (at most ``sim_dt_s``, split at mocap frame times so
frames fall on their exact grid):

    autopilot.update(truth) -> u;  plant.step(u);  world.step;  GroundTruthRecorder.record;
    mocap.capture; publish the mocap frames now due (Zenoh, if endpoints are configured)

then the MAVLink streams due on simulated time are sent (after every step, also when a real-time loop
that fell behind steps several at once, so each goes out stamped at the time it was due). Commands are
applied when they arrive, at the current simulated time.

Clocks
------
* **Real time** (default): simulated time follows the wall clock times ``speed`` (``--speed 4`` runs
  four times faster than real time). If the machine falls behind by more than 0.25 s of simulated time the
  loop drops the backlog (counted as ``overruns``) rather than racing to catch up.
* **Lock-step** (``--lockstep``): simulated time advances only when the controller asks:

  - every SET_ATTITUDE_TARGET addressed to this vehicle (valid or not) advances **one period**
    (``lockstep_period_s``, default 0.05 s) after being applied;
  - COMMAND_LONG ``MAV_CMD_USER_1`` (31010) with ``param1 = n`` advances n periods (n = 0 counts as 1)
    and is acknowledged with COMMAND_ACK (result ACCEPTED, progress 100) **after** the last of them, so
    a client can wait for that ACK;
  - after every period the bridge publishes the mocap frames of that period, sends the streams due,
    a NAMED_VALUE_INT ``MOCAP_SEQ`` with the newest published mocap ``frame_seq`` that carried the
    vehicle's pose (so a client can wait until that pose has reached it, e.g. through the ground station;
    the vehicle goes out last in its frame, so the frame's other bodies are then in too), and ends the
    period with exactly one ATTITUDE (on each link whose ATTITUDE stream is on: ``SRn_EXTRA1`` > 0 or a
    client's request) and then one LOCAL_POSITION_NED stamped with the new ``time_boot_ms``:
    LOCAL_POSITION_NED is the "step done" marker.
  - COMMAND_LONG ``MAV_CMD_USER_2`` (31011, "hold") with ``param1 = t`` [s of simulated time]: no period
    may end after t. Steps asked for meanwhile wait (in order; a multi-period step is served up to t).
    The command is acknowledged (ACCEPTED, progress 100, ``result_param2`` = t in ms) once a step is
    waiting at it: time stands at t (or where it was, if t had passed) and the stepping client has sent
    what it sends for that period (a SET_ATTITUDE_TARGET is applied as it arrives). ``param1 < 0``
    releases it (acknowledged at once) and the waiting steps are served. A test conductor uses it to act
    at an exact simulated time (``mavp sim``'s process faults), so a fault run repeats however loaded the
    machine is.
  - while it waits, HEARTBEAT keeps going at 1 Hz of wall time (so clients find and keep the link) and
    every other command (mode, arm, take-off, parameters) is handled at once without advancing time.

  The run is deterministic for a given config, seed and sequence of messages.

HEARTBEAT is always 1 Hz of wall time; every other stream runs on simulated time.

``--duration`` (simulated seconds) ends the run; SIGTERM/SIGINT end it too. At the end the ground truth
(:meth:`GroundTruthRecorder.summary`, a 10 Hz truth trajectory and loop counters) is written as JSON to
``--truth-out`` (non-finite numbers as null).
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import select
import signal
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from mavp import frames
from mavp.flightlog import jsonable
from mavp.wire import alive_key, mocap_key, sim_mocap_key
from onboard.model import hover_state, load_vehicle
from onboard.model.layout import SWING, SWING_RATE
from sim_bridge.autopilot import Autopilot, GuidedSub, Truth
from sim_bridge.clearance import GroundTruthRecorder
from sim_bridge.config import BridgeConfig
from sim_bridge.mavlink_server import MavlinkServer, Origin, Snapshot, StepRequest
from sim_bridge.mocap import MocapEmulator, MocapPublisher
from sim_bridge.params import ParamServer
from sim_bridge.plant import Plant
from sim_bridge.world import World

MAX_LAG_S = 0.25
TRAJECTORY_PERIOD_S = 0.02  # the truth trajectory written to --truth-out (50 Hz: time-to-goal to 20 ms)
LOCKSTEP_MARKERS = ("ATTITUDE", "LOCAL_POSITION_NED")


class Bridge:
    """The simulated vehicle and its MAVLink face; :meth:`run` is the process' main loop."""

    def __init__(self, config: BridgeConfig, mavlink_uris: list[str], lockstep: bool = False,
                 speed: float = 1.0, seed: int = 0, log: Callable[[str], None] | None = None,
                 signing_key: bytes | None = None) -> None:
        if not (math.isfinite(speed) and speed > 0):
            raise ValueError(f"speed must be a positive real-time factor, got {speed}")
        self.config = config
        self.lockstep = lockstep
        self.speed = float(speed)
        self._log = log or (lambda s: print(s, flush=True))
        self.stop_requested = False
        self.vehicle = load_vehicle(config.vehicle)
        yaw_ned = math.radians(config.initial_yaw_ned_deg)
        x0 = hover_state(position_m=config.start_pos_enu_m)
        self.plant = Plant(self.vehicle, config.fidelity, seed, x0=x0, yaw_rad=frames.yaw_ned_to_enu(yaw_ned))
        self.world = World.from_spec(config.world, seed)
        self.recorder = GroundTruthRecorder(self.plant.vehicle, config.world.workspace)
        self.mocap = MocapEmulator(config.fidelity.mocap, seed + 1)
        self.params = ParamServer(dict(config.params))
        self.autopilot = Autopilot(self.params, math.radians(config.max_tilt_deg), yaw_ned)
        o = config.origin
        if signing_key is None and config.signing_key_hex is not None:
            signing_key = bytes.fromhex(config.signing_key_hex)
        self.server = MavlinkServer(mavlink_uris, self.autopilot, self.params,
                                    Origin(o.lat_deg, o.lon_deg, o.alt_m), lockstep, self.log, signing_key)
        self._zenoh: Any = None
        self.publisher: MocapPublisher | None = None
        if config.zenoh_listen or config.zenoh_connect:
            import zenoh

            from mavp.zenoh_config import peer_config

            self._zenoh = zenoh.open(peer_config(listen=list(config.zenoh_listen),
                                                 connect=list(config.zenoh_connect)))
            key_fn = sim_mocap_key if config.mocap_topic == "sim" else mocap_key
            self.publisher = MocapPublisher(self._zenoh, config.vehicle_name, key_fn=key_fn)
            # so the ground station and tests see the simulator appear and vanish
            self._alive_token: Any = self._zenoh.liveliness().declare_token(alive_key(config.vehicle_name, "bridge"))
        self.steps = 0
        self.last_mocap_seq = -1
        self.overruns = 0
        self.lockstep_periods = 0
        self.trajectory: list[dict[str, Any]] = []
        self._next_traj_s = 0.0
        self._q_prev = self._q_ned()
        self._rates = np.zeros(3)
        self.mission_start_s: float | None = None  # first step under attitude control (BridgeConfig)
        self.autopilot.update(self._truth(), config.sim_dt_s)  # let it see where it stands
        self.plant.motors_on = self.autopilot.armed

    # --- state ------------------------------------------------------------------------------------
    def log(self, text: str) -> None:
        self._log(f"[bridge t={self.plant.t_s:8.3f}] {text}")

    @property
    def t_s(self) -> float:
        return self.plant.t_s

    def _truth(self) -> Truth:
        p = self.plant
        return Truth(p.t_s, p.pos_enu_m, p.vel_enu_m_s, p.on_ground)

    def _q_ned(self) -> np.ndarray:
        return frames.q_body_to_ned_from_enu(self.plant.q_wxyz_body_to_enu)

    def snapshot(self) -> Snapshot:
        p = self.plant
        return Snapshot(p.t_s, p.pos_enu_m, p.vel_enu_m_s, self._q_ned(), self._rates.copy())

    # --- simulation -------------------------------------------------------------------------------
    def _physics_step(self, dt: float) -> None:
        ap, p = self.autopilot, self.plant
        u = ap.update(self._truth(), dt)
        p.motors_on = ap.armed
        p.yaw_rad = frames.yaw_ned_to_enu(ap.yaw_ned_rad)
        low = self.config.battery_low_at_s
        if low is not None and p.t_s >= low and self.server.battery_remaining_pct > 10:
            self.server.battery_remaining_pct = 10
            self.log("fault: battery at 10 %")
        if self.mission_start_s is None and self._attitude_flight():
            self._start_mission()
        push = np.zeros(6)
        for t0, t1, fx, fy, fz in self.config.pushes:  # a fault: an external force on the quadrotor
            if t0 <= p.t_s < t1:
                push[:3] += (fx, fy, fz)
        p.step(u, dt, disturbance=push if push.any() else None)
        if self.mission_start_s is not None or not self.config.world_starts_with_mission:
            self.world.step(dt, avoid=(p.pos_enu_m, p.payload_pos_enu_m))
        t = p.t_s
        self.recorder.record(t, p, self.world)
        self.mocap.capture(t, p, self.world)
        frames_due = self.mocap.due(t)
        if self.publisher is not None:
            for fr in frames_due:
                self.publisher.publish(fr)
                if any(pose.body == "vehicle" for pose in fr):  # the handshake counts vehicle poses only
                    self.last_mocap_seq = max(self.last_mocap_seq, fr[0].frame_seq)
        q = self._q_ned()
        dq = frames.quat_multiply(frames.quat_conjugate(self._q_prev), q)
        if dq[0] < 0:
            dq = -dq
        self._rates = 2.0 * dq[1:] / dt   # small-angle body rates, FRD [rad/s]
        self._q_prev = q
        self.steps += 1
        if t + 1e-9 >= self._next_traj_s:
            self._next_traj_s += TRAJECTORY_PERIOD_S
            self.trajectory.append({
                "t_s": round(t, 6), "pos_enu_m": p.pos_enu_m.tolist(),
                "vel_enu_m_s": p.vel_enu_m_s.tolist(), "payload_pos_enu_m": p.payload_pos_enu_m.tolist(),
                "u": u.tolist(), "mode": ap.mode.name, "armed": ap.armed,
                "obstacles": {o.name: o.center_enu_m.tolist() for o in self.world.obstacles}})
        self._note_state_changes()

    def _attitude_flight(self) -> bool:
        ap = self.autopilot
        return bool(ap.armed and ap.in_guided and ap.guided_submode is GuidedSub.ANGLE
                    and not self.plant.on_ground)

    def _start_mission(self) -> None:
        """The mission starts (BridgeConfig): the world clock starts and the payload gets its initial swing."""
        self.mission_start_s = self.plant.t_s
        swing = self.config.initial_swing_rad
        if swing is not None:
            x = self.plant.x
            x[SWING], x[SWING_RATE] = swing, (0.0, 0.0)
            self.plant.x = x
        self.log(f"mission start (attitude control); initial swing {swing}")

    def _note_state_changes(self) -> None:
        """Autopilot texts out; a mode/arming change is logged and announced by the server's HEARTBEAT."""
        self.server.flush_autopilot_texts()
        self.server.heartbeat_if_changed()

    def advance(self, span_s: float) -> None:
        """Advance simulated time by ``span_s`` in physics steps of at most ``sim_dt_s``, split at mocap
        frame times."""
        t_end = self.plant.t_s + span_s
        dt_max = self.config.sim_dt_s
        while self.plant.t_s < t_end - 1e-9:
            t = self.plant.t_s
            t_next = min(t + dt_max, t_end)
            t_cap = self.mocap.next_capture_s
            if t + 1e-9 < t_cap < t_next - 1e-9:
                t_next = t_cap
            self._physics_step(t_next - t)

    # --- loops ------------------------------------------------------------------------------------
    def _wait_input(self, timeout_s: float) -> None:
        fds = self.server.filenos()
        if not fds:
            time.sleep(max(timeout_s, 0.0))
            return
        with contextlib.suppress(OSError, ValueError):
            select.select(fds, [], [], max(timeout_s, 0.0))

    def _done(self, duration_s: float | None) -> bool:
        return self.stop_requested or (duration_s is not None and self.plant.t_s >= duration_s - 1e-9)

    def run(self, duration_s: float | None = None) -> None:
        self.log(f"{'lock-step' if self.lockstep else f'real time x{self.speed:g}'}; MAVLink on "
                 + ", ".join(link.uri for link in self.server.links)
                 + ("; MAVLink 2 signing on" if self.server.signing.enabled else ""))
        if self.lockstep:
            self._run_lockstep(duration_s)
        else:
            self._run_realtime(duration_s)

    def _run_realtime(self, duration_s: float | None) -> None:
        dt = self.config.sim_dt_s
        wall0, sim0 = time.monotonic(), self.plant.t_s
        while not self._done(duration_s):
            now = time.monotonic()
            self.server.heartbeat_tick(now)
            self.server.poll(self.plant.t_s)
            target = sim0 + (now - wall0) * self.speed
            if duration_s is not None:
                target = min(target, duration_s)
            if target - self.plant.t_s > MAX_LAG_S:
                # drop the backlog: from here on simulated time runs at `speed` from where it is (it was
                # `+=`, which put the clock further ahead at every overrun: once behind, the loop raced
                # flat out for the rest of the run, ~3x real time on a loaded 2-core machine)
                self.overruns += 1
                sim0 -= target - self.plant.t_s - dt
                target = self.plant.t_s + dt
            # streams are sent after every step, not once per batch: a loop that fell behind (a loaded
            # machine, a high --speed) steps several periods at once, and each stream must still go out
            # stamped at the simulated time it was due, not at the batch's end
            while self.plant.t_s + dt <= target + 1e-9 and not self.stop_requested:
                self.advance(dt)
                self.server.send_streams(self.snapshot())
            next_wall = wall0 + (self.plant.t_s + dt - sim0) / self.speed
            self._wait_input(min(next_wall - time.monotonic(), 0.05))

    def _run_lockstep(self, duration_s: float | None) -> None:
        self.server.send_streams(self.snapshot())
        waiting: list[StepRequest] = []  # steps held back by a hold (MAV_CMD_HOLD), served in order on release
        while not self._done(duration_s):
            self.server.heartbeat_tick(time.monotonic())
            requests = self.server.poll(self.plant.t_s)
            queue, waiting = waiting + requests, []
            for i, req in enumerate(queue):
                left = self._serve_step(req, duration_s)
                if left is not None:
                    waiting = [left, *queue[i + 1:]]
                    break
                if self._done(duration_s):
                    break
            if waiting:  # the stepping client has committed its period at the hold: acknowledge it
                self.server.ack_hold()
            if not requests:
                self._wait_input(0.05)

    def _serve_step(self, req: StepRequest, duration_s: float | None) -> StepRequest | None:
        """Advance the request's periods; what a hold keeps back is returned (acknowledged when done)."""
        for k in range(req.periods):
            if self._done(duration_s):
                break
            if self.server.held(self.plant.t_s + self.config.lockstep_period_s):
                return StepRequest(req.periods - k, req.link, req.ack_to)
            self.advance(self.config.lockstep_period_s)
            self.lockstep_periods += 1
            self.server.send_streams(self.snapshot(), exclude=LOCKSTEP_MARKERS)
            # the newest mocap frame published so far, so a lock-step client can wait for it to arrive
            # (through the ground station) before it computes the next period
            self.server._each(None, "named_value_int", int(self.plant.t_s * 1000), b"MOCAP_SEQ",
                              int(self.last_mocap_seq))
            for name in LOCKSTEP_MARKERS:  # ATTITUDE only where it streams (SRn_EXTRA1 = 0: off, as the rate)
                self.server.send_message(name, [lk for lk in self.server.links
                                                if name != "ATTITUDE" or lk.intervals_s.get(name, 0.0) > 0])
        self.server.ack_step(req)
        return None

    # --- end --------------------------------------------------------------------------------------
    def truth_report(self) -> dict[str, Any]:
        p = self.plant
        return jsonable({
            "sim_time_s": p.t_s,
            "mission_start_s": self.mission_start_s,
            "clock": "lockstep" if self.lockstep else "realtime",
            "speed": self.speed,
            "physics_steps": self.steps,
            "lockstep_periods": self.lockstep_periods,
            "overruns": self.overruns,
            "bad_packets": self.server.bad_packets,
            "mavlink": self.server.counters(),
            "mocap": {"captured": self.mocap.frames_captured, "dropped": self.mocap.frames_dropped,
                      "skipped": self.mocap.frames_skipped,
                      "published_poses": self.publisher.published if self.publisher else 0},
            "final": {"pos_enu_m": p.pos_enu_m, "vel_enu_m_s": p.vel_enu_m_s,
                      "payload_pos_enu_m": p.payload_pos_enu_m, "mode": self.autopilot.mode.name,
                      "armed": self.autopilot.armed},
            "clearance": self.recorder.summary(),
            "trajectory": self.trajectory,
        })

    def close(self, truth_out: Path | None = None) -> None:
        if truth_out is not None:
            tmp = Path(truth_out).with_suffix(".json.tmp")  # whole or absent, never half a file
            tmp.write_text(json.dumps(self.truth_report(), separators=(",", ":")))
            os.replace(tmp, truth_out)
            self.log(f"truth written to {truth_out}")
        if self.publisher is not None:
            self.publisher.close()
        if self._zenoh is not None:
            self._alive_token.undeclare()
            self._zenoh.close()
            self._zenoh = None
        self.server.close()


def run_bridge(config: BridgeConfig, mavlink_uris: list[str], lockstep: bool = False, speed: float = 1.0,
               duration_s: float | None = None, seed: int = 0, truth_out: Path | None = None,
               quiet: bool = False, signing_key: bytes | None = None) -> dict[str, Any]:
    """Run a bridge until ``duration_s`` (simulated) or SIGTERM/SIGINT; return the truth report."""
    def _print(s: str) -> None:
        if not quiet:
            print(s, file=sys.stdout, flush=True)

    bridge = Bridge(config, mavlink_uris, lockstep, speed, seed, _print, signing_key)

    def _stop(signum: int, frame: Any) -> None:
        bridge.stop_requested = True

    old = {s: signal.getsignal(s) for s in (signal.SIGTERM, signal.SIGINT)}
    for s in old:
        signal.signal(s, _stop)
    try:
        bridge.run(duration_s)
    finally:
        for s, h in old.items():
            signal.signal(s, h)
        report = bridge.truth_report()
        bridge.close(truth_out)
        bridge.log(f"stopped: {bridge.steps} physics steps, {bridge.overruns} overruns, "
                   f"{bridge.server.bad_packets} bad packets; MAVLink refusals "
                   f"{json.dumps(bridge.server.counters()['refused'])}; signing "
                   f"{json.dumps(bridge.server.signing.counters())}")
    return report
