"""``mavp sim SCENARIO.yaml --out DIR``: the whole stack against the simulated vehicle, end to end.

Three processes on loopback, as on a real bench: ``mavp ground`` (the Zenoh hub: republishes the
simulator's mocap, runs the scenario's goal program, logs), ``mavp bridge`` (physics, people, mocap,
ArduCopter-like MAVLink) and ``mavp onboard`` (estimator, NMPC, failsafes) — real UDP MAVLink between
bridge and onboard, real Zenoh sessions between all three. This process only conducts: it commands the
take-off, watches the onboard's VehicleState, ends the run (optionally landing), stops everything, and
writes ``DIR/metrics.json`` (:mod:`mavp.sim.metrics`), ``DIR/report.md``, the logs and the configs used.
"""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from mavp.flightlog import jsonable
from mavp.sim.faults import FaultSpec, apply_to_configs, process_faults
from mavp.sim.metrics import compute_metrics
from mavp.sim.scenario import ResolvedScenario, Scenario, planner_kind, resolve_scenario
from mavp.zenoh_config import free_tcp_port, peer_config
from sim_bridge.lockstep import MAV_CMD_HOLD, MAV_CMD_STEP, hold_ms

BRIDGE_STOP_S = 120.0  # a 30-minute flight's truth record is ~70 MB of JSON: writing it takes seconds, more when loaded
HOLD_RESEND_S = 2.0   # wall time without the hold's acknowledgement after which it is sent again
GOAL_WAIT_S = 60.0     # wall time for the onboard process to take the scenario's goal before the take-off


class SimRunError(RuntimeError):
    """A process of the run failed to start or the run could not be conducted."""


def _free_udp_port() -> int:
    import socket

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@dataclass
class Proc:
    name: str
    popen: subprocess.Popen[bytes]
    log: Path

    def alive(self) -> bool:
        return self.popen.poll() is None

    def stop(self, timeout_s: float = 10.0) -> int | None:
        if self.alive():
            self.popen.send_signal(signal.SIGTERM)
            try:
                self.popen.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                self.popen.kill()
                self.popen.wait(timeout=5)
        return self.popen.returncode


@dataclass
class SimRun:
    scenario: Scenario
    out: Path
    seed: int
    lockstep: bool = True
    quiet: bool = False
    vehicle_ns: str = "mavp1"
    procs: dict[str, Proc] = field(default_factory=dict)
    zenoh_port: int = 0
    mavlink_port: int = 0
    mission_end_s: float | None = None
    conductor_port: int = 0
    conductor: bool = False    # a conductor link even without process faults (``mavp soak``: goals at set times)
    _hold_acked: bool = False  # lock-step: the bridge acknowledged the hold at the next fault's time
    _hold_at: float | None = None
    _hold_sent: float = 0.0    # monotonic time the hold was (last) sent
    restarted: set[str] = field(default_factory=set)
    config_paths: dict[str, Path] = field(default_factory=dict)
    faults_done: list[dict[str, Any]] = field(default_factory=list)
    mocap_via_ground: bool = True           # False: the bridge feeds the onboard side directly (tests)
    extra_mavlink: tuple[str, ...] = ()     # more bridge links, e.g. a second ground station (tests)
    truth_path: Path | None = None
    wall0: float = 0.0
    resolved: ResolvedScenario | None = None  # the seeded draws (random movers, initial swing); set by start()

    def say(self, text: str) -> None:
        if not self.quiet:
            print(f"[sim] {text}", flush=True)

    # --- configs ---------------------------------------------------------------------------------
    def _write_configs(self) -> dict[str, Path]:
        sc = self.scenario
        cfg_dir = self.out / "config"
        cfg_dir.mkdir(parents=True, exist_ok=True)
        hub = f"tcp/127.0.0.1:{self.zenoh_port}"
        ws = {"min_m": list(sc.workspace.min_m), "max_m": list(sc.workspace.max_m)}
        bridge = {
            "vehicle": sc.vehicle, "vehicle_name": self.vehicle_ns,
            "start_pos_enu_m": [sc.start_enu_m[0], sc.start_enu_m[1], 0.0],
            "fidelity": sc.fidelity.model_dump(mode="json"),
            "world": {"workspace": ws, "obstacles": [o.model_dump(mode="json", exclude_none=True)
                                                     for o in sc.obstacles]},
            "zenoh_connect": [hub], "zenoh_listen": ["tcp/127.0.0.1:0"],
            "mocap_topic": "sim" if self.mocap_via_ground else "vehicle",
            "lockstep_period_s": 1.0 / sc.rate_hz,
            "initial_swing_rad": list(self.resolved.initial_swing_rad)
            if self.resolved is not None and self.resolved.initial_swing_rad is not None else None,
            "world_starts_with_mission": sc.obstacles_start_with_mission,
            "params": dict(sc.autopilot_params),
        }
        planner = dict(sc.planner)
        planner.setdefault("workspace", {"min_enu_m": list(sc.workspace.min_m),
                                         "max_enu_m": list(sc.workspace.max_m)})
        planner.setdefault("dt_s", 1.0 / sc.rate_hz)
        failsafe = {"takeoff_altitude_m": sc.start_enu_m[2], **sc.failsafe}
        onboard = {
            "vehicle": sc.vehicle, "namespace": self.vehicle_ns,
            "link": f"udpin://127.0.0.1:{self.mavlink_port}", "zenoh_connect": [hub],
            "zenoh_listen": ["tcp/127.0.0.1:0"], "rate_hz": sc.rate_hz, "planner_overrides": planner,
            "failsafe": failsafe, "log": str(self.out / "onboard.mcap"), "lockstep": self.lockstep,
            **sc.onboard,
        }
        ground = {
            "vehicle": self.vehicle_ns, "zenoh": {"listen": [hub], "connect": []},
            "mocap": {"kind": "sim" if self.mocap_via_ground else "mock"},
            "obstacles": [{"name": o.name, "kind": planner_kind(o.kind),
                           "size_m": list(o.size_m)} for o in sc.obstacles],
            "goal": sc.goal.model_dump(mode="json"), "log_path": str(self.out / "ground.mcap"),
        }
        apply_to_configs(sc.faults, bridge, onboard)
        paths = {}
        for name, data in (("bridge", bridge), ("onboard", onboard), ("ground", ground)):
            p = cfg_dir / f"{name}.yaml"
            p.write_text(yaml.safe_dump(data, sort_keys=False))
            paths[name] = p
        return paths

    def _start(self, name: str, args: list[str]) -> Proc:
        log = self.out / f"{name}.out"
        n = 1
        while log.exists() and name in self.restarted:  # a restarted process keeps its predecessor's output
            log = self.out / f"{name}-{n}.out"
            n += 1
        self.restarted.add(name)
        fh = log.open("wb")
        env = {**os.environ, "PYTHONUNBUFFERED": "1"}
        popen = subprocess.Popen([sys.executable, "-m", "mavp.cli", *args], stdout=fh, stderr=subprocess.STDOUT,
                                 env=env, start_new_session=True)
        proc = Proc(name, popen, log)
        self.procs[name] = proc
        return proc

    # --- conducting ------------------------------------------------------------------------------
    def start(self) -> None:
        """Start ground, bridge and onboard (in that order) on fresh loopback ports."""
        if self.resolved is None:  # draw the seeded random parts once; the run flies the resolved scenario
            self.resolved = resolve_scenario(self.scenario, self.seed)
            self.scenario = self.resolved.scenario
        sc = self.scenario
        self.out.mkdir(parents=True, exist_ok=True)
        self.zenoh_port, self.mavlink_port = free_tcp_port(), _free_udp_port()
        if process_faults(sc.faults) or self.conductor:  # the conductor's own MAVLink link (a second GCS)
            self.conductor_port = _free_udp_port()
            self.extra_mavlink = (*self.extra_mavlink, f"udpout:127.0.0.1:{self.conductor_port}")
        cfg = self._write_configs()
        self.config_paths = cfg
        self.truth_path = self.out / "truth.json"
        self.wall0 = time.monotonic()
        self._start("ground", ["ground", "--config", str(cfg["ground"]), "--no-view"])
        time.sleep(0.5)
        bridge_args = ["bridge", "--config", str(cfg["bridge"]), "--mavlink", f"udpout:127.0.0.1:{self.mavlink_port}",
                       "--seed", str(self.seed), "--truth-out", str(self.truth_path), "--quiet",
                       "--duration", str(sc.duration_s + sc.end.land_timeout_s + 5.0)]
        for uri in self.extra_mavlink:
            bridge_args += ["--mavlink", uri]
        if self.lockstep:
            bridge_args.append("--lockstep")
        self._start("bridge", bridge_args)
        self._start("onboard", ["onboard", "--config", str(cfg["onboard"])])

    def stop(self) -> None:
        for name in ("onboard", "ground", "bridge"):
            if name in self.procs:  # the bridge writes the truth record as it exits: give it time
                self.procs[name].stop(timeout_s=BRIDGE_STOP_S if name == "bridge" else 10.0)

    def hub(self) -> str:
        return f"tcp/127.0.0.1:{self.zenoh_port}"

    def run(self) -> dict[str, Any]:
        import zenoh

        from groundstation.client import GroundClient

        self.start()
        outcome = "completed"
        try:
            with zenoh.open(peer_config(listen=["tcp/127.0.0.1:0"], connect=[self.hub()])) as session:
                client = GroundClient(session, self.vehicle_ns, timeout_s=5.0, source="mavp-sim")
                client.subscribe()
                outcome = self._conduct(client)
        except SimRunError as exc:
            outcome = f"aborted: {exc}"
            self.say(outcome)
        finally:
            self.stop()
        return self.finish(outcome)

    def finish(self, outcome: str) -> dict[str, Any]:
        """Compute and write metrics.json and report.md from the truth and the onboard log."""
        sc = self.scenario
        truth_path = self.truth_path or self.out / "truth.json"
        wall0 = self.wall0
        truth = json.loads(truth_path.read_text()) if truth_path.exists() else {}
        point = list(sc.goal.point_m) if sc.goal.kind == "point" else None
        if sc.goal.kind == "waypoints":
            point = list(sc.goal.waypoints_m[-1])
        metrics = compute_metrics(sc.name, self.seed, self.lockstep, truth, self.out / "onboard.mcap", point,
                                  mission_end_s=self.mission_end_s)
        if not truth and not outcome.startswith("aborted"):
            code = self.procs["bridge"].popen.returncode if "bridge" in self.procs else None
            outcome = f"aborted: the simulator wrote no truth record (bridge exit code {code})"
        metrics["outcome"] = outcome
        metrics["wall_time_s"] = time.monotonic() - wall0
        metrics["exit_codes"] = {n: p.popen.returncode for n, p in self.procs.items()}
        metrics["bridge_mission_start_s"] = truth.get("mission_start_s")  # first attitude-controlled step
        if self.resolved is not None:
            metrics["resolved"] = self.resolved.summary()
        (self.out / "metrics.json").write_text(json.dumps(jsonable(metrics), indent=2, default=_json_default))
        from mavp.sim.report import write_report

        write_report(self.out, sc, metrics)
        return metrics

    def _check_procs(self) -> None:
        for p in self.procs.values():
            if not p.alive():
                tail = p.log.read_text(errors="replace")[-1500:] if p.log.exists() else ""
                raise SimRunError(f"{p.name} exited with {p.popen.returncode}:\n{tail}")

    def _wait(self, what: str, cond: Any, timeout_wall_s: float) -> None:
        deadline = time.monotonic() + timeout_wall_s
        while not cond():
            self._check_procs()
            if time.monotonic() > deadline:
                raise SimRunError(f"timed out waiting for {what}")
            time.sleep(0.02)

    def take_off(self, client: Any) -> float:
        """Wait for the onboard process, command the take-off, wait for the hover; the mission start time."""
        self._wait("the onboard process", lambda: "onboard" in client.peers, 120.0)
        if self.scenario.goal.kind != "none":
            # the goal is in before the take-off: the ground station's first send finds no onboard process
            # and its re-send comes on the wall clock, which under load fell after the hover, so the mission
            # began when the goal happened to arrive (a head-on goal was refused, the person having walked on)
            self._wait("the onboard process to take the scenario's goal (see ground.out: refused?)",
                       lambda: client.status is not None and client.status.goal_id >= 0, GOAL_WAIT_S)
        self.say("onboard up; taking off")
        deadline = time.monotonic() + 30
        while True:
            try:
                reply = client.send_command("takeoff", timeout_s=5.0)
            except Exception as exc:  # NoAnswerError and transport errors: retry until the deadline
                reply = None
                self.say(f"take-off not answered yet: {exc}")
            if reply is not None and reply.accepted:
                break
            if time.monotonic() > deadline:
                raise SimRunError(f"take-off refused: {reply.reason if reply else 'no answer'}")
            time.sleep(0.5)
        self._wait("the mission start (hover)", lambda: client.state is not None
                   and client.state.flight_state in ("hover", "nmpc"), 300.0)
        t_start = float(client.state.stamp_s)
        self.say(f"mission started at t = {t_start:.2f} s")
        return t_start

    def _conduct(self, client: Any) -> str:
        sc = self.scenario
        t_start = self.take_off(client)
        state = lambda: client.state  # noqa: E731
        reached_at: float | None = None
        goal = sc.goal.point_m if sc.goal.kind == "point" else (
            sc.goal.waypoints_m[-1] if sc.goal.kind == "waypoints" else None)
        wall_limit = time.monotonic() + max(600.0, 20 * sc.duration_s)
        last_t = -1.0
        pending = process_faults(sc.faults)
        mav = self.conductor_link() if pending else None
        quiet_until = -math.inf   # no "ended early" verdict while a fault's effect settles
        if pending and self.lockstep:  # the bridge stops at the fault's time: it lands on the same period each run
            self.hold(mav, pending[0].at_s)
        try:
            while True:
                self._check_procs()
                s = state()
                while pending and s is not None and self._fault_due(pending[0], s, mav):
                    fault = pending.pop(0)
                    self._carry_out(fault, mav, client)
                    quiet_until = s.stamp_s + (fault.duration_s or 0.0) + 3.0
                    s = state()
                    if self.lockstep:
                        self.hold(mav, pending[0].at_s if pending else None)
                if s is not None and s.stamp_s != last_t:
                    last_t = s.stamp_s
                    if goal is not None:
                        d = math.dist(s.pos_enu_m, goal)
                        if d < 0.2 and reached_at is None:
                            reached_at = s.stamp_s
                        elif d >= 0.2:
                            reached_at = None
                        if reached_at is not None and s.stamp_s - reached_at >= sc.end.hold_at_goal_s:
                            break
                    if s.stamp_s >= sc.duration_s:
                        break
                    if s.flight_state in ("landed", "idle", "pilot") and s.stamp_s > max(t_start + 1.0, quiet_until):
                        self.mission_end_s = s.stamp_s
                        return f"ended early in state {s.flight_state}"
                if time.monotonic() > wall_limit:
                    raise SimRunError("wall-clock limit reached")
                time.sleep(0.01)
        finally:
            if pending and self.lockstep:
                self.hold(mav, None)  # the rest (the landing) must not stop at a fault that did not come
        self.mission_end_s = state().stamp_s
        if sc.end.land:
            self.say("landing")
            try:
                client.send_command("land", timeout_s=5.0)
            except Exception as exc:
                self.say(f"land not answered: {exc}")
            t_land = state().stamp_s

            def landed() -> bool:
                s = state()
                return s is not None and (s.flight_state in ("landed", "idle")
                                          or s.stamp_s - t_land > sc.end.land_timeout_s)

            self._wait("touch-down", landed, 120.0)
        return "completed"


    # --- faults carried out by the conductor ------------------------------------------------------
    def conductor_link(self) -> Any:
        """The conductor's MAVLink link to the bridge (with process faults or ``conductor``)."""
        from pymavlink import mavutil

        mav = mavutil.mavlink_connection(f"udpin:127.0.0.1:{self.conductor_port}", source_system=250)
        if mav.wait_heartbeat(timeout=10) is None:
            raise SimRunError("the conductor's MAVLink link to the bridge saw no HEARTBEAT")
        return mav

    def hold(self, mav: Any, at_s: float | None) -> None:
        """Lock-step: the bridge stops before any period would end after ``at_s`` (None: release)."""
        mav.mav.command_long_send(1, 1, MAV_CMD_HOLD, 0, -1.0 if at_s is None else float(at_s), 0, 0, 0, 0, 0, 0)
        self._hold_acked = False
        self._hold_at, self._hold_sent = at_s, time.monotonic()

    def _fault_due(self, fault: FaultSpec, s: Any, mav: Any) -> bool:
        """Real time: the vehicle's state has reached the fault's time. Lock-step: the bridge stands at it
        (it acknowledged the hold: the onboard process has sent its setpoint for that period and waits),
        so a fault lands on the same period however loaded the machine is."""
        if not self.lockstep:
            return bool(s.stamp_s >= fault.at_s)
        return self.at_hold(mav)

    def at_hold(self, mav: Any) -> bool:
        """Whether the bridge stands at the hold set last (it acknowledged it: the onboard process has sent
        its setpoint for that period and waits), polling without blocking; a hold unacknowledged for
        ``HOLD_RESEND_S`` of wall time is sent again (a lost datagram must not stall the run)."""
        while not self._hold_acked:
            msg = mav.recv_match(type="COMMAND_ACK", blocking=False)
            if msg is None:
                if time.monotonic() - self._hold_sent > HOLD_RESEND_S and self._hold_at is not None:
                    self.hold(mav, self._hold_at)  # a lost datagram must not stall the run: set it again
                return False                        # (a step waiting at it is acknowledged anew)
            self._hold_acked = (msg.command == MAV_CMD_HOLD and msg.progress == 100 and self._hold_at is not None
                                and msg.result_param2 == hold_ms(self._hold_at))  # this hold's, not an old one's
        return True

    def _carry_out(self, fault: FaultSpec, mav: Any, client: Any) -> None:
        from pymavlink import mavutil

        m = mavutil.mavlink
        t = client.state.stamp_s if client.state is not None else math.nan
        self.say(f"fault at t = {t:.2f} s: {fault.kind}")
        self.faults_done.append({"kind": fault.kind, "t_s": t})
        if fault.kind == "ground_link_lost":
            self._kill("ground")
        elif fault.kind == "leave_guided":
            mav.mav.command_long_send(1, 1, m.MAV_CMD_DO_SET_MODE, 0, m.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                                      5, 0, 0, 0, 0, 0)  # LOITER, as a pilot's mode switch would
        elif fault.kind == "onboard_restart":
            self._kill("onboard")
            gap = float(fault.duration_s or 0.0)
            if self.lockstep:  # nobody steps the simulator while the onboard process is down: we do
                self.hold(mav, None)  # (its last period's step, held at the fault's time, goes first)
                periods = max(1, round(gap * self.scenario.rate_hz))
                for _ in range(periods):
                    mav.mav.command_long_send(1, 1, MAV_CMD_STEP, 0, 1, 0, 0, 0, 0, 0, 0)  # one period
                    mav.recv_match(type="COMMAND_ACK", blocking=True, timeout=2.0)
                    time.sleep(1.0 / self.scenario.rate_hz)  # at about real time
            else:
                time.sleep(gap)
            client.state = None
            n = sum(1 for f in self.faults_done if f["kind"] == "onboard_restart")
            self._start("onboard", ["onboard", "--config", str(self.config_paths["onboard"]),   # its own log:
                                    "--log", str(self.out / f"onboard-restart{n}.mcap")])  # the first stays
            self._wait("the restarted onboard process", lambda: client.state is not None, 120.0)

    def _kill(self, name: str) -> None:
        proc = self.procs.pop(name)
        proc.popen.send_signal(signal.SIGKILL)
        proc.popen.wait(10)


def _json_default(o: Any) -> Any:
    if isinstance(o, float) and not math.isfinite(o):
        return None
    tolist = getattr(o, "tolist", None)
    if callable(tolist):
        return tolist()
    return str(o)


def run_scenario(scenario: Scenario, out: Path, seed: int | None = None, lockstep: bool = True,
                 quiet: bool = False) -> dict[str, Any]:
    return SimRun(scenario, Path(out), seed if seed is not None else scenario.seed, lockstep, quiet).run()
