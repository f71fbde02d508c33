"""Constant-velocity tracks of people: velocity convergence, coasting, deletion, rejection."""

from __future__ import annotations

import numpy as np

from mavp.wire import MocapPose
from onboard.estimation.config import TrackerConfig
from onboard.estimation.people import PeopleTracker, cv_matrices


def _walk(tracker: PeopleTracker, name: str, v: np.ndarray, t0: float, t1: float, rng: np.random.Generator,
          rate_hz: float = 120.0, p0: np.ndarray | None = None) -> None:
    p0 = np.array([-2.0, 0.5, 1.7]) if p0 is None else p0
    for k, t in enumerate(np.arange(t0, t1, 1.0 / rate_hz)):
        p = p0 + v * t + rng.normal(0, 3e-3, 3)
        tracker.update(MocapPose(name, float(t), k, (float(p[0]), float(p[1]), float(p[2]))))


def test_a_walking_persons_track_velocity_converges_to_the_walking_velocity() -> None:
    rng = np.random.default_rng(0)
    tr = PeopleTracker()
    v = np.array([0.8, -0.4, 0.0])
    _walk(tr, "alice", v, 0.0, 3.0, rng)
    vels, stds = [], []
    for k, t in enumerate(np.arange(3.0, 4.0, 1.0 / 120)):
        p = np.array([-2.0, 0.5, 1.7]) + v * t + rng.normal(0, 3e-3, 3)
        tr.update(MocapPose("alice", float(t), 1000 + k, (float(p[0]), float(p[1]), float(p[2]))))
        (track,) = tr.tracks(float(t))
        vels.append(track.vel_enu_m_s)
        stds.append(np.sqrt(np.diag(track.cov)[3:]))
    assert track.name == "alice" and not track.coasting
    err = np.array(vels) - v
    np.testing.assert_allclose(np.mean(vels, axis=0), v, atol=0.03)
    assert np.all(np.abs(err) < 4 * np.array(stds))  # inside the filter's own 4-sigma band
    assert np.all(np.array(stds) < 0.1)


def test_a_lost_person_coasts_along_their_velocity_with_growing_covariance_and_is_then_deleted() -> None:
    rng = np.random.default_rng(1)
    cfg = TrackerConfig(delete_after_s=1.0, coast_after_s=0.1)
    tr = PeopleTracker(cfg)
    v = np.array([0.5, 0.0, 0.0])
    _walk(tr, "bob", v, 0.0, 2.0, rng)
    a, b = tr.tracks(2.3)[0], tr.tracks(2.8)[0]
    assert a.coasting and b.coasting
    np.testing.assert_allclose(b.center_enu_m - a.center_enu_m, 0.5 * a.vel_enu_m_s, atol=1e-12)
    np.testing.assert_allclose(a.vel_enu_m_s, v, atol=0.15)
    assert np.trace(b.cov) > np.trace(a.cov)
    assert tr.tracks(3.2) == [] and tr.counters.deleted == 1


def test_vehicle_and_payload_bodies_and_bad_frames_do_not_make_tracks() -> None:
    tr = PeopleTracker()
    tr.update(MocapPose("vehicle", 0.0, 0, (0.0, 0.0, 1.0), (1.0, 0.0, 0.0, 0.0)))
    tr.update(MocapPose("payload", 0.0, 0, (0.0, 0.0, 0.3)))
    assert not tr.update(MocapPose("carol", 0.0, 0, (float("nan"), 0.0, 1.0)))
    tr.update(MocapPose("carol", 1.0, 1, (0.0, 0.0, 1.7)))
    assert not tr.update(MocapPose("carol", 0.9, 2, (0.0, 0.0, 1.7)))
    assert [t.name for t in tr.tracks(1.0)] == ["carol"]
    c = tr.counters
    assert (c.created, c.rejected_nan, c.rejected_out_of_order) == (1, 1, 1)


def test_the_discrete_noise_matches_integrated_white_acceleration() -> None:
    # Q(dt1 + dt2) = F(dt2) Q(dt1) F(dt2)^T + Q(dt2): the model composes over split steps
    F2, Q2 = cv_matrices(0.03, 0.7)
    _, Q1 = cv_matrices(0.05, 0.7)
    _, Q = cv_matrices(0.08, 0.7)
    np.testing.assert_allclose(F2 @ Q1 @ F2.T + Q2, Q, atol=1e-15)
