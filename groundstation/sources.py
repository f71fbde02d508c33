"""Mocap sources behind one interface, :class:`MocapSource`.

Every source yields :class:`groundstation.frames.RawBody` (its own frame and body names; the ground
station maps them, :mod:`groundstation.frames`) and says whether it is healthy: a source is healthy while
its last frame is younger than ``frame_timeout_s``. Implementations:

* :class:`MotionCaptureSource`: a real system through ``motioncapture`` (vicon, optitrack, qualisys, vrpn,
  mock), run in a child process (:mod:`groundstation.mocap_worker`) with a watchdog, because a connect to
  an absent Vicon/OptiTrack server blocks holding the GIL. A connect that has not finished after
  ``connect_timeout_s`` is reported ("no answer ...", unhealthy) while the child keeps trying; a child that
  fails (Qualisys raises at once) is reported and restarted after ``reconnect_s``.
* :class:`SimSource`: the simulator's raw stream ``mavp/sim/<v>/mocap/*`` (already ENU).
* :class:`ReplaySource`: the ``/mocap/<body>`` records of an MCAP log (:mod:`mavp.mocaplog`),
  released at ``(stamp_s - stamp_s[0]) / speed`` after start; with ``loop`` the stamps of each further
  pass are shifted by the log's length so that they keep increasing.
"""

from __future__ import annotations

import collections
import json
import queue
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

from groundstation.config import GroundConfig, MocapSourceConfig
from groundstation.frames import RawBody
from mavp.mocaplog import read_mocap
from mavp.wire import MocapPose, MocapSubscriber, sim_mocap_key

Clock = Callable[[], float]


@runtime_checkable
class MocapSource(Protocol):
    """One mocap system. ``poll`` waits up to ``timeout_s`` for poses and returns all that are ready."""

    kind: str

    def start(self) -> None: ...
    def stop(self) -> None: ...
    def poll(self, timeout_s: float = 0.0) -> list[RawBody]: ...
    @property
    def healthy(self) -> bool: ...
    @property
    def last_frame_age_s(self) -> float: ...   # inf before the first frame
    @property
    def status(self) -> str: ...               # one line for people
    @property
    def malformed(self) -> int: ...            # received but unusable messages


class _QueueSource:
    """Shared part of the push sources: a queue filled from another thread, age since the last frame."""

    kind = "?"

    def __init__(self, frame_timeout_s: float, clock: Clock = time.monotonic) -> None:
        self.frame_timeout_s = frame_timeout_s
        self._clock = clock
        self._queue: queue.Queue[RawBody] = queue.Queue(100_000)
        self._last_rx: float | None = None
        self._malformed = 0
        self.frames = 0

    def _push(self, bodies: list[RawBody]) -> None:
        self._last_rx = self._clock()
        self.frames += 1
        for b in bodies:
            try:
                self._queue.put_nowait(b)
            except queue.Full:   # nobody polls: keep the newest
                self._queue.get_nowait()
                self._queue.put_nowait(b)

    def poll(self, timeout_s: float = 0.0) -> list[RawBody]:
        out: list[RawBody] = []
        try:
            out.append(self._queue.get(timeout=timeout_s) if timeout_s > 0 else self._queue.get_nowait())
        except queue.Empty:
            return out
        while True:
            try:
                out.append(self._queue.get_nowait())
            except queue.Empty:
                return out

    @property
    def last_frame_age_s(self) -> float:
        return float("inf") if self._last_rx is None else self._clock() - self._last_rx

    @property
    def malformed(self) -> int:
        return self._malformed


class SimSource(_QueueSource):
    """The simulator's raw mocap (``sim_mocap_key(vehicle, "*")``), received with :class:`MocapSubscriber`."""

    kind = "sim"

    def __init__(self, session: Any, vehicle: str, frame_timeout_s: float = 0.5,
                 clock: Clock = time.monotonic) -> None:
        super().__init__(frame_timeout_s, clock)
        self.session = session
        self.vehicle = vehicle
        self._sub: MocapSubscriber | None = None
        self._last_seq: int | None = None
        self._frame: list[RawBody] = []

    def start(self) -> None:
        if self._sub is None:
            self._sub = MocapSubscriber(self.session, self.vehicle, callback=self._on_pose,
                                        key_expr=sim_mocap_key(self.vehicle))

    def _on_pose(self, pose: MocapPose) -> None:
        if pose.frame_seq != self._last_seq:
            self._last_seq = pose.frame_seq
            self.frames += 1
        self._last_rx = self._clock()
        self._queue.put(RawBody(pose.body, pose.stamp_s, pose.frame_seq, pose.pos_enu_m, pose.q_wxyz_body_to_enu,
                                pose.capture_unix_s))

    def stop(self) -> None:
        if self._sub is not None:
            self._sub.close()
            self._sub = None

    @property
    def malformed(self) -> int:
        return 0 if self._sub is None else self._sub.malformed

    @property
    def healthy(self) -> bool:
        return self.last_frame_age_s < self.frame_timeout_s

    @property
    def status(self) -> str:
        if self._last_rx is None:
            return f"waiting for {sim_mocap_key(self.vehicle)}"
        state = "ok" if self.healthy else "stale"
        return f"sim stream {state}, last frame {self.last_frame_age_s:.2f} s ago"


class MotionCaptureSource(_QueueSource):
    """A ``motioncapture`` client in a child process, watched (see the module docstring)."""

    def __init__(self, kind: str, hostname: str = "127.0.0.1", options: dict[str, str] | None = None,
                 connect_timeout_s: float = 3.0, frame_timeout_s: float = 0.5, reconnect_s: float = 2.0,
                 clock: Clock = time.monotonic) -> None:
        super().__init__(frame_timeout_s, clock)
        self.kind = kind
        self.hostname = hostname
        self.options = dict(options or {})
        self.connect_timeout_s = connect_timeout_s
        self.reconnect_s = reconnect_s
        self.state = "stopped"            # stopped | connecting | connected | error
        self.error: str | None = None
        self.connects = 0                 # child processes started
        self._since = clock()
        self._proc: subprocess.Popen[str] | None = None
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._stderr_tail: collections.deque[str] = collections.deque(maxlen=20)
        self._lock = threading.Lock()

    # --- lifecycle -----------------------------------------------------------------------------
    def start(self) -> None:
        if self._thread is not None:
            return
        self._stop.clear()
        self._thread = threading.Thread(target=self._supervise, name=f"mocap-{self.kind}", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        self._kill_child()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
            self._thread = None
        self.state = "stopped"

    @property
    def child_alive(self) -> bool:
        proc = self._proc
        return proc is not None and proc.poll() is None

    def _kill_child(self) -> None:
        with self._lock:
            proc = self._proc
        if proc is None or proc.poll() is not None:
            return
        proc.terminate()
        try:
            proc.wait(timeout=2.0)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=2.0)

    # --- the supervisor thread -----------------------------------------------------------------
    def _spawn(self) -> subprocess.Popen[str]:
        arg = json.dumps({"kind": self.kind, "hostname": self.hostname, "options": self.options})
        return subprocess.Popen([sys.executable, "-m", "groundstation.mocap_worker", arg],
                                stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                text=True, bufsize=1)

    def _supervise(self) -> None:
        while not self._stop.is_set():
            self.state, self._since = "connecting", self._clock()
            proc = self._spawn()
            with self._lock:
                self._proc = proc
            self.connects += 1
            err = threading.Thread(target=self._read_stderr, args=(proc,), daemon=True)
            err.start()
            self._read_stdout(proc)
            proc.wait()
            err.join(timeout=1.0)
            if self._stop.is_set():
                break
            if self.state != "error":
                tail = " | ".join(list(self._stderr_tail)[-3:])
                self.error = f"worker exited with status {proc.returncode}" + (f": {tail}" if tail else "")
                self.state = "error"
            self._since = self._clock()
            self._stop.wait(self.reconnect_s)

    def _read_stderr(self, proc: subprocess.Popen[str]) -> None:
        if proc.stderr is None:
            return
        for line in proc.stderr:
            if line.strip():
                self._stderr_tail.append(line.strip())

    def _read_stdout(self, proc: subprocess.Popen[str]) -> None:
        if proc.stdout is None:
            return
        for line in proc.stdout:
            try:
                msg = json.loads(line)
                kind = msg["t"]
            except (ValueError, KeyError, TypeError):
                self._malformed += 1
                continue
            if kind == "frame":
                try:
                    stamp, seq = float(msg["stamp_s"]), int(msg["seq"])
                    bodies = [RawBody(str(n), stamp, seq, (float(p[0]), float(p[1]), float(p[2])),
                                      None if q is None else (float(q[0]), float(q[1]), float(q[2]), float(q[3])),
                                      stamp)  # stamped on receipt from the mocap system (wall clock)
                              for n, p, q in msg["bodies"]]
                except (ValueError, KeyError, TypeError, IndexError):
                    self._malformed += 1
                    continue
                if self.state != "connected":
                    self.state = "connected"
                self._push(bodies)
            elif kind == "connected":
                self.state, self._since, self.error = "connected", self._clock(), None
            elif kind == "error":
                self.state, self.error = "error", str(msg.get("text", "?"))

    # --- health ----------------------------------------------------------------------------------
    @property
    def healthy(self) -> bool:
        return self.state == "connected" and self.last_frame_age_s < self.frame_timeout_s

    @property
    def connect_overdue(self) -> bool:
        """The watchdog: connecting for longer than ``connect_timeout_s``."""
        return self.state == "connecting" and self._clock() - self._since > self.connect_timeout_s

    @property
    def status(self) -> str:
        where = f"{self.kind} at {self.hostname}"
        waited = self._clock() - self._since
        if self.state == "connecting":
            if waited > self.connect_timeout_s:
                return f"no answer from {where} after {waited:.1f} s (watchdog {self.connect_timeout_s:g} s; " \
                       "still trying)"
            return f"connecting to {where} ({waited:.1f} s)"
        if self.state == "error":
            return f"{where} failed: {self.error}; retrying every {self.reconnect_s:g} s"
        if self.state == "connected":
            if self._last_rx is None:
                return f"connected to {where}, no frame yet"
            return f"{where} {'ok' if self.healthy else 'stale'}, last frame {self.last_frame_age_s:.2f} s ago"
        return f"{where} stopped"


class _Scheduled:
    __slots__ = ("body", "release_s")

    def __init__(self, body: RawBody, release_s: float) -> None:
        self.body = body
        self.release_s = release_s


class ReplaySource:
    """Replays the mocap of a flight log with its timing (``clock``/``sleep`` injectable for tests)."""

    kind = "replay"

    def __init__(self, path: str | Path, speed: float = 1.0, loop: bool = False, frame_timeout_s: float = 0.5,
                 clock: Clock = time.monotonic, sleep: Callable[[float], None] = time.sleep) -> None:
        self.path = Path(path)
        self.speed = float(speed)
        self.loop = loop
        self.frame_timeout_s = frame_timeout_s
        self._clock, self._sleep = clock, sleep
        self._t0: float | None = None
        self._it: Iterator[tuple[int, MocapPose | None]] | None = None
        self._next: _Scheduled | None = None
        self._stamp0: float | None = None
        self._offset_s = 0.0          # added to stamps on each further pass (loop)
        self._first_stamp_pass: float | None = None
        self._last_stamp_pass: float | None = None
        self._last_gap_s = 0.0
        self._last_release_s = 0.0
        self._last_rx: float | None = None
        self._malformed = 0
        self.released = 0
        self.passes = 0
        self.finished = False

    def start(self) -> None:
        if self._t0 is not None:
            return
        if not self.path.exists():
            raise FileNotFoundError(f"replay log {self.path} does not exist")
        self._t0 = self._clock()
        self._open_pass()
        self._advance()

    def stop(self) -> None:
        self._it = None
        self._next = None
        self.finished = True

    def _open_pass(self) -> None:
        self._it = read_mocap(self.path)
        self.passes += 1
        self._first_stamp_pass = self._last_stamp_pass = None

    def _advance(self) -> None:
        """Load the next pose into ``_next`` (None at the end)."""
        self._next = None
        while self._it is not None:
            item = next(self._it, None)
            if item is None:
                if not self.loop or self._last_stamp_pass is None or self._first_stamp_pass is None:
                    self._it = None
                    self.finished = True
                    return
                self._offset_s += self._last_stamp_pass - self._first_stamp_pass + max(self._last_gap_s, 1e-3)
                self._open_pass()
                continue
            pose = item[1]
            if pose is None:
                self._malformed += 1
                continue
            if self._first_stamp_pass is None:
                self._first_stamp_pass = pose.stamp_s
            if self._last_stamp_pass is not None and pose.stamp_s > self._last_stamp_pass:
                self._last_gap_s = pose.stamp_s - self._last_stamp_pass
            self._last_stamp_pass = pose.stamp_s if self._last_stamp_pass is None \
                else max(self._last_stamp_pass, pose.stamp_s)
            stamp = pose.stamp_s + self._offset_s
            if self._stamp0 is None:
                self._stamp0 = stamp
            release = max((stamp - self._stamp0) / self.speed, self._last_release_s)
            self._last_release_s = release
            self._next = _Scheduled(RawBody(pose.body, stamp, pose.frame_seq, pose.pos_enu_m,
                                            pose.q_wxyz_body_to_enu), release)
            return

    def poll(self, timeout_s: float = 0.0) -> list[RawBody]:
        if self._t0 is None:
            return []
        deadline = self._clock() + timeout_s
        out: list[RawBody] = []
        while True:
            now = self._clock()
            while self._next is not None and self._t0 + self._next.release_s <= now + 1e-9:
                out.append(self._next.body)
                self._advance()
            if out:
                self.released += len(out)
                self._last_rx = self._clock()
                return out
            if self._next is None:
                return out
            wait = min(deadline, self._t0 + self._next.release_s) - self._clock()
            if wait <= 0:
                return out
            self._sleep(wait)

    @property
    def healthy(self) -> bool:
        return not self.finished and self.last_frame_age_s < self.frame_timeout_s

    @property
    def last_frame_age_s(self) -> float:
        return float("inf") if self._last_rx is None else self._clock() - self._last_rx

    @property
    def malformed(self) -> int:
        return self._malformed

    @property
    def status(self) -> str:
        if self.finished:
            return f"replay of {self.path.name} finished ({self.released} poses)"
        return f"replaying {self.path.name} at x{self.speed:g}, pass {self.passes}, {self.released} poses"


def make_source(config: GroundConfig | MocapSourceConfig, session: Any = None, vehicle: str = "mavp1") -> MocapSource:
    """The source a config asks for (``session``: needed by ``sim``)."""
    if isinstance(config, GroundConfig):
        vehicle, config = config.vehicle, config.mocap
    if config.kind == "sim":
        if session is None:
            raise ValueError("the sim mocap source needs a zenoh session")
        return SimSource(session, vehicle, config.frame_timeout_s)
    if config.kind == "replay":
        if config.log_path is None:
            raise ValueError("mocap kind 'replay' needs log_path")
        return ReplaySource(config.log_path, config.speed, config.loop, config.frame_timeout_s)
    return MotionCaptureSource(config.kind, config.hostname, dict(config.options), config.connect_timeout_s,
                               config.frame_timeout_s, config.reconnect_s)
