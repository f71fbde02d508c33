"""Emulated motion capture: what an OptiTrack/Vicon system would report of the simulated truth.

Bodies per frame (each a :class:`mavp.wire.MocapPose`, all sharing ``frame_seq`` and ``stamp_s``):

* ``vehicle``: the tracked airframe origin p_q - R s (s = ``vehicle.suspension_offset_body_m``, FLU) and
  its orientation q (w, x, y, z), body FLU -> ENU, R = R_x(roll) R_y(pitch) R_z(yaw) of the model's angles
  (:func:`sim_bridge.plant.body_to_enu_quaternion`: the thrust axis R e_z tilts towards +x for pitch > 0
  and towards -y for roll > 0, as F_u of eq 3).
* ``payload``: its single marker, p_l + o (p_q - p_l)/|p_q - p_l| (o = ``payload_marker_offset_m``),
  no orientation.
* every obstacle by its name (``MocapConfig.track_obstacles``): the cuboid's centre, identity orientation.

Timing (:class:`sim_bridge.fidelity.MocapConfig`): frame k is due at k / ``rate_hz`` on the mocap clock
(= simulated time). :meth:`MocapEmulator.capture`, called every physics step, captures a due frame from
the truth at the call time t and stamps it ``stamp_s = t`` (the stamp is when the truth was sampled, so a
physics step coarser than the frame period lowers the rate: the missed frame numbers are counted in
``frames_skipped``; step physics to :attr:`MocapEmulator.next_capture_s` for an exact grid). A frame is
delivered ``latency_s`` after its stamp (:meth:`MocapEmulator.due`), in order.

Errors, all seeded: white position noise N(0, sigma_p^2) per axis on every body; orientation noise
q_meas = q ⊗ exp(delta), delta ~ N(0, sigma_r^2 I) in the body frame; a frame is lost with probability
``dropout_probability`` or when its stamp lies in an ``outages_s`` window (frame numbers then jump, like
a real system's); a single body is missing from a frame with ``body_dropout_probability`` (occlusion).
Random draws happen in a fixed order per frame, so a seed reproduces a run exactly.

    MocapEmulator(config, seed); emulator.capture(t_s, plant, world); emulator.due(t_s) -> list[frame]
    MocapPublisher(session, vehicle_name).publish(frame)   # one put per body at mocap_key(vehicle, body)
"""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Callable
from typing import Any, Protocol

import msgspec
import numpy as np

from mavp.frames import quat_multiply
from mavp.wire import MocapPose, check_name, encode, mocap_key
from onboard.model import VehicleParams
from sim_bridge.fidelity import MocapConfig
from sim_bridge.plant import quat_from_rotvec, quat_rotate
from sim_bridge.world import ObstacleTruth

Frame = list[MocapPose]
_EPS = 1e-9


class _PlantLike(Protocol):
    vehicle: VehicleParams

    @property
    def pos_enu_m(self) -> np.ndarray: ...
    @property
    def payload_pos_enu_m(self) -> np.ndarray: ...
    @property
    def q_wxyz_body_to_enu(self) -> np.ndarray: ...


class _WorldLike(Protocol):
    @property
    def obstacles(self) -> list[ObstacleTruth]: ...


class MocapEmulator:
    """Samples the truth into mocap frames and holds them back by the latency."""

    def __init__(self, config: MocapConfig | None = None, seed: int = 0) -> None:
        self.config = config or MocapConfig()
        self._rng = np.random.default_rng(seed)
        self._next_k = 0
        self._pending: deque[tuple[float, Frame]] = deque()
        self.frames_captured = 0      # delivered or pending (not dropped)
        self.frames_dropped = 0       # lost to dropout or outage
        self.frames_skipped = 0       # due frames never captured (physics step longer than the period)
        self.bodies_dropped = 0
        self.nan_frames = 0
        self._nan_pending = sorted(self.config.nan_frames_s)
        self._last_delivery_s = -math.inf

    @property
    def next_capture_s(self) -> float:
        """Mocap-clock time at which the next frame falls due."""
        return self._next_k / self.config.rate_hz

    def _in_outage(self, t_s: float) -> bool:
        return any(a <= t_s < b for a, b in self.config.outages_s)

    def capture(self, t_s: float, plant: _PlantLike, world: _WorldLike | None = None) -> None:
        """Capture a frame from the truth at ``t_s`` if one is due (call this every physics step)."""
        cfg = self.config
        k = math.floor(t_s * cfg.rate_hz + _EPS)
        if k < self._next_k:
            return
        self.frames_skipped += k - self._next_k
        self._next_k = k + 1
        lost = self._rng.random() < cfg.dropout_probability
        frame = self._frame(t_s, k, plant, world)  # draws noise even when lost: fixed rng order
        if lost or self._in_outage(t_s) or not frame:
            self.frames_dropped += 1     # (a frame in which every body is occluded is lost too)
            return
        if self._nan_pending and t_s + _EPS >= self._nan_pending[0]:
            self._nan_pending.pop(0)
            self.nan_frames += 1
            frame = [msgspec.structs.replace(p, pos_enu_m=(math.nan, p.pos_enu_m[1], p.pos_enu_m[2]))
                     if p.body == "vehicle" else p for p in frame]
        self.frames_captured += 1
        extra = sum(x for a, b, x in cfg.latency_spikes_s if a <= t_s < b)
        # a mocap system delivers in order: a frame never overtakes one delayed by a spike
        delivery = max(t_s + cfg.latency_s + extra, self._last_delivery_s)
        self._last_delivery_s = delivery
        self._pending.append((delivery, frame))

    def due(self, t_s: float) -> list[Frame]:
        """Frames whose delivery time (stamp + latency) has come by ``t_s``, oldest first."""
        out: list[Frame] = []
        while self._pending and self._pending[0][0] <= t_s + _EPS:
            out.append(self._pending.popleft()[1])
        return out

    def _noisy_pos(self, p: np.ndarray) -> tuple[float, float, float]:
        n = self._rng.normal(0.0, 1.0, 3) * self.config.position_noise_std_m
        x, y, z = (np.asarray(p, float) + n).tolist()
        return (x, y, z)

    def _frame(self, t_s: float, k: int, plant: _PlantLike, world: _WorldLike | None) -> Frame:
        cfg = self.config
        veh = plant.vehicle
        p_q = np.asarray(plant.pos_enu_m, float)
        p_l = np.asarray(plant.payload_pos_enu_m, float)
        q = np.asarray(plant.q_wxyz_body_to_enu, float)
        origin = p_q - quat_rotate(q, np.asarray(veh.suspension_offset_body_m, float))
        q_meas = quat_multiply(q, quat_from_rotvec(self._rng.normal(0.0, 1.0, 3)
                                                   * cfg.orientation_noise_std_rad))
        qw, qx, qy, qz = (q_meas / np.linalg.norm(q_meas)).tolist()
        cable = p_q - p_l
        n_c = float(np.linalg.norm(cable))
        marker = p_l + veh.payload_marker_offset_m * cable / n_c if n_c > 1e-9 else p_l
        bodies: list[tuple[str, tuple[float, float, float], tuple[float, float, float, float] | None]] = [
            ("vehicle", self._noisy_pos(origin), (qw, qx, qy, qz)),
            ("payload", self._noisy_pos(marker), None),
        ]
        if world is not None and cfg.track_obstacles:
            for o in world.obstacles:
                bodies.append((o.name, self._noisy_pos(o.center_enu_m), (1.0, 0.0, 0.0, 0.0)))
        keep = self._rng.random(len(bodies)) >= cfg.body_dropout_probability
        for i, (name, _, _) in enumerate(bodies):
            if any(n == name and a <= t_s < b for n, a, b in cfg.body_outages):
                keep[i] = False
        self.bodies_dropped += int(np.sum(~keep))
        return [MocapPose(body=name, stamp_s=float(t_s), frame_seq=int(k), pos_enu_m=pos,
                          q_wxyz_body_to_enu=quat)
                for (name, pos, quat), ok in zip(bodies, keep, strict=True) if ok]


class MocapPublisher:
    """Puts every pose of a frame on ``mavp/<vehicle>/mocap/<body>`` (msgpack, :func:`mavp.wire.encode`).

    One declared publisher per body, congestion control BLOCK (LIBRARY-NOTES: DROP lost messages in
    stalled runs), express (no batching: mocap is latency-critical). The vehicle's pose goes out **last**
    in its frame: a subscriber that has the vehicle pose of frame k has every other body of frame k too
    (Zenoh keeps one session's order), which is what the lock-step handshake waits for.
    """

    def __init__(self, session: Any, vehicle_name: str, key_fn: Callable[[str, str], str] = mocap_key,
                 stamp_unix: bool = True) -> None:
        """``key_fn(vehicle, body)`` gives each pose's key (``mavp.wire.sim_mocap_key`` for the simulator's
        raw stream); ``stamp_unix`` fills ``capture_unix_s`` with the wall-clock time of publication."""
        import zenoh

        self.key_fn = key_fn
        self.stamp_unix = stamp_unix
        self.session = session
        self.vehicle_name = check_name(vehicle_name, "vehicle")
        self._zenoh = zenoh
        self._publishers: dict[str, Any] = {}
        self.published = 0

    def _publisher(self, body: str) -> Any:
        pub = self._publishers.get(body)
        if pub is None:
            pub = self.session.declare_publisher(
                self.key_fn(self.vehicle_name, body),
                congestion_control=self._zenoh.CongestionControl.BLOCK, express=True)
            self._publishers[body] = pub
        return pub

    def publish(self, frame: Frame) -> None:
        now = time.time()
        for pose in sorted(frame, key=lambda p: p.body == "vehicle"):  # stable: the others keep their order
            if self.stamp_unix and pose.capture_unix_s is None:
                pose = msgspec.structs.replace(pose, capture_unix_s=now)
            self._publisher(pose.body).put(encode(pose))
            self.published += 1

    def close(self) -> None:
        for pub in self._publishers.values():
            pub.undeclare()
        self._publishers.clear()

    def __enter__(self) -> MocapPublisher:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
