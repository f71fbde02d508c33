"""The bridge's MAVLink face: ArduCopter-SITL-like telemetry, commands, parameters and STATUSTEXT (pymavlink).

NED/FRD on the wire, ENU/FLU inside; every conversion goes through :mod:`mavp.frames`.

Links are pymavlink connections given by URI (``udpout:127.0.0.1:14550`` sends to a ground station that
listens, like SITL's default; ``udpin:127.0.0.1:14551`` listens and answers the last sender; ``tcp:``,
``tcpin:`` likewise; ``udpin://host:port`` is accepted too). Each link has its own stream rates, as
ArduPilot keeps per-channel rates: a ground station that asks for 4 Hz with REQUEST_DATA_STREAM does not
slow another link's 20 Hz.

Sent: HEARTBEAT (1 Hz wall clock, always), SYS_STATUS, ATTITUDE, ATTITUDE_QUATERNION, LOCAL_POSITION_NED,
GLOBAL_POSITION_INT (flat-earth about the configured origin), GPS_RAW_INT, EXTENDED_SYS_STATE,
HOME_POSITION (streams on simulated time, intervals below), AUTOPILOT_VERSION and any stream on
REQUEST_MESSAGE, STATUSTEXT, COMMAND_ACK, PARAM_VALUE.

Handled: COMMAND_LONG and COMMAND_INT (COMPONENT_ARM_DISARM, DO_SET_MODE, NAV_TAKEOFF, NAV_LAND,
REQUEST_MESSAGE, SET_MESSAGE_INTERVAL, REQUEST_AUTOPILOT_CAPABILITIES, GET_HOME_POSITION, USER_1 = the
lock-step "step" command; others get MAV_RESULT_UNSUPPORTED), SET_MODE (acknowledged with COMMAND_ACK for
command id 11, as ArduPilot does), SET_ATTITUDE_TARGET, SET_POSITION_TARGET_LOCAL_NED (positions only),
PARAM_REQUEST_LIST, PARAM_REQUEST_READ, PARAM_SET, REQUEST_DATA_STREAM. Bytes that do not parse, messages
for another system, NaN/inf fields and out-of-range values are dropped, refused or clamped with a
STATUSTEXT; nothing a client sends raises out of :meth:`MavlinkServer.poll`.
"""

from __future__ import annotations

import contextlib
import math
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

os.environ.setdefault("MAVLINK20", "1")

from pymavlink import mavutil

from mavp import frames
from sim_bridge.autopilot import Autopilot, CopterMode, MavResult, Severity
from sim_bridge.params import ParamServer, SetResult

mav: Any = mavutil.mavlink

# Default stream intervals [s of simulated time]; per link, changed by SET_MESSAGE_INTERVAL.
DEFAULT_INTERVALS_S: dict[str, float] = {
    "SYS_STATUS": 1.0,
    "ATTITUDE": 0.05,
    "ATTITUDE_QUATERNION": 0.1,
    "LOCAL_POSITION_NED": 0.05,
    "GLOBAL_POSITION_INT": 0.1,
    "GPS_RAW_INT": 1.0,
    "EXTENDED_SYS_STATE": 0.5,
    "HOME_POSITION": 2.0,
}
MSG_IDS = {name: getattr(mav, f"MAVLINK_MSG_ID_{name}") for name in [*DEFAULT_INTERVALS_S, "HEARTBEAT",
                                                                       "AUTOPILOT_VERSION"]}
NAMES_BY_ID = {v: k for k, v in MSG_IDS.items()}
DATA_STREAMS = {  # REQUEST_DATA_STREAM id -> messages (ArduPilot's grouping)
    mav.MAV_DATA_STREAM_EXTENDED_STATUS: ("SYS_STATUS", "GPS_RAW_INT", "EXTENDED_SYS_STATE"),
    mav.MAV_DATA_STREAM_POSITION: ("LOCAL_POSITION_NED", "GLOBAL_POSITION_INT"),
    mav.MAV_DATA_STREAM_EXTRA1: ("ATTITUDE", "ATTITUDE_QUATERNION"),
}
SENSORS = (mav.MAV_SYS_STATUS_SENSOR_3D_GYRO | mav.MAV_SYS_STATUS_SENSOR_3D_ACCEL
           | mav.MAV_SYS_STATUS_SENSOR_3D_MAG | mav.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
           | mav.MAV_SYS_STATUS_SENSOR_GPS | mav.MAV_SYS_STATUS_SENSOR_VISION_POSITION
           | mav.MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL | mav.MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
           | mav.MAV_SYS_STATUS_SENSOR_YAW_POSITION | mav.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
           | mav.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL | mav.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
           | mav.MAV_SYS_STATUS_AHRS | mav.MAV_SYS_STATUS_SENSOR_BATTERY | mav.MAV_SYS_STATUS_PREARM_CHECK)
CAPABILITIES = (mav.MAV_PROTOCOL_CAPABILITY_MAVLINK2 | mav.MAV_PROTOCOL_CAPABILITY_SET_ATTITUDE_TARGET
                | mav.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
                | mav.MAV_PROTOCOL_CAPABILITY_COMMAND_INT | mav.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
                | mav.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST)
FLIGHT_SW_VERSION = (4 << 24) | (5 << 16) | (0 << 8) | 255   # "ArduCopter 4.5.0 official"-like
MAV_CMD_STEP = mav.MAV_CMD_USER_1
MAX_STEPS_PER_COMMAND = 100_000


@dataclass(frozen=True)
class Snapshot:
    """The vehicle as telemetry reports it, at simulated time ``t_s``."""

    t_s: float
    pos_enu_m: np.ndarray
    vel_enu_m_s: np.ndarray
    q_wxyz_body_to_ned: np.ndarray
    rates_frd_rad_s: np.ndarray


@dataclass(frozen=True)
class Origin:
    lat_deg: float
    lon_deg: float
    alt_m: float


@dataclass
class StepRequest:
    """Lock-step: advance ``periods`` control periods, then acknowledge (if ``ack``) on ``link``."""

    periods: int
    link: Link | None = None
    ack_to: tuple[int, int] | None = None


@dataclass
class Link:
    uri: str
    conn: Any
    intervals_s: dict[str, float] = field(default_factory=lambda: dict(DEFAULT_INTERVALS_S))
    next_due_s: dict[str, float] = field(default_factory=dict)
    gcs_seen: bool = False


def normalise_uri(uri: str) -> str:
    """``udpin://127.0.0.1:14540`` -> ``udpin:127.0.0.1:14540``; check the scheme."""
    u = uri.strip().replace("://", ":", 1)
    scheme = u.split(":", 1)[0]
    if scheme not in ("udpin", "udpout", "udp", "tcp", "tcpin"):
        raise ValueError(f"MAVLink URI {uri!r}: scheme must be udpin, udpout, udp, tcp or tcpin")
    return u


class MavlinkServer:
    """Owns the links; :meth:`poll` handles what arrived, :meth:`send_streams` what is due."""

    def __init__(self, uris: list[str], autopilot: Autopilot, params: ParamServer, origin: Origin,
                 lockstep: bool = False, log: Callable[[str], None] | None = None) -> None:
        self.ap = autopilot
        self.params = params
        self.origin = origin
        self.lockstep = lockstep
        self.log = log or (lambda s: None)
        self.links: list[Link] = []
        self._snap: Snapshot | None = None
        self._last_hb_wall = -math.inf
        self._hb_state = (autopilot.mode, autopilot.armed)
        self.bad_packets = 0
        sysid = int(params["SYSID_THISMAV"])
        for uri in uris:
            u = normalise_uri(uri)
            conn = mavutil.mavlink_connection(u, source_system=sysid, source_component=1,
                                              dialect="ardupilotmega", autoreconnect=True)
            conn.first_byte = False  # speak MAVLink 2 whatever the first datagram's magic byte is
            self.links.append(Link(u, conn))

    @property
    def sysid(self) -> int:
        return int(self.params["SYSID_THISMAV"])

    def close(self) -> None:
        for link in self.links:
            with contextlib.suppress(OSError):
                link.conn.close()

    def filenos(self) -> list[int]:
        out = []
        for link in self.links:
            with contextlib.suppress(AttributeError, OSError):
                out.append(link.conn.port.fileno())
        return out

    # --- sending ---------------------------------------------------------------------------------
    def _each(self, links: list[Link] | None, name: str, *args: Any) -> None:
        for link in links if links is not None else self.links:
            link.conn.mav.srcSystem = self.sysid
            with contextlib.suppress(OSError):  # nobody listening on a udpout/tcp peer yet
                getattr(link.conn.mav, f"{name}_send")(*args)

    def statustext(self, severity: Severity, text: str, links: list[Link] | None = None) -> None:
        self.log(f"STATUSTEXT {severity.name}: {text}")
        self._each(links, "statustext", int(severity), text[:50].encode("ascii", "replace"))

    def flush_autopilot_texts(self) -> None:
        while self.ap.statustexts:
            sev, text = self.ap.statustexts.popleft()
            self.statustext(sev, text)

    def heartbeat_tick(self, wall_s: float) -> None:
        if wall_s - self._last_hb_wall >= 1.0:
            self._last_hb_wall = wall_s
            self.send_heartbeat()

    def send_heartbeat(self, links: list[Link] | None = None) -> None:
        ap = self.ap
        base = (mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | mav.MAV_MODE_FLAG_STABILIZE_ENABLED
                | mav.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED)
        if ap.in_guided:
            base |= mav.MAV_MODE_FLAG_GUIDED_ENABLED
        if ap.armed:
            base |= mav.MAV_MODE_FLAG_SAFETY_ARMED
        status = mav.MAV_STATE_ACTIVE if ap.armed else mav.MAV_STATE_STANDBY
        self._each(links, "heartbeat", mav.MAV_TYPE_QUADROTOR, mav.MAV_AUTOPILOT_ARDUPILOTMEGA, base,
                   int(ap.mode), status, 3)

    def _boot_ms(self, t_s: float) -> int:
        return round(t_s * 1000.0) & 0xFFFFFFFF

    def send_message(self, name: str, links: list[Link] | None = None) -> bool:
        """Send one message by name now; False if this server cannot produce it."""
        s = self._snap
        if name == "HEARTBEAT":
            self.send_heartbeat(links)
            return True
        if name == "AUTOPILOT_VERSION":
            self._each(links, "autopilot_version", CAPABILITIES, FLIGHT_SW_VERSION, 0, 0, 0,
                       [0] * 8, [0] * 8, [0] * 8, 0, 0, self.sysid)
            return True
        if name == "SYS_STATUS":
            self._each(links, "sys_status", SENSORS, SENSORS, SENSORS, 100, 12600, -1, 100, 0,
                       self.bad_packets & 0xFFFF, 0, 0, 0, 0)
            return True
        if name == "EXTENDED_SYS_STATE":
            self._each(links, "extended_sys_state", mav.MAV_VTOL_STATE_UNDEFINED, int(self.ap.landed_state))
            return True
        if name == "HOME_POSITION":
            home = self.ap.home_enu_m
            lat, lon, alt = frames.enu_to_geodetic(home, self.origin.lat_deg, self.origin.lon_deg,
                                                   self.origin.alt_m)
            n, e, d = frames.enu_to_ned(home)
            self._each(links, "home_position", int(lat * 1e7), int(lon * 1e7), int(alt * 1000), n, e, d,
                       [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0, int((s.t_s if s else 0.0) * 1e6))
            return True
        if s is None:
            return False
        t_ms = self._boot_ms(s.t_s)
        if name == "ATTITUDE":
            r, p, y = frames.euler_from_quat(s.q_wxyz_body_to_ned)
            w = s.rates_frd_rad_s
            self._each(links, "attitude", t_ms, r, p, y, float(w[0]), float(w[1]), float(w[2]))
        elif name == "ATTITUDE_QUATERNION":
            w = s.rates_frd_rad_s
            self._each(links, "attitude_quaternion", t_ms, *[float(c) for c in s.q_wxyz_body_to_ned],
                       float(w[0]), float(w[1]), float(w[2]))
        elif name == "LOCAL_POSITION_NED":
            pn = frames.enu_to_ned(s.pos_enu_m)
            vn = frames.enu_to_ned(s.vel_enu_m_s)
            self._each(links, "local_position_ned", t_ms, *[float(c) for c in pn], *[float(c) for c in vn])
        elif name in ("GLOBAL_POSITION_INT", "GPS_RAW_INT"):
            lat, lon, alt = frames.enu_to_geodetic(s.pos_enu_m, self.origin.lat_deg, self.origin.lon_deg,
                                                   self.origin.alt_m)
            vn = frames.enu_to_ned(s.vel_enu_m_s)
            hdg = round(math.degrees(self.ap.yaw_ned_rad) * 100) % 36000
            if name == "GLOBAL_POSITION_INT":
                rel = (s.pos_enu_m[2] - self.ap.home_enu_m[2]) * 1000
                self._each(links, "global_position_int", t_ms, int(lat * 1e7), int(lon * 1e7),
                           int(alt * 1000), int(rel), *[round(c * 100) for c in vn], hdg)
            else:
                gs = round(math.hypot(vn[0], vn[1]) * 100)
                cog = round(math.degrees(math.atan2(vn[1], vn[0])) * 100) % 36000 if gs > 0 else 0
                self._each(links, "gps_raw_int", int(s.t_s * 1e6), mav.GPS_FIX_TYPE_3D_FIX, int(lat * 1e7),
                           int(lon * 1e7), int(alt * 1000), 70, 100, gs, cog, 14)
        else:
            return False
        return True

    def send_streams(self, snap: Snapshot, exclude: tuple[str, ...] = ()) -> None:
        """Send every stream due at ``snap.t_s`` on every link (its own rates)."""
        self._snap = snap
        for link in self.links:
            for name, interval in link.intervals_s.items():
                if interval <= 0 or name in exclude:
                    continue
                due = link.next_due_s.get(name, 0.0)
                if snap.t_s + 1e-9 >= due:
                    self.send_message(name, [link])
                    # keep the cadence, but never build a backlog after a pause
                    link.next_due_s[name] = max(due + interval, snap.t_s + 0.5 * interval)

    def update_snapshot(self, snap: Snapshot) -> None:
        self._snap = snap

    # --- receiving -------------------------------------------------------------------------------
    def poll(self, t_s: float) -> list[StepRequest]:
        """Handle everything that has arrived; return lock-step step requests in arrival order."""
        steps: list[StepRequest] = []
        for link in self.links:
            for _ in range(1000):
                try:
                    msgs = self._receive(link)
                except Exception as exc:  # pymavlink raises assorted types on broken input
                    self.bad_packets += 1
                    self.log(f"dropped undecodable input on {link.uri}: {type(exc).__name__}")
                    continue
                if msgs is None:
                    break
                for msg in msgs:
                    try:
                        req = self._handle(link, msg, t_s)
                    except Exception as exc:  # a client's bad values must never stop the simulator
                        self.bad_packets += 1
                        self.statustext(Severity.ERROR, f"{msg.get_type()} refused: {type(exc).__name__}",
                                        [link])
                        continue
                    if req is not None:
                        steps.append(req)
        self.flush_autopilot_texts()
        self.heartbeat_if_changed()
        return steps

    def heartbeat_if_changed(self) -> None:
        """An extra HEARTBEAT at once when mode or armed state changed (clients see it without waiting)."""
        state = (self.ap.mode, self.ap.armed)
        if state != self._hb_state:
            self._hb_state = state
            self.send_heartbeat()

    def _receive(self, link: Link) -> list[Any] | None:
        """The messages of one datagram (UDP) or of the stream so far (TCP); None when nothing came.

        A UDP datagram holds whole frames, so whatever partial frame is left at its end is garbage: it is
        dropped, or a stray length byte in it would swallow the next, valid datagrams (pymavlink's parser
        keeps its buffer across datagrams).
        """
        conn = link.conn
        if not link.uri.startswith("udp"):
            m = conn.recv_msg()
            return None if m is None else [m]
        data = conn.recv()
        if not data:
            return None
        out = []
        m = conn.mav.parse_char(data)
        while m is not None:
            conn.post_message(m)
            out.append(m)
            m = conn.mav.parse_char(b"")
        if conn.mav.buf_len() > 0:
            self.bad_packets += 1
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
            self.bad_packets += 1
            return None
        if kind == "HEARTBEAT":
            if not link.gcs_seen:
                link.gcs_seen = True
                self.log(f"peer sys {msg.get_srcSystem()} comp {msg.get_srcComponent()} on {link.uri}")
            return None
        if not self._for_us(msg):
            return None
        if kind in ("COMMAND_LONG", "COMMAND_INT"):
            return self._handle_command(link, msg)
        if kind == "SET_MODE":
            out = self.ap.set_mode(msg.custom_mode) if msg.base_mode & mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED \
                else None
            result = out.result if out is not None else MavResult.DENIED
            self._ack(link, msg, mav.MAVLINK_MSG_ID_SET_MODE, result)
            self._report(out.text if out else "SET_MODE needs the custom-mode flag", result, link)
            return None
        if kind == "SET_ATTITUDE_TARGET":
            out = self.ap.set_attitude_target(t_s, int(msg.type_mask), np.array(msg.q, float),
                                              float(msg.body_yaw_rate), float(msg.thrust))
            if out.text:
                self.statustext(Severity.WARNING, out.text, [link])
            return StepRequest(1) if self.lockstep else None
        if kind == "SET_POSITION_TARGET_LOCAL_NED":
            self._handle_position_target(link, msg)
            return None
        if kind in ("PARAM_REQUEST_LIST", "PARAM_REQUEST_READ", "PARAM_SET"):
            self._handle_param(link, msg)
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

    def _handle_command(self, link: Link, msg: Any) -> StepRequest | None:
        cmd = int(msg.command)
        if msg.get_type() == "COMMAND_INT":
            p = [msg.param1, msg.param2, msg.param3, msg.param4, float(msg.x), float(msg.y), msg.z]
        else:
            p = [msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6, msg.param7]
        result, text = MavResult.UNSUPPORTED, ""
        if cmd == mav.MAV_CMD_COMPONENT_ARM_DISARM:
            if p[0] == 1.0:
                out = self.ap.arm(force=int(p[1]) == 2989)
            elif p[0] == 0.0:
                out = self.ap.disarm(force=int(p[1]) == 21196)
            else:
                out = None
                result, text = MavResult.DENIED, "ARM_DISARM: param1 must be 0 or 1"
            if out is not None:
                result, text = out.result, out.text
                self.log(f"{'ARMED' if self.ap.armed else 'DISARMED'} ({result.name})")
        elif cmd == mav.MAV_CMD_DO_SET_MODE:
            if int(p[0]) & mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED and math.isfinite(p[1]):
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
        self._ack(link, msg, cmd, result)
        self._report(text, result, link)
        return None

    def ack_step(self, req: StepRequest) -> None:
        if req.link is not None and req.ack_to is not None:
            self._each([req.link], "command_ack", MAV_CMD_STEP, int(MavResult.ACCEPTED), 100, 0, *req.ack_to)

    def _handle_position_target(self, link: Link, msg: Any) -> None:
        pos_ignored = msg.type_mask & 0b111
        if msg.coordinate_frame != mav.MAV_FRAME_LOCAL_NED or pos_ignored:
            self.statustext(Severity.WARNING, "Position target: only LOCAL_NED positions", [link])
            return
        yaw = None if msg.type_mask & 1024 else float(msg.yaw)
        values = [msg.x, msg.y, msg.z] + ([yaw] if yaw is not None else [])
        if not all(math.isfinite(v) for v in values):
            self.statustext(Severity.WARNING, "Position target refused: NaN/inf", [link])
            return
        out = self.ap.set_position_target_enu(frames.ned_to_enu([msg.x, msg.y, msg.z]), yaw)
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
                self.statustext(Severity.WARNING, f"Unknown parameter {name[:16]}", [link])
            return
        result, value = self.params.set(name, float(msg.param_value))
        if result == SetResult.UNKNOWN:
            self.statustext(Severity.WARNING, f"Unknown parameter {name[:16]}", [link])
            return
        if result == SetResult.NOT_FINITE:
            self.statustext(Severity.WARNING, f"{name}: value refused (NaN/inf)", [link])
        elif result == SetResult.CLAMPED:
            self.statustext(Severity.WARNING, f"{name} clamped to {value:g}", [link])
        self.log(f"PARAM {name} = {value} ({result.value})")
        self._param_value(link, name)
        for lk in self.links:  # ArduPilot broadcasts the new value to every channel
            if lk is not link:
                self._param_value(lk, name)


def mode_name(mode: int) -> str:
    try:
        return CopterMode(mode).name
    except ValueError:
        return str(mode)
