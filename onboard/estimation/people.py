"""People and obstacles: one constant-velocity KF per tracked mocap body (by name).

State [p, v] (ENU m, m/s). Model: white-noise acceleration with spectral density q (``accel_psd_m2_s3``),
discretised exactly for a step dt:

    F = [[I, dt I], [0, I]],   Q = q [[dt^3/3 I, dt^2/2 I], [dt^2/2 I, dt I]],   z = p + N(0, s^2 I).

A track is created on a body's first finite frame (velocity 0, variance ``init_vel_std_m_s^2``), coasts
(predicted only, covariance growing) after ``coast_after_s`` without a frame, and is deleted after
``delete_after_s``. Frames that are non-finite, older than or equal to the track's last, or outside the
chi-square gate are counted and dropped. The planner reads ``tracks(t)``: each track predicted to t.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from filterpy.kalman import KalmanFilter
from scipy.stats import chi2

from mavp.wire import MocapPose
from onboard.estimation.config import TrackerConfig


@dataclass(frozen=True, slots=True)
class TrackEstimate:
    name: str
    t_s: float
    center_enu_m: np.ndarray
    vel_enu_m_s: np.ndarray
    cov: np.ndarray          # 6x6 covariance of [center, velocity]
    age_s: float             # since the last accepted frame
    coasting: bool


@dataclass(frozen=True, slots=True)
class TrackerCounters:
    created: int = 0
    deleted: int = 0
    rejected_nan: int = 0
    rejected_out_of_order: int = 0
    rejected_outliers: int = 0


def cv_matrices(dt: float, accel_psd: float) -> tuple[np.ndarray, np.ndarray]:
    """(F, Q) of the constant-velocity model over dt (white-noise acceleration, exact)."""
    eye = np.eye(3)
    F = np.block([[eye, dt * eye], [np.zeros((3, 3)), eye]])
    Q = accel_psd * np.block([[dt**3 / 3 * eye, dt**2 / 2 * eye], [dt**2 / 2 * eye, dt * eye]])
    return F, Q


class _Track:
    def __init__(self, name: str, t: float, p: np.ndarray, cfg: TrackerConfig) -> None:
        self.name, self.t, self.t_seen = name, t, t
        self.kf = KalmanFilter(dim_x=6, dim_z=3)
        self.kf.x = np.concatenate([p, np.zeros(3)]).reshape(-1, 1)
        self.kf.P = np.diag([cfg.pos_std_m**2] * 3 + [cfg.init_vel_std_m_s**2] * 3)
        self.kf.H = np.hstack([np.eye(3), np.zeros((3, 3))])
        self.kf.R = np.eye(3) * cfg.pos_std_m**2

    def predicted(self, t: float, q: float) -> tuple[np.ndarray, np.ndarray]:
        F, Q = cv_matrices(max(0.0, t - self.t), q)
        return F @ self.kf.x, F @ self.kf.P @ F.T + Q


class PeopleTracker:
    """A constant-velocity KF per tracked body name (people, moving obstacles)."""

    def __init__(self, config: TrackerConfig | None = None) -> None:
        self.config = config or TrackerConfig()
        self._tracks: dict[str, _Track] = {}
        self._gate = float(chi2.ppf(self.config.gate_probability, 3))
        self._counts = {f: 0 for f in TrackerCounters.__dataclass_fields__}

    @property
    def counters(self) -> TrackerCounters:
        return TrackerCounters(**self._counts)

    def update(self, pose: MocapPose) -> bool:
        """Fuse one body's frame; returns True if used (False for ignored or rejected frames)."""
        if pose.body in self.config.ignore_bodies:
            return False
        t = float(pose.stamp_s)
        p = np.asarray(pose.pos_enu_m, float) + np.asarray(self.config.center_offset_enu_m)
        if not (math.isfinite(t) and np.all(np.isfinite(p))):
            self._counts["rejected_nan"] += 1
            return False
        self._expire(t)
        tr = self._tracks.get(pose.body)
        if tr is None:
            self._tracks[pose.body] = _Track(pose.body, t, p, self.config)
            self._counts["created"] += 1
            return True
        if t <= tr.t:
            self._counts["rejected_out_of_order"] += 1
            return False
        F, Q = cv_matrices(t - tr.t, self.config.accel_psd_m2_s3)
        tr.kf.predict(F=F, Q=Q)
        tr.t = t
        y = p - (tr.kf.H @ tr.kf.x).ravel()
        S = tr.kf.H @ tr.kf.P @ tr.kf.H.T + tr.kf.R
        if float(y @ np.linalg.solve(S, y)) > self._gate and t - tr.t_seen < self.config.coast_after_s:
            self._counts["rejected_outliers"] += 1
            return False
        tr.kf.update(p.reshape(-1, 1))
        tr.t_seen = t
        return True

    def _expire(self, t: float) -> None:
        for name in [n for n, tr in self._tracks.items() if t - tr.t_seen > self.config.delete_after_s]:
            del self._tracks[name]
            self._counts["deleted"] += 1

    def tracks(self, t_s: float) -> list[TrackEstimate]:
        """All live tracks predicted to ``t_s`` (nothing committed); stale ones are deleted first."""
        self._expire(t_s)
        out = []
        for tr in self._tracks.values():
            x, P = tr.predicted(t_s, self.config.accel_psd_m2_s3)
            age = max(0.0, t_s - tr.t_seen)
            out.append(TrackEstimate(name=tr.name, t_s=float(t_s), center_enu_m=x[0:3].ravel().copy(),
                                     vel_enu_m_s=x[3:6].ravel().copy(), cov=P, age_s=age,
                                     coasting=age > self.config.coast_after_s))
        return out
