"""The bridge's MAVLink face, receiving side: commands, setpoints, parameters, signing (pymavlink).

Telemetry (what is sent, per link, on simulated time) is :mod:`sim_bridge.mavlink_telemetry`.

Handled: COMMAND_LONG and COMMAND_INT (COMPONENT_ARM_DISARM, DO_SET_MODE, NAV_TAKEOFF, NAV_LAND,
REQUEST_MESSAGE, SET_MESSAGE_INTERVAL, REQUEST_AUTOPILOT_CAPABILITIES, GET_HOME_POSITION, USER_1 = the
lock-step "step" command, USER_2 = the lock-step "hold" command (:mod:`sim_bridge.bridge`); others get
MAV_RESULT_UNSUPPORTED), SET_MODE (acknowledged with COMMAND_ACK for command id 11, as ArduPilot does),
SET_ATTITUDE_TARGET, SET_POSITION_TARGET_LOCAL_NED (positions only), PARAM_REQUEST_LIST, PARAM_REQUEST_READ,
PARAM_SET, REQUEST_DATA_STREAM, SETUP_SIGNING. Bytes that do not parse, messages for another system, NaN/inf
fields and out-of-range values are dropped, refused or clamped with a STATUSTEXT; nothing a client sends
raises out of :meth:`MavlinkServer.poll`.

Every refusal is counted in :attr:`MavlinkServer.refused` by reason (``undecodable``, ``unsigned``,
``bad_signature``, ``replay``, ``wrong_target``, ``command``, ``setpoint``, ``param``, ``handler_error``);
:meth:`MavlinkServer.counters` is what the bridge's truth report shows. With a signing key
(:mod:`sim_bridge.signing`) only correctly signed, fresh frames are handled, and the refusals are
reported by STATUSTEXT at most once per second.

A datagram in which nothing was accepted does not make its sender a client of an ``udpin`` link: junk
or unsigned traffic from a (possibly forged) address earns no telemetry in return.
"""

from __future__ import annotations

import math
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from mavp import frames
from sim_bridge.autopilot import Autopilot, CopterMode, MavResult, Severity
from sim_bridge.lockstep import MAV_CMD_HOLD, MAV_CMD_STEP, hold_ms
from sim_bridge.mavlink_telemetry import (
    DATA_STREAMS,
    DEFAULT_INTERVALS_S,
    MAX_STEPS_PER_COMMAND,
    NAMES_BY_ID,
    Link,
    Origin,
    Snapshot,
    TelemetryServer,
    mav,
    mavutil,
    normalise_uri,
)
from sim_bridge.params import STREAM_RATE_LINKS, ParamServer, SetResult
from sim_bridge.signing import SigningGuard

__all__ = ["DEFAULT_INTERVALS_S", "Link", "MavlinkServer", "Origin", "Snapshot", "StepRequest", "mode_name",
           "normalise_uri"]

STREAM_RATE_PARAMS = {f"SR{i}_EXTRA1": i for i in range(STREAM_RATE_LINKS)}  # PARAM_SET of these re-rates link i


@dataclass
class StepRequest:
    """Lock-step: advance ``periods`` control periods, then acknowledge (if ``ack``) on ``link``."""

    periods: int
    link: Link | None = None
    ack_to: tuple[int, int] | None = None


@dataclass
class Hold:
    """Lock-step: no period may end after ``at_s`` [s of simulated time]; acknowledged once reached."""

    at_s: float
    link: Link
    ack_to: tuple[int, int]
    acked: bool = False



class MavlinkServer(TelemetryServer):
    """Owns the links; :meth:`poll` handles what arrived, :meth:`send_streams` what is due."""

    def __init__(self, uris: list[str], autopilot: Autopilot, params: ParamServer, origin: Origin,
                 lockstep: bool = False, log: Callable[[str], None] | None = None,
                 signing_key: bytes | None = None) -> None:
        super().__init__(autopilot, params, origin, log)
        self.lockstep = lockstep
        self.refused: Counter[str] = Counter()
        self.signing = SigningGuard(signing_key)
        self.hold: Hold | None = None  # lock-step: MAV_CMD_HOLD's time, until released
        sysid = int(params["SYSID_THISMAV"])
        for i, uri in enumerate(uris):
            u = normalise_uri(uri)
            conn = mavutil.mavlink_connection(u, source_system=sysid, source_component=1,
                                              dialect="ardupilotmega", autoreconnect=True)
            conn.first_byte = False  # speak MAVLink 2 whatever the first datagram's magic byte is
            self.signing.install(conn, i)
            self.links.append(Link(u, conn))
            self._apply_stream_rate(i)

    def _apply_stream_rate(self, i: int) -> None:
        """Link i's ATTITUDE and ATTITUDE_QUATERNION intervals from SRi_EXTRA1 [Hz] (0: off)."""
        if i >= min(len(self.links), STREAM_RATE_LINKS):
            return
        hz = self.params[f"SR{i}_EXTRA1"]
        link = self.links[i]
        link.intervals_s["ATTITUDE"] = 1.0 / hz if hz > 0 else -1.0
        link.intervals_s["ATTITUDE_QUATERNION"] = 2.0 / hz if hz > 0 else -1.0

    def refuse(self, reason: str) -> None:
        self.refused[reason] += 1
        if reason in ("undecodable", "handler_error"):
            self.bad_packets += 1

    def counters(self) -> dict[str, Any]:
        """Refusals by reason, signing state and the SYS_STATUS error count (for the truth report)."""
        return {"bad_packets": self.bad_packets, "refused": dict(sorted(self.refused.items())),
                "signing": self.signing.counters()}

    # --- receiving -------------------------------------------------------------------------------
    def poll(self, t_s: float) -> list[StepRequest]:
        """Handle everything that has arrived; return lock-step step requests in arrival order."""
        steps: list[StepRequest] = []
        for link in self.links:
            for _ in range(1000):
                try:
                    msgs = self._receive(link)
                except Exception as exc:  # pymavlink raises assorted types on broken input
                    self.refuse("undecodable")
                    self.log(f"dropped undecodable input on {link.uri}: {type(exc).__name__}")
                    continue
                if msgs is None:
                    break
                steps.extend(self.handle_messages(link, msgs, t_s))
        self.after_input()
        return steps

    def feed(self, link: Link, data: bytes, t_s: float) -> list[StepRequest]:
        """Handle one datagram's bytes as if they had arrived on ``link`` (in-process tests, fuzzing)."""
        try:
            msgs = self._parse_datagram(link, data)
        except Exception:
            self.refuse("undecodable")
            msgs = []
        steps = self.handle_messages(link, msgs, t_s)
        self.after_input()
        return steps

    def handle_messages(self, link: Link, msgs: list[Any], t_s: float) -> list[StepRequest]:
        steps = []
        for msg in msgs:
            try:
                req = self._handle(link, msg, t_s)
            except Exception as exc:  # a client's bad values must never stop the simulator
                self.refuse("handler_error")
                self.statustext(Severity.ERROR, f"{msg.get_type()} refused: {type(exc).__name__}", [link])
                continue
            if req is not None:
                steps.append(req)
        return steps

    def after_input(self, wall_s: float | None = None) -> None:
        """Autopilot texts, a HEARTBEAT if mode/arming changed, the (rate-limited) signing report."""
        self.flush_autopilot_texts()
        self.heartbeat_if_changed()
        text = self.signing.report_due(time.monotonic() if wall_s is None else wall_s)
        if text is not None:
            self.statustext(Severity.WARNING, text)

    def _receive(self, link: Link) -> list[Any] | None:
        """The messages of one datagram (UDP) or of the stream so far (TCP); None when nothing came."""
        conn = link.conn
        if not link.uri.startswith("udp"):
            self.signing.before_parse(conn)
            m = conn.recv_msg()
            return None if m is None else [m]
        clients = set(getattr(conn, "clients", ()))
        data = conn.recv()
        if not data:
            return None
        out = self._parse_datagram(link, data)
        if getattr(conn, "udp_server", False) and not any(m.get_type() != "BAD_DATA" for m in out):
            conn.clients -= set(conn.clients) - clients   # nothing accepted: no telemetry for its sender
        return out

    def _parse_datagram(self, link: Link, data: bytes) -> list[Any]:
        """Every frame of one UDP datagram.

        A UDP datagram holds whole frames, so whatever partial frame is left at its end is garbage: it is
        dropped, or a stray length byte in it would swallow the next, valid datagrams (pymavlink's parser
        keeps its buffer across datagrams).
        """
        conn = link.conn
        self.signing.before_parse(conn)
        out = []
        try:
            m = conn.mav.parse_char(data)
            while m is not None:
                conn.post_message(m)
                out.append(m)
                m = conn.mav.parse_char(b"")
        finally:
            if conn.mav.buf_len() > 0:
                self.refuse("undecodable")
                conn.mav.buf = bytearray()
                conn.mav.buf_index = 0
                conn.mav.expected_length = mav.HEADER_LEN_V1 + 2
        return out

    def _for_us(self, msg: Any) -> bool:
        ts = getattr(msg, "target_system", 0)
        tc = getattr(msg, "target_component", 0)
        return ts in (0, self.sysid) and tc in (0, 1)

    def _handle(self, link: Link, msg: Any, t_s: float) -> StepRequest | None:
        kind = msg.get_type()
        if kind == "BAD_DATA":
            if self.signing.classify(link.conn, msg) is None:
                self.refuse("undecodable")
            return None
        if kind == "HEARTBEAT":
            if not link.gcs_seen:
                link.gcs_seen = True
                self.log(f"peer sys {msg.get_srcSystem()} comp {msg.get_srcComponent()} on {link.uri}")
            return None
        if not self._for_us(msg):
            self.refuse("wrong_target")
            return None
        if kind in ("COMMAND_LONG", "COMMAND_INT"):
            return self._handle_command(link, msg)
        if kind == "SET_MODE":
            out = self.ap.set_mode(msg.custom_mode) if msg.base_mode & mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED \
                else None
            result = out.result if out is not None else MavResult.DENIED
            if result != MavResult.ACCEPTED:
                self.refuse("command")
            self._ack(link, msg, mav.MAVLINK_MSG_ID_SET_MODE, result)
            self._report(out.text if out else "SET_MODE needs the custom-mode flag", result, link)
            return None
        if kind == "SET_ATTITUDE_TARGET":
            out = self.ap.set_attitude_target(t_s, int(msg.type_mask), np.array(msg.q, float),
                                              float(msg.body_yaw_rate), float(msg.thrust))
            if not out.ok:
                self.refuse("setpoint")
            if out.text:
                self.statustext(Severity.WARNING, out.text, [link])
            return StepRequest(1) if self.lockstep else None
        if kind == "SET_POSITION_TARGET_LOCAL_NED":
            self._handle_position_target(link, msg)
            return None
        if kind in ("PARAM_REQUEST_LIST", "PARAM_REQUEST_READ", "PARAM_SET"):
            self._handle_param(link, msg)
            return None
        if kind == "SETUP_SIGNING":
            self._handle_setup_signing(link, msg)
            return None
        if kind == "REQUEST_DATA_STREAM":
            rate = float(msg.req_message_rate)
            names = [n for group in DATA_STREAMS.values() for n in group] \
                if msg.req_stream_id == mav.MAV_DATA_STREAM_ALL else DATA_STREAMS.get(msg.req_stream_id, ())
            for n in names:
                link.intervals_s[n] = 1.0 / rate if (msg.start_stop and rate > 0) else -1.0
            return None
        return None

    def _report(self, text: str, result: MavResult, link: Link) -> None:
        if text:
            sev = Severity.INFO if result == MavResult.ACCEPTED else Severity.WARNING
            self.statustext(sev, text, [link])

    def _ack(self, link: Link, msg: Any, command: int, result: MavResult) -> None:
        self._each([link], "command_ack", command, int(result), 0, 0, msg.get_srcSystem(),
                   msg.get_srcComponent())

    def _handle_setup_signing(self, link: Link, msg: Any) -> None:
        """SETUP_SIGNING: a new key on every link (this one passed the guard); all zeros: signing off."""
        key = bytes(msg.secret_key)
        self.signing.key = None if not any(key) else key
        for i, lk in enumerate(self.links):
            self.signing.install(lk.conn, i)
        self.statustext(Severity.INFO, "Signing on" if self.signing.enabled else "Signing off", [link])

    def _handle_command(self, link: Link, msg: Any) -> StepRequest | None:
        cmd = int(msg.command)
        if msg.get_type() == "COMMAND_INT":
            p = [msg.param1, msg.param2, msg.param3, msg.param4, float(msg.x), float(msg.y), msg.z]
        else:
            p = [msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6, msg.param7]
        result, text = MavResult.UNSUPPORTED, ""
        if cmd == mav.MAV_CMD_COMPONENT_ARM_DISARM:
            if p[0] == 1.0:
                out = self.ap.arm(force=p[1] == 2989)
            elif p[0] == 0.0:
                out = self.ap.disarm(force=p[1] == 21196)
            else:
                out = None
                result, text = MavResult.DENIED, "ARM_DISARM: param1 must be 0 or 1"
            if out is not None:
                result, text = out.result, out.text
                self.log(f"{'ARMED' if self.ap.armed else 'DISARMED'} ({result.name})")
        elif cmd == mav.MAV_CMD_DO_SET_MODE:
            if _flag(p[0], mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED) and math.isfinite(p[1]) \
                    and 0 <= p[1] < 2**32:
                out = self.ap.set_mode(int(p[1]))
                result, text = out.result, out.text
            else:
                result, text = MavResult.DENIED, "DO_SET_MODE needs the custom-mode flag"
        elif cmd == mav.MAV_CMD_NAV_TAKEOFF:
            out = self.ap.takeoff(float(p[6]))
            result, text = out.result, out.text
        elif cmd == mav.MAV_CMD_NAV_LAND:
            out = self.ap.land()
            result, text = out.result, out.text
        elif cmd in (mav.MAV_CMD_REQUEST_MESSAGE, mav.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES,
                     mav.MAV_CMD_GET_HOME_POSITION):
            if cmd == mav.MAV_CMD_REQUEST_MESSAGE:
                name = NAMES_BY_ID.get(int(p[0])) if math.isfinite(p[0]) else None
            else:
                name = "AUTOPILOT_VERSION" if cmd == mav.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES \
                    else "HOME_POSITION"
            result = MavResult.ACCEPTED if name is not None else MavResult.UNSUPPORTED
            if name is None:
                self.refuse("command")
            self._ack(link, msg, cmd, result)
            if name is not None and not self.send_message(name, [link]):
                self.statustext(Severity.WARNING, f"{name} not available yet", [link])
            return None
        elif cmd == mav.MAV_CMD_SET_MESSAGE_INTERVAL:
            name = NAMES_BY_ID.get(int(p[0])) if math.isfinite(p[0]) else None
            if name in DEFAULT_INTERVALS_S and math.isfinite(p[1]):
                us = p[1]
                link.intervals_s[name] = (-1.0 if us < 0 else DEFAULT_INTERVALS_S[name] if us == 0
                                          else max(us * 1e-6, 0.001))
                link.next_due_s[name] = 0.0
                result = MavResult.ACCEPTED
            else:
                result, text = MavResult.DENIED, "SET_MESSAGE_INTERVAL: message not streamable"
        elif cmd == MAV_CMD_STEP:
            if not self.lockstep:
                result, text = MavResult.DENIED, "Step (USER_1) needs --lockstep"
            elif not math.isfinite(p[0]) or p[0] < 0 or p[0] > MAX_STEPS_PER_COMMAND:
                result, text = MavResult.DENIED, f"Step: periods must be 0..{MAX_STEPS_PER_COMMAND}"
            else:
                return StepRequest(max(1, int(p[0])), link, (msg.get_srcSystem(), msg.get_srcComponent()))
        elif cmd == MAV_CMD_HOLD:
            if not self.lockstep:
                result, text = MavResult.DENIED, "Hold (USER_2) needs --lockstep"
            elif not math.isfinite(p[0]):
                result, text = MavResult.DENIED, "Hold: param1 must be a time [s], or < 0 to release"
            elif p[0] < 0:
                self.hold = None
                result = MavResult.ACCEPTED
            else:  # acknowledged when reached (ack_hold)
                self.hold = Hold(float(p[0]), link, (msg.get_srcSystem(), msg.get_srcComponent()))
                return None
        if result != MavResult.ACCEPTED:
            self.refuse("command")
        self._ack(link, msg, cmd, result)
        self._report(text, result, link)
        return None

    def ack_step(self, req: StepRequest) -> None:
        if req.link is not None and req.ack_to is not None:
            self._each([req.link], "command_ack", MAV_CMD_STEP, int(MavResult.ACCEPTED), 100, 0, *req.ack_to)

    def held(self, t_next_s: float) -> bool:
        """Whether a period ending at ``t_next_s`` must wait (a hold is set and that would pass it)."""
        return self.hold is not None and t_next_s > self.hold.at_s + 1e-9

    def ack_hold(self) -> None:
        """Acknowledge the hold (once): a step waits at it (the bridge's lock-step loop calls this)."""
        h = self.hold
        if h is not None and not h.acked:
            h.acked = True
            self._each([h.link], "command_ack", MAV_CMD_HOLD, int(MavResult.ACCEPTED), 100, hold_ms(h.at_s),
                       *h.ack_to)

    def _handle_position_target(self, link: Link, msg: Any) -> None:
        pos_ignored = msg.type_mask & 0b111
        if msg.coordinate_frame != mav.MAV_FRAME_LOCAL_NED or pos_ignored:
            self.refuse("setpoint")
            self.statustext(Severity.WARNING, "Position target: only LOCAL_NED positions", [link])
            return
        yaw = None if msg.type_mask & 1024 else float(msg.yaw)
        values = [msg.x, msg.y, msg.z] + ([yaw] if yaw is not None else [])
        if not all(math.isfinite(v) for v in values):
            self.refuse("setpoint")
            self.statustext(Severity.WARNING, "Position target refused: NaN/inf", [link])
            return
        out = self.ap.set_position_target_enu(frames.ned_to_enu([msg.x, msg.y, msg.z]), yaw)
        if not out.ok:
            self.refuse("setpoint")
        if out.text:
            self.statustext(Severity.WARNING, out.text, [link])

    def _param_value(self, link: Link, name: str) -> None:
        spec = self.params.spec(name)
        self._each([link], "param_value", name.encode("ascii"), float(self.params[name]), int(spec.ptype),
                   len(self.params), self.params.index(name))

    def _handle_param(self, link: Link, msg: Any) -> None:
        kind = msg.get_type()
        if kind == "PARAM_REQUEST_LIST":
            for name in self.params.names():
                self._param_value(link, name)
            return
        pid = msg.param_id
        name = pid.decode("ascii", "replace") if isinstance(pid, bytes) else str(pid)
        name = name.rstrip("\x00")
        if kind == "PARAM_REQUEST_READ":
            if msg.param_index >= 0:
                name = self.params.by_index(int(msg.param_index)) or ""
            if name in self.params:
                self._param_value(link, name)
            else:
                self.refuse("param")
                self.statustext(Severity.WARNING, f"Unknown parameter {name[:16]}", [link])
            return
        result, value = self.params.set(name, float(msg.param_value))
        if result in (SetResult.UNKNOWN, SetResult.NOT_FINITE):
            self.refuse("param")
        if result == SetResult.UNKNOWN:
            self.statustext(Severity.WARNING, f"Unknown parameter {name[:16]}", [link])
            return
        if result == SetResult.NOT_FINITE:
            self.statustext(Severity.WARNING, f"{name}: value refused (NaN/inf)", [link])
        elif result == SetResult.CLAMPED:
            self.statustext(Severity.WARNING, f"{name} clamped to {value:g}", [link])
        self.log(f"PARAM {name} = {value} ({result.value})")
        if name in STREAM_RATE_PARAMS:
            self._apply_stream_rate(STREAM_RATE_PARAMS[name])
        self._param_value(link, name)
        for lk in self.links:  # ArduPilot broadcasts the new value to every channel
            if lk is not link:
                self._param_value(lk, name)


def _flag(value: float, flag: int) -> bool:
    """``int(value) & flag`` for a float parameter that may be NaN, infinite or huge."""
    return math.isfinite(value) and 0 <= value < 2**32 and bool(int(value) & flag)


def mode_name(mode: int) -> str:
    try:
        return CopterMode(mode).name
    except ValueError:
        return str(mode)
