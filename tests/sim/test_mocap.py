"""Emulated motion capture: rate, noise statistics, latency, dropouts, outages and orientation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mavp.wire import decode, encode
from onboard import model
from onboard.model import default_vehicle
from sim_bridge.fidelity import MocapConfig
from sim_bridge.mocap import MocapEmulator
from sim_bridge.plant import Plant, quat_multiply, quat_rotate
from sim_bridge.world import ObstacleSpec, World

V = default_vehicle()


def hovering_plant() -> Plant:
    return Plant(V, x0=model.hover_state((0.3, -0.2, 1.4), (0.05, -0.1)))


def collect(cfg: MocapConfig, t_total: float, dt: float = 0.001, seed: int = 0,
            plant: Plant | None = None, world: World | None = None) -> list[tuple[float, list]]:
    """(delivery time, frame) for every frame delivered while stepping a clock (the truth held still)."""
    emu = MocapEmulator(cfg, seed)
    plant = plant or hovering_plant()
    out = []
    for k in range(1, round(t_total / dt) + 1):
        t = k * dt
        emu.capture(t, plant, world)
        out += [(t, f) for f in emu.due(t)]
    return out


def test_frames_come_at_120_hz_with_consecutive_numbers_and_one_stamp_per_frame():
    frames = collect(MocapConfig(), 2.0)
    assert len(frames) == pytest.approx(240, abs=1)
    seqs = [f[0].frame_seq for _, f in frames]
    assert seqs == list(range(seqs[0], seqs[0] + len(seqs)))
    for t, f in frames:
        assert {p.body for p in f} == {"vehicle", "payload"}
        assert len({(p.frame_seq, p.stamp_s) for p in f}) == 1
        assert f[0].stamp_s == pytest.approx(t)                 # no latency: delivered when captured
        assert f[0].stamp_s - f[0].frame_seq / 120.0 < 0.001 + 1e-9   # within one physics step of due


def test_without_noise_mocap_reports_the_truth():
    plant = hovering_plant()
    world = World([ObstacleSpec(name="person1", position_m=(1.0, 1.0, 0.9))])
    (_, frame), *_ = collect(MocapConfig(), 0.01, plant=plant, world=world)
    poses = {p.body: p for p in frame}
    np.testing.assert_allclose(poses["vehicle"].pos_enu_m, plant.pos_enu_m, atol=1e-15)
    np.testing.assert_allclose(poses["vehicle"].q_wxyz_body_to_enu, plant.q_wxyz_body_to_enu, atol=1e-15)
    np.testing.assert_allclose(poses["payload"].pos_enu_m, plant.payload_pos_enu_m, atol=1e-15)
    assert poses["payload"].q_wxyz_body_to_enu is None
    assert poses["person1"].pos_enu_m == (1.0, 1.0, 0.9)
    assert poses["person1"].q_wxyz_body_to_enu == (1.0, 0.0, 0.0, 0.0)
    for p in frame:   # every pose survives the wire
        assert decode(encode(p)) == p


def test_position_and_orientation_noise_have_the_configured_statistics():
    sig_p, sig_r = 3e-3, 2e-3
    plant = hovering_plant()
    frames = collect(MocapConfig(position_noise_std_m=sig_p, orientation_noise_std_rad=sig_r), 12.0,
                     dt=1 / 120, plant=plant)
    n = len(frames)
    assert n > 1400
    pos = np.array([next(p.pos_enu_m for p in f if p.body == "vehicle") for _, f in frames])
    err = pos - plant.pos_enu_m
    np.testing.assert_allclose(err.std(axis=0), sig_p, rtol=0.08)
    assert np.abs(err.mean(axis=0)).max() < 4 * sig_p / math.sqrt(n)
    assert abs(np.corrcoef(err[:-1, 0], err[1:, 0])[0, 1]) < 0.1      # white
    q_true = plant.q_wxyz_body_to_enu
    conj = q_true * np.array([1, -1, -1, -1])
    angles = []
    for _, f in frames:
        q = np.array(next(p for p in f if p.body == "vehicle").q_wxyz_body_to_enu)
        assert np.linalg.norm(q) == pytest.approx(1.0, abs=1e-12)
        d = quat_multiply(conj, q)
        angles.append(2 * math.atan2(np.linalg.norm(d[1:]), abs(d[0])))
    # relative rotation angle of a 3-axis N(0, sigma^2) rotation vector: rms sqrt(3) sigma
    assert math.sqrt(np.mean(np.square(angles))) == pytest.approx(math.sqrt(3) * sig_r, rel=0.08)
    payload = np.array([next(p.pos_enu_m for p in f if p.body == "payload") for _, f in frames])
    np.testing.assert_allclose((payload - plant.payload_pos_enu_m).std(axis=0), sig_p, rtol=0.08)


def test_the_same_seed_gives_the_same_measurements():
    cfg = MocapConfig(position_noise_std_m=3e-3, dropout_probability=0.1, body_dropout_probability=0.1)
    a, b = collect(cfg, 0.5, seed=4), collect(cfg, 0.5, seed=4)
    assert a == b
    assert a != collect(cfg, 0.5, seed=5)


def test_frames_are_delivered_latency_after_their_stamp_and_in_order():
    latency, dt = 0.023, 0.001
    frames = collect(MocapConfig(latency_s=latency), 1.0, dt=dt)
    delays = np.array([t - f[0].stamp_s for t, f in frames])
    assert delays.min() >= latency - 1e-9 and delays.max() < latency + dt
    stamps = [f[0].stamp_s for _, f in frames]
    assert stamps == sorted(stamps)
    assert frames[0][0] >= latency


def test_dropped_frames_occur_at_the_configured_rate_and_leave_gaps_in_the_frame_numbers():
    p = 0.2
    emu_frames = collect(MocapConfig(dropout_probability=p, rate_hz=200.0), 25.0, dt=0.005)
    expected = 25.0 * 200
    kept = len(emu_frames)
    assert 1 - kept / expected == pytest.approx(p, abs=3 * math.sqrt(p * (1 - p) / expected))
    seqs = np.array([f[0].frame_seq for _, f in emu_frames])
    assert np.diff(seqs).max() > 1 and np.all(np.diff(seqs) >= 1)


def test_occluded_bodies_are_missing_from_otherwise_delivered_frames():
    frames = collect(MocapConfig(body_dropout_probability=0.3), 10.0, dt=1 / 120)
    poses = sum(len(f) for _, f in frames)
    # each of the two bodies is kept with 0.7; a frame with none left is not delivered at all
    assert poses / 1200 == pytest.approx(2 * 0.7, abs=0.05)
    assert len(frames) / 1200 == pytest.approx(1 - 0.3**2, abs=0.03)
    assert all(frames)


def test_no_frame_is_stamped_inside_a_scheduled_outage():
    frames = collect(MocapConfig(outages_s=((0.3, 0.55),)), 1.0)
    stamps = np.array([f[0].stamp_s for _, f in frames])
    assert not np.any((stamps >= 0.3) & (stamps < 0.55))
    assert np.any(stamps < 0.3) and np.any(stamps >= 0.55)


def test_a_coarse_physics_step_counts_the_frames_it_skips():
    emu = MocapEmulator(MocapConfig(rate_hz=120.0))
    plant = hovering_plant()
    for k in range(1, 101):
        emu.capture(k * 0.02, plant, None)      # 50 Hz calls for a 120 Hz camera
    assert emu.frames_captured == 100
    assert emu.frames_skipped == pytest.approx(240 - 100, abs=2)
    assert emu.next_capture_s == pytest.approx((math.floor(2.0 * 120 + 1e-9) + 1) / 120)


def test_the_vehicle_quaternion_tilts_the_thrust_axis_forward_for_pitch_and_right_for_roll():
    plant = Plant(V, x0=model.hover_state((0.0, 0.0, 1.5)))
    plant.step(np.array([math.radians(10), 0.0, 0.0]), 1.0)        # pitch up: accelerate +x
    (_, frame), *_ = collect(MocapConfig(), 0.01, plant=plant)
    q = np.array(next(p for p in frame if p.body == "vehicle").q_wxyz_body_to_enu)
    axis = quat_rotate(q, np.array([0.0, 0.0, 1.0]))
    assert axis[0] == pytest.approx(math.sin(plant.attitude_rad[1]), abs=1e-9) and axis[0] > 0.1
    assert abs(axis[1]) < 1e-9
    plant = Plant(V, x0=model.hover_state((0.0, 0.0, 1.5)))
    plant.step(np.array([0.0, math.radians(10), 0.0]), 1.0)        # roll: F_y = -m g tan(roll)
    (_, frame), *_ = collect(MocapConfig(), 0.01, plant=plant)
    q = np.array(next(p for p in frame if p.body == "vehicle").q_wxyz_body_to_enu)
    axis = quat_rotate(q, np.array([0.0, 0.0, 1.0]))
    assert axis[1] < -0.1 and abs(axis[0]) < 1e-9
    assert plant.vel_enu_m_s[1] < 0
