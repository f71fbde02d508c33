"""A MAVLink session with the autopilot (ArduCopter first), over a link chosen by URI.

One reader thread parses everything the autopilot sends into a :class:`Telemetry` snapshot, command
acknowledgements and parameter values; senders take a lock. Every call that waits has a timeout and
fails with a typed :class:`LinkError` naming what did not answer.

MAVLink 2 signing (``signing_key``): every frame we send carries the 13-byte signature
``link_id | timestamp(48 bit, 10 us since 2015-01-01) | SHA-256(key | frame | link_id | timestamp)[:6]``
and every frame we accept must carry a valid one. :func:`enable_signing` installs
:func:`strict_check_signature` in place of pymavlink's check, which records a stream's timestamp *before*
it checks the signature: one forged frame with a timestamp far in the future would then make every real
frame of that (link id, system, component) stream look like a replay. The MAVLink C library (and so
ArduPilot) checks the signature first; so do we.
"""

from __future__ import annotations

import hashlib
import math
import os
import struct
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from enum import IntEnum, StrEnum
from pathlib import Path
from typing import Any

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil

from mavp.frames import enu_to_ned, euler_from_quat, q_body_to_ned_from_enu
from onboard.link.setpoint import TYPE_MASK_IGNORE_BODY_RATES, ClimbRateMapping, attitude_target_fields
from onboard.link.uri import parse_link_uri
from onboard.planner.types import Setpoint

mavlink = mavutil.mavlink

SIGNING_EPOCH_UNIX_S = 1420070400      # MAVLink signing timestamps count 10 us units from 2015-01-01 UTC
SIGNING_NEW_STREAM_WINDOW = 6000 * 1000  # a new stream may start at most 60 s behind our timestamp


def signing_timestamp_now() -> int:
    """The current MAVLink signing timestamp [10 us since 2015-01-01 UTC]."""
    return int(max(time.time() - SIGNING_EPOCH_UNIX_S, 0.0) * 100_000)


def parse_signing_key(text: str) -> bytes:
    """A signing key from 64 hex digits (surrounding whitespace ignored); ValueError otherwise."""
    try:
        raw = bytes.fromhex(text.strip())
    except ValueError:
        raise ValueError("a MAVLink signing key is 64 hex digits") from None
    if len(raw) != 32:
        raise ValueError(f"a MAVLink signing key is 32 bytes (64 hex digits), got {len(raw)} bytes")
    return raw


def load_signing_key_file(path: str | Path) -> bytes:
    """Read a key written by ``deploy/mavlink-signing-key.sh``; refuse one that others may read (like ssh)."""
    p = Path(path)
    try:
        mode = p.stat().st_mode
        text = p.read_text()
    except OSError as exc:
        raise ValueError(f"cannot read signing key {p}: {exc.strerror}") from None
    if mode & 0o077:
        raise ValueError(f"signing key {p} is readable by group/others (mode {mode & 0o777:o}); chmod 600 it")
    return parse_signing_key(text)


def strict_check_signature(mav: Any, msgbuf: bytearray, src_system: int, src_component: int) -> bool:
    """Check one signed frame: signature first, then the replay rule; set ``mav.signing.last_reject``.

    The frame ends with ``link_id(1) timestamp(6) signature(6)``. Accepted iff
    ``SHA-256(key | frame[:-6])[:6] == signature`` and the timestamp is newer than the last accepted one of
    the stream (link_id, src_system, src_component), or, for a stream not seen yet, at most 60 s behind
    our own timestamp (MAVLink's rule). A replayed frame repeats its timestamp and is refused; only
    accepted frames move a stream's timestamp (and ours, to the largest accepted one).
    """
    signing = mav.signing
    h = hashlib.sha256()
    h.update(signing.secret_key)
    h.update(msgbuf[:-6])
    if h.digest()[:6] != bytes(msgbuf[-6:]):
        signing.last_reject = "bad_signature"
        return False
    link_id = msgbuf[-13]
    tlow, thigh = struct.unpack("<IH", bytes(msgbuf[-12:-6]))
    timestamp = tlow + (thigh << 32)
    stream = (link_id, src_system, src_component)
    last = signing.stream_timestamps.get(stream)
    if last is not None and timestamp <= last:
        signing.last_reject = "replay"
        return False
    if last is None and timestamp + SIGNING_NEW_STREAM_WINDOW < signing.timestamp:
        signing.last_reject = "replay"   # an old recording of a stream we have not heard from yet
        return False
    signing.stream_timestamps[stream] = timestamp
    signing.timestamp = max(signing.timestamp, timestamp)
    signing.last_reject = ""
    return True


def enable_signing(conn: Any, key: bytes, link_id: int | None = None,
                   allow_unsigned: Callable[[Any, int], bool] | None = None) -> None:
    """Sign everything ``conn`` sends and accept only correctly signed, fresh frames.

    ``allow_unsigned(mav, msg_id)`` may let chosen unsigned messages through (ArduPilot lets unsigned
    RADIO_STATUS in); without it every unsigned frame, MAVLink 1 included, becomes BAD_DATA with reason
    "Invalid signature".
    """
    if len(key) != 32:
        raise ValueError("a MAVLink signing key is 32 bytes")
    conn.setup_signing(bytes(key), sign_outgoing=True, allow_unsigned_callback=allow_unsigned or _refuse_unsigned,
                       initial_timestamp=signing_timestamp_now(), link_id=link_id)
    conn.mav.signing.last_reject = ""
    # an instance attribute shadows MAVLink.check_signature, which MAVLink.decode calls
    conn.mav.check_signature = lambda buf, sys_id, comp_id: strict_check_signature(conn.mav, buf, sys_id, comp_id)


def _refuse_unsigned(mav: Any, msg_id: int) -> bool:
    return False


class CopterMode(IntEnum):
    """ArduCopter custom modes (SEED-NOTES)."""

    STABILIZE = 0
    ALT_HOLD = 2
    GUIDED = 4
    LOITER = 5
    LAND = 9
    GUIDED_NOGPS = 20


class LinkError(ConnectionError):
    """The autopilot did not answer, refused a command, or the link failed."""


class CommandResult(StrEnum):
    ACCEPTED = "accepted"
    DENIED = "denied"
    FAILED = "failed"
    TIMEOUT = "timeout"
    OTHER = "other"


@dataclass(frozen=True)
class Telemetry:
    heartbeat_t_s: float = -math.inf   # local monotonic time of the last autopilot HEARTBEAT
    mode: str = "UNKNOWN"
    armed: bool = False
    landed: bool = True
    attitude_ned_rad: tuple[float, float, float] = (0.0, 0.0, 0.0)  # roll, pitch, yaw (FRD/NED)
    attitude_t_s: float = -math.inf    # local monotonic time of the last ATTITUDE (-inf: none yet)
    pos_ned_m: tuple[float, float, float] | None = None
    vel_ned_m_s: tuple[float, float, float] | None = None
    battery_remaining_pct: int = -1
    time_boot_s: float = 0.0   # the autopilot's clock, from LOCAL_POSITION_NED (the bridge's sim time)
    mocap_seq: int = -1        # lock-step simulator: the newest mocap frame it has published (NAMED_VALUE_INT)
    statustext: tuple[str, ...] = ()


def _mode_name(custom_mode: int) -> str:
    try:
        return CopterMode(custom_mode).name
    except ValueError:
        return f"MODE_{custom_mode}"


@dataclass
class VehicleSession:
    """Talks to one autopilot. ``uri`` as :mod:`onboard.link.uri`; ``signing_key`` enables MAVLink 2 signing."""

    uri: str
    source_system: int = 245
    source_component: int = mavlink.MAV_COMP_ID_ONBOARD_COMPUTER
    signing_key: bytes | None = None
    mapping: ClimbRateMapping = field(default_factory=ClimbRateMapping)
    _telemetry: Telemetry = field(default_factory=Telemetry)
    _lock: threading.Lock = field(default_factory=threading.Lock)
    _send_lock: threading.Lock = field(default_factory=threading.Lock)
    _acks: dict[int, tuple[int, float]] = field(default_factory=dict)
    _params: dict[str, float] = field(default_factory=dict)
    _texts: deque[str] = field(default_factory=lambda: deque(maxlen=20))
    _stop: threading.Event = field(default_factory=threading.Event)
    _thread: threading.Thread | None = None
    _conn: Any = None
    target_system: int = 1
    target_component: int = 1
    rx_errors: int = 0

    # --- lifecycle -------------------------------------------------------------------------------
    def open(self, timeout_s: float = 10.0) -> None:
        link = parse_link_uri(self.uri)
        kwargs: dict[str, Any] = {"source_system": self.source_system,
                                  "source_component": self.source_component, "autoreconnect": True}
        if link.scheme == "serial":
            kwargs["baud"] = link.baud
        self._conn = mavutil.mavlink_connection(link.pymavlink_device(), **kwargs)
        if self.signing_key is not None:
            enable_signing(self._conn, self.signing_key)
        self._thread = threading.Thread(target=self._reader, name="mavlink-rx", daemon=True)
        self._thread.start()
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if self._conn.mavlink20() is not None and self.telemetry().heartbeat_t_s > -math.inf:
                break
            if link.scheme == "udpout":
                self._send_heartbeat()  # an udpout peer only learns of us when we speak first
            time.sleep(0.1)
        else:
            self.close()
            raise LinkError(f"no autopilot HEARTBEAT on {self.uri} within {timeout_s:.1f} s")

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=1.0)
        if self._conn is not None:
            self._conn.close()
            self._conn = None

    def __enter__(self) -> VehicleSession:
        self.open()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --- reading ---------------------------------------------------------------------------------
    def telemetry(self) -> Telemetry:
        with self._lock:
            return self._telemetry

    def _update(self, **kw: Any) -> None:
        with self._lock:
            self._telemetry = replace(self._telemetry, **kw)

    def _reader(self) -> None:
        while not self._stop.is_set():
            try:
                msg = self._conn.recv_match(blocking=True, timeout=0.1)
            except Exception:  # a broken datagram or a closed socket must not end the reader
                self.rx_errors += 1
                continue
            if msg is None:
                continue
            self._handle(msg)

    def _handle(self, msg: Any) -> None:
        kind = msg.get_type()
        if kind == "BAD_DATA":
            self.rx_errors += 1
            return
        if kind == "HEARTBEAT":
            if msg.type == mavlink.MAV_TYPE_GCS or msg.autopilot == mavlink.MAV_AUTOPILOT_INVALID:
                return
            self.target_system, self.target_component = msg.get_srcSystem(), msg.get_srcComponent()
            self._update(heartbeat_t_s=time.monotonic(), mode=_mode_name(msg.custom_mode),
                         armed=bool(msg.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED))
        elif kind == "ATTITUDE":
            self._update(attitude_ned_rad=(msg.roll, msg.pitch, msg.yaw), attitude_t_s=time.monotonic())
        elif kind == "LOCAL_POSITION_NED":
            self._update(pos_ned_m=(msg.x, msg.y, msg.z), vel_ned_m_s=(msg.vx, msg.vy, msg.vz),
                         time_boot_s=msg.time_boot_ms / 1000.0)
        elif kind == "EXTENDED_SYS_STATE":
            self._update(landed=msg.landed_state == mavlink.MAV_LANDED_STATE_ON_GROUND)
        elif kind == "SYS_STATUS":
            self._update(battery_remaining_pct=int(msg.battery_remaining))
        elif kind == "COMMAND_ACK":
            with self._lock:
                self._acks[int(msg.command)] = (int(msg.result), time.monotonic())
        elif kind == "PARAM_VALUE":
            name = msg.param_id if isinstance(msg.param_id, str) else msg.param_id.decode()
            with self._lock:
                self._params[name.rstrip("\x00")] = float(msg.param_value)
        elif kind == "NAMED_VALUE_INT":
            name = msg.name if isinstance(msg.name, str) else msg.name.decode(errors="replace")
            if name.rstrip("\x00") == "MOCAP_SEQ":
                self._update(mocap_seq=int(msg.value))
        elif kind == "STATUSTEXT":
            self._texts.append(str(msg.text))
            self._update(statustext=tuple(self._texts))

    # --- sending ---------------------------------------------------------------------------------
    def _send(self, fn: str, *args: Any) -> None:
        if self._conn is None:
            raise LinkError("session is not open")
        with self._send_lock:
            getattr(self._conn.mav, fn)(*args)

    def _send_heartbeat(self) -> None:
        self._send("heartbeat_send", mavlink.MAV_TYPE_ONBOARD_CONTROLLER, mavlink.MAV_AUTOPILOT_INVALID, 0, 0,
                   mavlink.MAV_STATE_ACTIVE)

    def heartbeat(self) -> None:
        """Our own HEARTBEAT (call at ~1 Hz)."""
        self._send_heartbeat()

    def command(self, command: int, params: tuple[float, ...] = (), timeout_s: float = 3.0,
                retries: int = 2) -> CommandResult:
        p = [*params, *([0.0] * (7 - len(params)))]
        for attempt in range(retries + 1):
            sent = time.monotonic()
            self._send("command_long_send", self.target_system, self.target_component, command, attempt, *p)
            while time.monotonic() - sent < timeout_s / (retries + 1):
                with self._lock:
                    ack = self._acks.get(command)
                if ack is not None and ack[1] >= sent:
                    res = ack[0]
                    if res == mavlink.MAV_RESULT_ACCEPTED:
                        return CommandResult.ACCEPTED
                    if res in (mavlink.MAV_RESULT_DENIED, mavlink.MAV_RESULT_TEMPORARILY_REJECTED):
                        return CommandResult.DENIED
                    if res == mavlink.MAV_RESULT_IN_PROGRESS:
                        continue
                    return CommandResult.FAILED
                time.sleep(0.01)
        return CommandResult.TIMEOUT

    def set_mode(self, mode: CopterMode, timeout_s: float = 3.0) -> CommandResult:
        return self.command(mavlink.MAV_CMD_DO_SET_MODE,
                            (mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, int(mode)), timeout_s)

    def arm(self, timeout_s: float = 3.0) -> CommandResult:
        return self.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, (1.0,), timeout_s)

    def disarm(self, timeout_s: float = 3.0) -> CommandResult:
        return self.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, (0.0,), timeout_s)

    def takeoff(self, altitude_m: float, timeout_s: float = 3.0) -> CommandResult:
        return self.command(mavlink.MAV_CMD_NAV_TAKEOFF, (0, 0, 0, math.nan, 0, 0, altitude_m), timeout_s)

    def land(self, timeout_s: float = 3.0) -> CommandResult:
        return self.command(mavlink.MAV_CMD_NAV_LAND, (), timeout_s)

    def read_param(self, name: str, timeout_s: float = 2.0) -> float:
        for _ in range(3):
            sent = time.monotonic()
            self._send("param_request_read_send", self.target_system, self.target_component, name.encode(), -1)
            while time.monotonic() - sent < timeout_s / 3:
                with self._lock:
                    if name in self._params:
                        return self._params[name]
                time.sleep(0.01)
        raise LinkError(f"parameter {name} was not answered within {timeout_s:.1f} s")

    def load_climb_mapping(self) -> ClimbRateMapping:
        """WPNAV_SPEED_UP/DN from the autopilot: the climb-rate reading of the thrust field."""
        self.mapping = ClimbRateMapping.from_params(self.read_param("WPNAV_SPEED_UP"),
                                                    self.read_param("WPNAV_SPEED_DN"))
        return self.mapping

    def send_attitude(self, sp: Setpoint, yaw_ned_rad: float, time_boot_ms: int = 0) -> None:
        q, thrust = attitude_target_fields(sp, yaw_ned_rad, self.mapping)
        self._send("set_attitude_target_send", time_boot_ms, self.target_system, self.target_component,
                   TYPE_MASK_IGNORE_BODY_RATES, q, 0.0, 0.0, 0.0, thrust)

    def send_ekf_origin(self, lat_deg: float, lon_deg: float, alt_m: float) -> None:
        """SET_GPS_GLOBAL_ORIGIN: the EKF origin a GPS-less ArduPilot needs for mocap-fed GUIDED flight."""
        self._send("set_gps_global_origin_send", self.target_system, round(lat_deg * 1e7),
                   round(lon_deg * 1e7), round(alt_m * 1000), int(time.time() * 1e6))

    def send_vision_position(self, t_usec: int, pos_enu_m: Any, q_wxyz_body_to_enu: Any) -> None:
        """Mocap for the autopilot's EKF: VISION_POSITION_ESTIMATE in NED with roll/pitch/yaw (FRD)."""
        p = enu_to_ned(pos_enu_m)
        roll, pitch, yaw = euler_from_quat(q_body_to_ned_from_enu(q_wxyz_body_to_enu))
        self._send("vision_position_estimate_send", int(t_usec), float(p[0]), float(p[1]), float(p[2]),
                   roll, pitch, yaw)
