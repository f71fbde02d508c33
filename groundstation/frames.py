"""From what a mocap system reports to what goes on the wire: frame transform and body names.

A mocap system reports each rigid body in its own world frame M (Y-up for OptiTrack Motive by default,
Z-up for Vicon and Qualisys) with a quaternion q_MB (body B -> M). With R = R_enu_M (a proper rotation,
quaternion q_R), scale s (mocap unit -> m) and offset t (ENU, m)::

    p_enu = R (s p_M) + t
    q_wxyz_body_to_enu = q_R ⊗ q_MB ⊗ q_R*    (body_axes "world": B's axes were defined parallel to M's)
    q_wxyz_body_to_enu = q_R ⊗ q_MB           (body_axes "flu":  B's axes already are forward-left-up)

Presets (rows of R_enu_M): ``identity``; ``y_up`` = [[1,0,0],[0,0,-1],[0,1,0]] (ENU = (x, -z, y): a +90°
turn about x, so mocap +Y (up) becomes ENU +z and mocap +Z becomes ENU -y); ``ned`` = [[0,1,0],[1,0,0],
[0,0,-1]] (as :data:`mavp.frames.R_NED_ENU`, its own inverse).

:class:`BodyMapper` then names the bodies: the configured vehicle body becomes ``vehicle``, the payload
body ``payload`` (orientation dropped unless ``payload_orientation``: a single marker has none), others
keep their name or ``rename``'s; ``ignore``d bodies are dropped. Every pose is validated as the receiver
will validate it (:func:`mavp.wire.decode`); an invalid one (NaN of an occluded body, a bad name) is
counted in ``dropped_invalid`` and not published.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from groundstation.config import BodyMap, FrameTransformConfig
from mavp.frames import quat_multiply
from mavp.wire import MocapPose, WireError, check_name, decode, encode

PRESETS: dict[str, np.ndarray] = {
    "identity": np.eye(3),
    "y_up": np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]),
    "ned": np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]]),
}


class FrameError(ValueError):
    """The configured frame transform is not a proper rotation."""


@dataclass(frozen=True)
class RawBody:
    """One body of one mocap frame as the mocap system reports it (its frame M, its names)."""

    name: str
    stamp_s: float
    frame_seq: int
    pos_m: tuple[float, float, float]
    q_wxyz: tuple[float, float, float, float] | None = None
    capture_unix_s: float | None = None   # wall-clock receipt from the mocap system (end-to-end latency)


class FrameTransform:
    """Applies one :class:`FrameTransformConfig` (see the module docstring for the math)."""

    def __init__(self, config: FrameTransformConfig | None = None) -> None:
        cfg = config or FrameTransformConfig()
        r = np.asarray(cfg.matrix, float) if cfg.matrix is not None else PRESETS[cfg.rotation]
        if not (np.allclose(r @ r.T, np.eye(3), atol=1e-6) and abs(np.linalg.det(r) - 1.0) < 1e-6):
            raise FrameError(f"frame matrix {r.tolist()} is not a proper rotation (R R^T = I, det R = 1)")
        self.r_enu_mocap = r
        x, y, z, w = Rotation.from_matrix(r).as_quat()
        self.q_r = np.array([w, x, y, z])
        self.q_r_conj = self.q_r * np.array([1.0, -1.0, -1.0, -1.0])
        self.translation_m = np.asarray(cfg.translation_m, float)
        self.scale = float(cfg.scale)
        self.body_axes = cfg.body_axes

    def position(self, p_m: tuple[float, float, float]) -> tuple[float, float, float]:
        x, y, z = (self.r_enu_mocap @ (self.scale * np.asarray(p_m, float)) + self.translation_m).tolist()
        return (x, y, z)

    def orientation(self, q_wxyz: tuple[float, float, float, float]) -> tuple[float, float, float, float]:
        q = quat_multiply(self.q_r, np.asarray(q_wxyz, float))
        if self.body_axes == "world":
            q = quat_multiply(q, self.q_r_conj)
        n = float(np.linalg.norm(q))
        if n > 0 and math.isfinite(n):
            q = q / n   # float32 rotations of the mocap SDKs are unit to ~1e-7 only
        w, x, y, z = q.tolist()
        return (w, x, y, z)


class BodyMapper:
    """RawBody (mocap frame and names) -> MocapPose (ENU, wire names), or None when dropped."""

    def __init__(self, bodies: BodyMap | None = None, transform: FrameTransform | None = None) -> None:
        self.bodies = bodies or BodyMap()
        self.transform = transform or FrameTransform()
        self.dropped_invalid = 0
        self.dropped_ignored = 0
        self.last_error: str | None = None

    def wire_name(self, mocap_name: str) -> str | None:
        b = self.bodies
        if mocap_name in b.ignore:
            return None
        if mocap_name == b.vehicle:
            return "vehicle"
        if mocap_name == b.payload:
            return "payload"
        if mocap_name in b.rename:
            return b.rename[mocap_name]
        if mocap_name in ("vehicle", "payload"):
            return None   # a body that merely shares the reserved name is not ours
        return mocap_name

    def map(self, raw: RawBody) -> MocapPose | None:
        name = self.wire_name(raw.name)
        if name is None:
            self.dropped_ignored += 1
            return None
        q = None
        if raw.q_wxyz is not None and (name != "payload" or self.bodies.payload_orientation):
            q = self.transform.orientation(raw.q_wxyz)
        try:
            pose = MocapPose(body=name, stamp_s=float(raw.stamp_s), frame_seq=int(raw.frame_seq),
                             pos_enu_m=self.transform.position(raw.pos_m), q_wxyz_body_to_enu=q,
                             capture_unix_s=raw.capture_unix_s)
            decode(encode(pose), MocapPose)   # exactly the receiver's validation (names, finite, unit q)
            check_name(name, "body")
        except (WireError, TypeError, ValueError) as exc:
            self.dropped_invalid += 1
            self.last_error = f"{raw.name}: {exc}"
            return None
        return pose

    def map_all(self, raws: list[RawBody]) -> list[MocapPose]:
        out = []
        for raw in raws:
            pose = self.map(raw)
            if pose is not None:
                out.append(pose)
        return out
