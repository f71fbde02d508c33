"""The bridge's MAVLink telemetry: what an ArduCopter SITL sends, per link and on simulated time (pymavlink).

NED/FRD on the wire, ENU/FLU inside; every conversion goes through :mod:`mavp.frames`.

Links are pymavlink connections given by URI (``udpout:127.0.0.1:14550`` sends to a ground station that
listens, like SITL's default; ``udpin:127.0.0.1:14551`` listens and answers the last sender; ``tcp:``,
``tcpin:`` likewise; ``udpin://host:port`` is accepted too). Each link has its own stream rates, as
ArduPilot keeps per-channel rates: a ground station that asks for 4 Hz with REQUEST_DATA_STREAM does not
slow another link's 20 Hz.

Sent: HEARTBEAT (1 Hz wall clock, always), SYS_STATUS, ATTITUDE, ATTITUDE_QUATERNION, LOCAL_POSITION_NED,
GLOBAL_POSITION_INT (flat-earth about the configured origin), GPS_RAW_INT, EXTENDED_SYS_STATE,
HOME_POSITION (streams on simulated time, intervals below), AUTOPILOT_VERSION and any stream on
REQUEST_MESSAGE, STATUSTEXT, COMMAND_ACK, PARAM_VALUE. What arrives is :mod:`sim_bridge.mavlink_server`'s.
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
from sim_bridge.autopilot import Autopilot, Severity
from sim_bridge.params import ParamServer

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


class TelemetryServer:
    """The links and everything the vehicle sends on them; :class:`MavlinkServer` adds what it receives."""

    def __init__(self, autopilot: Autopilot, params: ParamServer, origin: Origin,
                 log: Callable[[str], None] | None = None) -> None:
        self._log = log or (lambda s: None)
        self.ap = autopilot
        self.params = params
        self.origin = origin
        self.links: list[Link] = []
        self._snap: Snapshot | None = None
        self._last_hb_wall = -math.inf
        self._hb_state = (autopilot.mode, autopilot.armed)
        self.bad_packets = 0
        self.battery_remaining_pct = 100   # SYS_STATUS battery_remaining; a scheduled fault lowers it

    def log(self, text: str) -> None:
        self._log(text)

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
            pct = int(self.battery_remaining_pct)
            self._each(links, "sys_status", SENSORS, SENSORS, SENSORS, 100, 10800 + 18 * pct, -1, pct, 0,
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

    def heartbeat_if_changed(self) -> None:
        """An extra HEARTBEAT at once when mode or armed state changed (clients see it without waiting).

        The change is logged ("MODE GUIDED", "ARMED", "DISARMED") *before* the HEARTBEAT goes out, so a
        client that saw the HEARTBEAT finds the line in the log.
        """
        state = (self.ap.mode, self.ap.armed)
        if state != self._hb_state:
            if state[0] != self._hb_state[0]:
                self.log(f"MODE {self.ap.mode.name}")
            if state[1] != self._hb_state[1]:
                self.log("ARMED" if self.ap.armed else "DISARMED")
            self._hb_state = state
            self.send_heartbeat()

