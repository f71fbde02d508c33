"""The wire contract between the ground station, the onboard process and the simulator (Zenoh).

One module both sides import. Every message carries ``schema_version`` and a mocap-clock timestamp
``stamp_s`` (seconds on the motion-capture clock), has units in its field names, and is encoded as
msgpack with msgspec. :func:`decode` validates on receipt and raises :class:`WireError` (never anything
else) for a malformed payload, so receivers can count and drop it.

Key expressions live under a vehicle namespace, so several vehicles can share one ground station::

    mavp/<v>/mocap/<body>   MocapPose, one per tracked body per mocap frame (ground -> onboard)
    mavp/<v>/goal           queryable (onboard): GoalRequest -> Reply (accepted, or rejected with a reason)
    mavp/<v>/cmd            queryable (onboard): CommandRequest -> Reply
    mavp/<v>/state          VehicleState, every control cycle (onboard)
    mavp/<v>/plan           PlanMsg, every control cycle (onboard)
    mavp/<v>/status         StatusMsg, every control cycle (onboard)
    mavp/<v>/events         EventMsg, when something happens (any process)
    mavp/<v>/people         ObstacleList: sizes and kinds of the tracked bodies (ground, 1 Hz)
    mavp/<v>/alive/<role>   liveliness tokens (role: onboard, ground, bridge)
    mavp/sim/<v>/mocap/<body>  the simulator's raw mocap stream, which ``mavp ground`` republishes

:class:`MocapSubscriber` is the one receiver of that stream (estimator, ground station, tests); it takes
an open ``zenoh.Session`` (this module does not import zenoh).
"""

from __future__ import annotations

import math
import queue
import re
import threading
import traceback
from collections.abc import Callable, Iterator
from typing import Any

import msgspec

SCHEMA_VERSION = 1
ROOT = "mavp"
_NAME_RE = re.compile(r"^[A-Za-z0-9_\-]{1,64}$")


class WireError(ValueError):
    """A message could not be decoded or failed validation."""


class MocapPose(msgspec.Struct, frozen=True, tag="mocap_pose"):
    """One rigid body (or marker) seen by the motion-capture system in one frame.

    ``q_wxyz_body_to_enu`` rotates body FLU vectors into ENU, scalar first; None for a single marker
    (the payload). ``frame_seq`` is shared by all bodies of one mocap frame.
    """

    body: str
    stamp_s: float
    frame_seq: int
    pos_enu_m: tuple[float, float, float]
    q_wxyz_body_to_enu: tuple[float, float, float, float] | None = None
    schema_version: int = SCHEMA_VERSION
    # wall-clock (Unix) time at which the mocap system delivered the frame, for end-to-end latency
    # between processes that share a clock (one machine, or chrony/PTP); None when unknown
    capture_unix_s: float | None = None


Vec3 = tuple[float, float, float]


class GoalOrbit(msgspec.Struct, frozen=True):
    """A goal that moves on a horizontal ellipse (thesis VI-B.2), evaluated by the onboard process on its
    own clock every control cycle (so it moves on the vehicle's time, in a lock-step simulation too):

        phi(tau) = phase_rad + s 2 pi tau / period_s   (s = +1 anticlockwise seen from above, -1 clockwise)
        p(tau)   = (center_m[0] + a cos phi, center_m[1] + b sin phi, height_m),  (a, b) = semi_axes_m

    tau is the time since the first control cycle that flies to it (the planner's first cycle with the
    goal); until then the goal waits at p(0)."""

    center_m: tuple[float, float]
    semi_axes_m: tuple[float, float]
    height_m: float
    period_s: float
    anticlockwise: bool = True
    phase_rad: float = 0.0

    def problem(self) -> str | None:
        """None if usable; else what is wrong (the onboard process refuses the goal with it)."""
        if not self.period_s > 0:
            return f"orbit period_s {self.period_s} must be positive"
        if not all(a >= 0 for a in self.semi_axes_m):
            return f"orbit semi_axes_m {self.semi_axes_m} must not be negative"
        return None

    def position(self, tau_s: float) -> tuple[float, float, float]:
        phi = self.phase_rad + (1.0 if self.anticlockwise else -1.0) * 2.0 * math.pi * tau_s / self.period_s
        return (self.center_m[0] + self.semi_axes_m[0] * math.cos(phi),
                self.center_m[1] + self.semi_axes_m[1] * math.sin(phi), self.height_m)


class GoalRoute(msgspec.Struct, frozen=True):
    """Waypoints the onboard process flies in order, switching legs itself: leg i + 1 begins on the first
    control cycle whose estimate is within ``tolerance_m`` (Euclidean) of leg i's point, on the vehicle's own
    clock (so a lock-step simulation repeats, and a slow link does not stall the vehicle at each waypoint).
    Without ``loop`` the last point is held; with it the route starts over."""

    waypoints_m: tuple[Vec3, ...]
    tolerance_m: float = 0.2
    loop: bool = False

    def problem(self) -> str | None:
        """None if usable; else what is wrong (the onboard process refuses the goal with it)."""
        if not self.waypoints_m:
            return "route has no waypoints"
        if not all(len(w) == 3 and all(math.isfinite(c) for c in w) for w in self.waypoints_m):
            return f"route waypoints {self.waypoints_m} must be finite (x, y, z)"
        if not (math.isfinite(self.tolerance_m) and self.tolerance_m > 0):
            return f"route tolerance_m {self.tolerance_m} must be positive"
        return None


class GoalRequest(msgspec.Struct, frozen=True, tag="goal_request"):
    """Fly to ``pos_enu_m``. ``goal_id`` increases per new goal; a moving goal re-sends with the same id.

    With ``orbit`` the goal moves on that ellipse on the onboard clock (:class:`GoalOrbit`); ``pos_enu_m``
    is then its start, ``orbit.position(0)``. With ``route`` it is the route's first waypoint, and the
    onboard process goes on to the next ones itself (:class:`GoalRoute`)."""

    stamp_s: float
    goal_id: int
    pos_enu_m: Vec3
    source: str = "ground"
    schema_version: int = SCHEMA_VERSION
    orbit: GoalOrbit | None = None
    route: GoalRoute | None = None


class CommandRequest(msgspec.Struct, frozen=True, tag="command_request"):
    """An operator command: ``arm``, ``takeoff``, ``hold``, ``resume``, ``land``."""

    stamp_s: float
    command: str
    source: str = "ground"
    schema_version: int = SCHEMA_VERSION


class Reply(msgspec.Struct, frozen=True, tag="reply"):
    stamp_s: float
    accepted: bool
    reason: str = ""
    schema_version: int = SCHEMA_VERSION


class VehicleState(msgspec.Struct, frozen=True, tag="vehicle_state"):
    stamp_s: float
    flight_state: str
    autopilot_mode: str
    armed: bool
    pos_enu_m: Vec3
    vel_enu_m_s: Vec3
    payload_pos_enu_m: Vec3
    swing_rad: tuple[float, float]
    estimator_healthy: bool
    goal_enu_m: Vec3 | None = None
    goal_id: int = -1
    schema_version: int = SCHEMA_VERSION


class PlanMsg(msgspec.Struct, frozen=True, tag="plan"):
    stamp_s: float
    dt_s: float
    quad_enu_m: list[Vec3]
    payload_enu_m: list[Vec3]
    status: str
    schema_version: int = SCHEMA_VERSION


class StatusMsg(msgspec.Struct, frozen=True, tag="status"):
    stamp_s: float
    flight_state: str
    link_ok: bool
    mocap_age_s: float
    solve_ms: float
    planner_status: str
    planner_failures: int
    loop_ms: float
    deadline_misses: int
    latency_ms: float
    nearest_clearance_m: float
    wire_malformed: int = 0
    goal_id: int = -1          # the goal the onboard process holds (-1: none); published idle too, unlike state
    schema_version: int = SCHEMA_VERSION


class EventMsg(msgspec.Struct, frozen=True, tag="event"):
    stamp_s: float
    source: str
    text: str
    schema_version: int = SCHEMA_VERSION


class ObstacleInfo(msgspec.Struct, frozen=True):
    name: str
    size_m: Vec3
    kind: str = "person"   # person | static | moving


class ObstacleList(msgspec.Struct, frozen=True, tag="obstacle_list"):
    stamp_s: float
    obstacles: list[ObstacleInfo]
    schema_version: int = SCHEMA_VERSION



Message = (MocapPose | GoalRequest | CommandRequest | Reply | VehicleState | PlanMsg | StatusMsg | EventMsg
           | ObstacleList)
FLIGHT_MESSAGES: tuple[type, ...] = (GoalRequest, CommandRequest, Reply, VehicleState, PlanMsg, StatusMsg,
                                     EventMsg, ObstacleList)
COMMANDS = ("arm", "takeoff", "hold", "resume", "land")

_encoder = msgspec.msgpack.Encoder()
_decoder = msgspec.msgpack.Decoder(Message)


def encode(msg: Message) -> bytes:
    return _encoder.encode(msg)


def _floats(value: Any) -> Iterator[float]:
    if isinstance(value, float):
        yield value
    elif isinstance(value, tuple | list):
        for v in value:
            yield from _floats(v)
    elif isinstance(value, msgspec.Struct):
        for f in value.__struct_fields__:
            yield from _floats(getattr(value, f))


def _check_finite(msg: Message) -> None:
    """Every float of every message must be finite; a pose's quaternion must be unit (within 1e-2)."""
    if isinstance(msg, MocapPose) and msg.q_wxyz_body_to_enu is not None:
        q = msg.q_wxyz_body_to_enu
        n = math.sqrt(sum(c * c for c in q)) if all(math.isfinite(c) for c in q) else float("nan")
        if not (abs(n - 1.0) < 1e-2):
            raise WireError(f"quaternion of '{msg.body}' is not unit (norm {n})")
    if not all(math.isfinite(v) for v in _floats(msg)):
        who = getattr(msg, "body", "")
        raise WireError(f"non-finite value in {type(msg).__name__} {who}".rstrip())


def decode(payload: bytes, expect: type | tuple[type, ...] | None = None) -> Message:
    """Decode and validate one message; raise :class:`WireError` on anything malformed.

    ``expect`` restricts the accepted message type(s): a well-formed message of another type is an error.
    """
    try:
        msg = _decoder.decode(payload)
    except (msgspec.DecodeError, msgspec.ValidationError, TypeError, ValueError) as exc:
        raise WireError(f"malformed message: {exc}") from None
    if msg.schema_version != SCHEMA_VERSION:
        raise WireError(f"schema version {msg.schema_version}, this build speaks {SCHEMA_VERSION}")
    _check_finite(msg)
    if expect is not None and not isinstance(msg, expect):
        raise WireError(f"expected {expect}, got {type(msg).__name__}")
    return msg


def sample_handler(kind: type | tuple[type, ...], on_message: Callable[[Any], None],
                   on_malformed: Callable[[WireError], None]) -> Callable[[Any], None]:
    """A Zenoh subscriber callback: decode each sample as ``kind`` and pass it on, or report it malformed."""
    def on_sample(sample: Any) -> None:
        try:
            msg = decode(bytes(sample.payload.to_bytes()), kind)
        except WireError as exc:
            on_malformed(exc)
            return
        on_message(msg)
    return on_sample


def check_name(name: str, what: str = "name") -> str:
    if not _NAME_RE.match(name):
        raise WireError(f"{what} {name!r} must be 1-64 characters of A-Z a-z 0-9 _ -")
    return name


def mocap_key(vehicle: str, body: str = "*") -> str:
    """``mavp/<vehicle>/mocap/<body>`` (``*`` subscribes to every body)."""
    check_name(vehicle, "vehicle")
    if body != "*":
        check_name(body, "body")
    return f"{ROOT}/{vehicle}/mocap/{body}"


def sim_mocap_key(vehicle: str, body: str = "*") -> str:
    """``mavp/sim/<vehicle>/mocap/<body>``: the simulator's raw stream (a stand-in mocap system)."""
    check_name(vehicle, "vehicle")
    if body != "*":
        check_name(body, "body")
    return f"{ROOT}/sim/{vehicle}/mocap/{body}"


TOPICS = ("goal", "cmd", "state", "plan", "status", "events", "people")
ROLES = ("onboard", "ground", "bridge")


def key(vehicle: str, topic: str) -> str:
    """``mavp/<vehicle>/<topic>`` for one of :data:`TOPICS`."""
    check_name(vehicle, "vehicle")
    if topic not in TOPICS:
        raise WireError(f"unknown topic {topic!r}; topics: {', '.join(TOPICS)}")
    return f"{ROOT}/{vehicle}/{topic}"


def alive_key(vehicle: str, role: str = "*") -> str:
    """``mavp/<vehicle>/alive/<role>``: liveliness tokens that show each process appear and vanish."""
    check_name(vehicle, "vehicle")
    if role != "*" and role not in ROLES:
        raise WireError(f"unknown role {role!r}; roles: {', '.join(ROLES)}")
    return f"{ROOT}/{vehicle}/alive/{role}"


class MocapSubscriber:
    """Receives every body of one vehicle's mocap stream (``mavp/<vehicle>/mocap/*``) from Zenoh.

    Each sample is decoded with :func:`decode`; a malformed one (a :class:`WireError`, or a pose whose
    ``body`` differs from its key's last chunk) is counted in ``malformed`` and dropped. Good poses go to
    ``callback(pose)`` if given (called on Zenoh's thread: keep it short), else into ``queue`` (bounded;
    when full the pose is dropped and counted in ``overflowed``).

    ``keep_latest=n``: the samples wait in a Zenoh ring of the newest ``n`` instead, and one thread of ours
    takes out all that wait and calls ``callback`` (required then) with the newest pose of each body among
    them, in arrival order (counted: ``superseded``). A consumer that falls behind loses the older poses and
    stays current, where a callback on Zenoh's thread fell seconds behind (each sample waits for the GIL,
    held by the planner's compiled code; session 27). A consumer that keeps up loses nothing. Use it where
    being current matters more than having every pose (a real-time control loop); not in lock-step, which
    must see every one.
    Close it (or use ``with``) before closing the session::

        with MocapSubscriber(session, "bebop") as sub:
            pose = sub.get(timeout_s=1.0)
    """

    def __init__(self, session: Any, vehicle: str, callback: Callable[[MocapPose], None] | None = None,
                 maxsize: int = 4096, key_expr: str | None = None, keep_latest: int | None = None) -> None:
        self.key = mocap_key(vehicle) if key_expr is None else key_expr
        self.callback = callback
        self.queue: queue.Queue[MocapPose] = queue.Queue(maxsize)
        self.received = 0
        self.malformed = 0
        self.overflowed = 0
        self.callback_errors = 0  # keep_latest: exceptions from ``callback`` (printed, the intake goes on)
        self.superseded = 0       # keep_latest: poses skipped for a newer one of the same body in the same batch
        self.last_error: str | None = None
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._drain: threading.Thread | None = None
        if keep_latest is None:
            self._sub = session.declare_subscriber(self.key, self._on_sample)
            return
        if keep_latest < 1 or callback is None:
            raise ValueError("keep_latest needs a callback and a ring of at least 1 sample")
        import zenoh

        self._sub = session.declare_subscriber(self.key, zenoh.handlers.RingChannel(int(keep_latest)))
        self._drain = threading.Thread(target=self._drain_ring, name="mocap-intake", daemon=True)
        self._drain.start()

    def _drain_ring(self) -> None:
        """Take every sample waiting in the ring, deliver the newest of each body, and when none waits sleep a
        millisecond (a blocking ``recv`` could not be interrupted: undeclaring a subscriber that a thread
        waits on fails)."""
        sub = self._sub
        while not self._stop.is_set():
            batch = []
            while (sample := sub.try_recv()) is not None:
                batch.append(sample)
            if not batch:
                self._stop.wait(0.001)
                continue
            newest: dict[str, Any] = {}  # of each body only its newest pose: an older one is stale already
            for sample in reversed(batch):
                newest.setdefault(str(sample.key_expr), sample)
            with self._lock:
                self.superseded += len(batch) - len(newest)
            for sample in reversed(newest.values()):  # in arrival order (the vehicle last in its frame)
                self._deliver(sample)

    def _deliver(self, sample: Any) -> None:
        try:
            self._on_sample(sample)
        except Exception as exc:  # the consumer's error must not end the intake: print it (as Zenoh does
            traceback.print_exc()  # for a callback on its thread), count it and go on
            with self._lock:
                self.callback_errors += 1
                self.last_error = f"callback raised {type(exc).__name__}: {exc}"

    def _on_sample(self, sample: Any) -> None:
        try:
            pose = decode(bytes(sample.payload.to_bytes()))
            body = str(sample.key_expr).rsplit("/", 1)[-1]
            if not isinstance(pose, MocapPose) or pose.body != body:
                raise WireError(f"pose of body {getattr(pose, 'body', '?')!r} published on key {body!r}")
        except WireError as exc:
            with self._lock:
                self.malformed += 1
                self.last_error = str(exc)
            return
        with self._lock:
            self.received += 1
        if self.callback is not None:
            self.callback(pose)
            return
        try:
            self.queue.put_nowait(pose)
        except queue.Full:
            with self._lock:
                self.overflowed += 1

    def get(self, timeout_s: float | None = None) -> MocapPose | None:
        """The next queued pose, or None after ``timeout_s`` seconds without one."""
        try:
            return self.queue.get(timeout=timeout_s)
        except queue.Empty:
            return None

    def close(self) -> None:
        self._stop.set()
        if self._drain is not None:
            self._drain.join(5.0)
            self._drain = None
        if self._sub is not None:
            self._sub.undeclare()
            self._sub = None

    def __enter__(self) -> MocapSubscriber:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
