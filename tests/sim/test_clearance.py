"""Metric clearances against true cuboids: exact geometry checked by brute force; the recorder's counts."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from onboard.model import default_vehicle
from sim_bridge.clearance import GroundTruthRecorder, point_box_signed_distance, segment_box_signed_distance
from sim_bridge.world import ObstacleSpec, ObstacleTruth, Workspace, World

V = default_vehicle()


def brute_point_box(p: np.ndarray, c: np.ndarray, h: np.ndarray, n: int = 41) -> float:
    """Signed distance by sampling the box surface: +min distance outside, -min distance inside."""
    g = np.linspace(-1.0, 1.0, n)
    pts = []
    for axis in range(3):
        for side in (-1.0, 1.0):
            u, v = np.meshgrid(g, g)
            face = np.zeros((n * n, 3))
            others = [i for i in range(3) if i != axis]
            face[:, axis] = side
            face[:, others[0]], face[:, others[1]] = u.ravel(), v.ravel()
            pts.append(c + face * h)
    d = float(np.min(np.linalg.norm(np.concatenate(pts) - p, axis=1)))
    inside = bool(np.all(np.abs(p - c) <= h))
    return -d if inside else d


def random_box(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    return rng.uniform(-1, 1, 3), rng.uniform(0.1, 1.0, 3)


def test_point_to_box_signed_distance_agrees_with_sampling_the_surface():
    rng = np.random.default_rng(0)
    for _ in range(150):
        c, h = random_box(rng)
        p = c + rng.uniform(-2.5, 2.5, 3) * h
        exact = point_box_signed_distance(p, c, h)
        brute = brute_point_box(p, c, h)
        spacing = 2 * h.max() / 40
        assert exact <= brute + 1e-12 if exact >= 0 else exact >= brute - 1e-12
        assert exact == pytest.approx(brute, abs=spacing)


def test_segment_to_box_signed_distance_agrees_with_brute_force_sampling_of_the_segment():
    rng = np.random.default_rng(1)
    s = np.linspace(0.0, 1.0, 4001)
    n_inside = 0
    for _ in range(300):
        c, h = random_box(rng)
        a = c + rng.uniform(-3, 3, 3) * h
        b = c + rng.uniform(-3, 3, 3) * h
        exact, s_star = segment_box_signed_distance(a, b, c, h)
        q = np.abs(a + s[:, None] * (b - a) - c) - h      # signed distance at every sample, vectorised
        outside = np.linalg.norm(np.maximum(q, 0.0), axis=1)
        brute = float(np.min(np.where(outside > 0, outside, q.max(axis=1))))
        step = np.linalg.norm(b - a) / 4000
        assert exact <= brute + 1e-12                 # the exact minimum is never above a sample
        assert exact >= brute - step                  # and within one sample spacing of the best one
        assert point_box_signed_distance(a + s_star * (b - a), c, h) == pytest.approx(exact, abs=1e-9)
        n_inside += exact < 0
    assert n_inside > 20      # the penetrating branch was exercised


def test_segment_parallel_to_a_face_and_degenerate_segment():
    c, h = np.zeros(3), np.array([0.5, 0.5, 0.5])
    d, _ = segment_box_signed_distance(np.array([-2.0, 0.0, 0.8]), np.array([2.0, 0.0, 0.8]), c, h)
    assert d == pytest.approx(0.3)
    d, _ = segment_box_signed_distance(np.array([1.0, 1.0, 1.0]), np.array([1.0, 1.0, 1.0]), c, h)
    assert d == pytest.approx(np.sqrt(3) * 0.5)
    d, s = segment_box_signed_distance(np.array([-2.0, 0.1, 0.0]), np.array([2.0, 0.1, 0.0]), c, h)
    assert d == pytest.approx(-0.4) and s == pytest.approx(0.5, abs=0.05)


@dataclass
class FakePlant:
    pos_enu_m: np.ndarray
    payload_pos_enu_m: np.ndarray


def test_recorder_counts_collision_episodes_min_clearances_and_workspace_breaches():
    ws = Workspace()
    world = World([ObstacleSpec(name="pillar", position_m=(0.0, 0.0, 1.0), size_m=(0.4, 0.4, 2.0)),
                   ObstacleSpec(name="bob", kind="constant_velocity", position_m=(2.5, 1.0, 0.9),
                                velocity_m_s=(0.0, 0.0, 0.0))])
    rec = GroundTruthRecorder(V, ws)
    # fly along x at 1.5 m height, the payload hanging 0.77 m below: the cable and payload hit the pillar
    xs = -2.01 + 0.05 * np.arange(111)
    for k, x in enumerate(xs):
        p_q = np.array([x, 0.0, 2.4])
        sample = rec.record(0.1 * k, FakePlant(p_q, p_q - [0.0, 0.0, 0.77]), world)
    s = rec.summary()
    assert s["samples"] == 111
    # quad at z 2.4 passes 0.4 m above the 2.0 m pillar top: clearance 0.4 - r_q
    assert s["min_clearance_m"]["quad"]["static"] == pytest.approx(0.4 - V.quad_radius_m)
    assert s["min_clearance_m"]["cable"]["static"] < 0.0 < s["min_clearance_m"]["quad"]["static"]
    kinds = {(e["body"], e["obstacle"]) for e in s["collisions"]}
    assert kinds == {("payload", "pillar"), ("cable", "pillar")}
    assert s["collision_count"] == 2
    cable = next(e for e in s["collisions"] if e["body"] == "cable")
    # the cable's lowest point at z 1.63 dips into the pillar while |x| <= 0.2: from x = -0.2 to +0.2
    hit = np.nonzero(np.abs(xs) <= 0.2)[0]
    assert cable["t_s"] == pytest.approx(0.1 * hit[0]) and cable["end_s"] == pytest.approx(0.1 * (hit[-1] + 1))
    # deepest: the lowest cable point, 0.2 - |x| inside the pillar's side faces
    assert cable["min_clearance_m"] == pytest.approx(-0.2 + np.abs(xs).min(), abs=1e-9)
    # bob (top at 1.8 m) at (2.5, 1.0): the payload passes 0.75 m beside him, the quad also 0.6 m above
    assert s["min_clearance_m"]["payload"]["dynamic"] == pytest.approx(0.75 - V.payload_radius_m)
    assert s["min_clearance_m"]["quad"]["dynamic"] == pytest.approx(np.hypot(0.75, 0.6) - V.quad_radius_m)
    # leaving the workspace at x > 3: both bodies, one episode each, the first at the first x > 3
    assert s["workspace_breaches"] == {"quad": 1, "payload": 1}
    assert s["first_breach_s"] == pytest.approx(0.1 * np.nonzero(xs > 3.0)[0][0])
    assert sample.quad_outside_workspace and sample.collisions == ()


def test_recorder_reads_a_real_plant_and_world():
    from onboard import model
    from sim_bridge.plant import Plant

    plant = Plant(V, x0=model.hover_state((0.0, 0.0, 1.5)))
    world = World([ObstacleSpec(name="p", kind="random_walk", position_m=(2.0, 0.0, 0.9))], seed=1)
    rec = GroundTruthRecorder(V)
    sample = rec.record(plant.t_s, plant, world)
    truth: ObstacleTruth = world.obstacles[0]
    expected = point_box_signed_distance(plant.pos_enu_m, truth.center_enu_m, truth.half_size_m)
    assert sample.clearance_m["quad"]["p"] == pytest.approx(expected - V.quad_radius_m)
    assert rec.summary()["collision_count"] == 0
