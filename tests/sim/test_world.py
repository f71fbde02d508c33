"""People and obstacles: static, constant velocity, scripted paths, random walkers; seeded and bounded."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from pydantic import ValidationError

from mavp.schema import load_model
from sim_bridge.world import ObstacleSpec, Workspace, World, WorldSpec

WALKERS = [ObstacleSpec(name=f"person{i}", kind="random_walk") for i in range(4)]


def run(world: World, t_s: float, dt: float = 0.05) -> list[list]:
    out = []
    for _ in range(round(t_s / dt)):
        world.step(dt)
        out.append(world.obstacles)
    return out


def test_random_walkers_are_reproducible_with_a_seed_and_differ_with_another():
    a = [o.center_enu_m for f in run(World(WALKERS, seed=5), 20.0) for o in f]
    b = [o.center_enu_m for f in run(World(WALKERS, seed=5), 20.0) for o in f]
    c = [o.center_enu_m for f in run(World(WALKERS, seed=6), 20.0) for o in f]
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)


def test_a_walker_walks_the_same_whatever_else_is_in_the_world():
    alone = run(World(WALKERS[:1], seed=3), 10.0)
    crowded = run(World([ObstacleSpec(name="pillar", position_m=(0, 0, 1)), *WALKERS], seed=3), 10.0)
    np.testing.assert_array_equal([f[0].center_enu_m for f in alone], [f[1].center_enu_m for f in crowded])


def test_random_walkers_stay_in_the_workspace_below_1_2_m_s_with_a_mean_speed_near_0_5_m_s():
    ws = Workspace()
    world = World(WALKERS, ws, seed=11)
    frames = run(world, 300.0)
    speeds, prev = [], None
    for f in frames:
        for o in f:
            half = o.size_m / 2
            assert np.all(o.center_enu_m - half >= ws.lo - 1e-9) and np.all(o.center_enu_m + half <= ws.hi + 1e-9)
            assert o.center_enu_m[2] == pytest.approx(0.9)     # standing on the floor
        speeds += [float(np.linalg.norm(o.vel_enu_m_s)) for o in f]
        if prev is not None:   # the displacement over a step never exceeds the speed cap either
            step = max(np.linalg.norm(o.center_enu_m - p.center_enu_m) for o, p in zip(f, prev, strict=True))
            assert step <= 1.2 * 0.05 + 1e-9
        prev = f
    assert max(speeds) <= 1.2
    assert np.mean(speeds) == pytest.approx(0.5, abs=0.04)
    np.testing.assert_allclose(frames[0][0].size_m, (0.5, 0.5, 1.8))


def test_static_obstacles_stay_and_constant_velocity_movers_move_in_a_straight_line():
    world = World([ObstacleSpec(name="box", position_m=(1.0, 0.5, 0.5), size_m=(1, 1, 1)),
                   ObstacleSpec(name="mover", kind="constant_velocity", position_m=(2.0, 0.0, 0.9),
                                velocity_m_s=(-0.5, 0.1, 0.0), start_s=1.0)], seed=0)
    run(world, 3.0, dt=0.1)
    box, mover = world.obstacles
    np.testing.assert_allclose(box.center_enu_m, (1.0, 0.5, 0.5))
    np.testing.assert_array_equal(box.vel_enu_m_s, 0.0)
    np.testing.assert_allclose(mover.center_enu_m, (2.0 - 0.5 * 2.0, 0.2, 0.9), atol=1e-12)
    np.testing.assert_allclose(mover.vel_enu_m_s, (-0.5, 0.1, 0.0))
    assert world.t_s == pytest.approx(3.0)


def test_a_bouncing_mover_reflects_off_the_walls_and_never_leaves_the_workspace():
    ws = Workspace()
    world = World([ObstacleSpec(name="ball", kind="constant_velocity", position_m=(0, 0, 0.9),
                                velocity_m_s=(1.0, 0.7, 0.0), bounce=True)], ws)
    xs = []
    for f in run(world, 30.0, dt=0.07):
        o = f[0]
        assert np.all(np.abs(o.center_enu_m[:2]) <= ws.hi[:2] - 0.25 + 1e-9)
        assert np.linalg.norm(o.vel_enu_m_s) == pytest.approx(np.hypot(1.0, 0.7))
        xs.append(o.center_enu_m[0])
    # x runs 2.75 -> -2.75 -> ...: period 4 * 2.75 / 1.0 = 11 s, so at 22 s it is back at the start
    i22 = round(22.0 / 0.07) - 1
    assert xs[i22] == pytest.approx(1.0 * (0.07 * (i22 + 1) - 22.0), abs=1e-9)


def test_a_scripted_path_passes_its_waypoints_at_the_right_times_and_loops():
    spec = ObstacleSpec(name="walker", kind="path", waypoints_m=[(0, 0, 0.9), (2, 0, 0.9), (2, 1, 0.9)],
                        segment_speeds_m_s=(1.0, 0.5, 0.25), loop=True)
    world = World([spec])
    world.step(2.0)
    np.testing.assert_allclose(world.obstacles[0].center_enu_m, (2, 0, 0.9), atol=1e-12)
    world.step(1.0)   # half-way up the second leg at 0.5 m/s
    np.testing.assert_allclose(world.obstacles[0].center_enu_m, (2, 0.5, 0.9), atol=1e-12)
    np.testing.assert_allclose(world.obstacles[0].vel_enu_m_s, (0, 0.5, 0))
    closing = np.hypot(2, 1) / 0.25
    world.step(1.0 + closing + 1.0)  # back at the start, then one more second along the first leg
    np.testing.assert_allclose(world.obstacles[0].center_enu_m, (1.0, 0, 0.9), atol=1e-9)


def test_a_path_that_does_not_loop_stops_at_its_last_waypoint():
    world = World([ObstacleSpec(name="p", kind="path", waypoints_m=[(0, 0, 0.9), (1, 0, 0.9)],
                                speed_m_s=0.5, start_s=1.0)])
    world.step(0.5)
    np.testing.assert_allclose(world.obstacles[0].center_enu_m, (0, 0, 0.9))
    np.testing.assert_array_equal(world.obstacles[0].vel_enu_m_s, 0.0)
    world.step(1.5)
    np.testing.assert_allclose(world.obstacles[0].center_enu_m, (0.5, 0, 0.9))
    world.step(10.0)
    np.testing.assert_allclose(world.obstacles[0].center_enu_m, (1, 0, 0.9))
    np.testing.assert_array_equal(world.obstacles[0].vel_enu_m_s, 0.0)


def test_bad_obstacle_specs_are_refused_with_a_reason():
    with pytest.raises(ValidationError, match="needs position_m"):
        ObstacleSpec(name="box")
    with pytest.raises(ValidationError, match="reserved"):
        ObstacleSpec(name="payload", kind="random_walk")
    with pytest.raises(ValidationError, match="1-64 characters"):
        ObstacleSpec(name="a person", kind="random_walk")
    with pytest.raises(ValidationError, match="two waypoints"):
        ObstacleSpec(name="p", kind="path", waypoints_m=[(0, 0, 0)])
    with pytest.raises(ValidationError, match="max_m"):
        Workspace(min_m=(0, 0, 0), max_m=(1, -1, 1))
    with pytest.raises(ValueError, match="footprint leaves the workspace"):
        World([ObstacleSpec(name="w", kind="random_walk", position_m=(2.9, 0.0, 0.9))])
    with pytest.raises(ValueError, match="unique"):
        World([ObstacleSpec(name="a", position_m=(0, 0, 0)), ObstacleSpec(name="a", position_m=(1, 0, 0))])
    with pytest.raises(Exception, match="did you mean 'velocity_m_s'"):
        load_model(WorldSpec, {"obstacles": [{"name": "m", "kind": "constant_velocity",
                                              "position_m": [0, 0, 0], "velocty_m_s": [1, 0, 0]}]})


@pytest.mark.parametrize("relax_s", [0.5, 0.0])
def test_walkers_turn_and_change_pace_like_people_not_in_no_time(relax_s: float) -> None:
    specs = [ObstacleSpec(name=f"person{i}", kind="random_walk", relax_s=relax_s) for i in range(4)]
    frames = run(World(specs, Workspace(), seed=3), 120.0)
    turn, accel = [], []
    for prev, f in itertools.pairwise(frames):
        for o, p in zip(f, prev, strict=True):
            v0, v1 = p.vel_enu_m_s[:2], o.vel_enu_m_s[:2]
            if min(np.linalg.norm(v0), np.linalg.norm(v1)) > 0.05:
                dpsi = np.angle(complex(*v1) / complex(*v0))
                turn.append(abs(np.degrees(dpsi)) / 0.05)
            accel.append(abs(np.linalg.norm(v1) - np.linalg.norm(v0)) / 0.05)
    if relax_s > 0:
        assert max(turn) <= 120.0 + 1e-6       # deg/s (turn_rate_deg_s)
        assert max(accel) <= 1.1 / 0.5 + 1e-6  # the largest speed jump (1.2 - 0.1 m/s) over tau = 0.5 s
    else:
        assert max(turn) > 1000.0              # a waypoint reached: the new heading at once
        assert max(accel) > 10.0


def _walker_heading_at_a_hovering_vehicle(keep_away_m: float) -> float:
    """Closest horizontal approach of a walker to a vehicle hovering 1.5 m ahead on its first leg [m]."""
    for seed in range(50):  # a first leg long enough to put the vehicle on it, 1.5 m ahead
        spec = ObstacleSpec(name="walker", kind="random_walk", position_m=(-2.5, 0.0, 0.9), mean_speed_m_s=0.8,
                            min_speed_m_s=0.6, keep_away_m=keep_away_m)
        world = World([spec], Workspace(), seed=seed)
        start, target = world.obstacles[0].center_enu_m, world._movers[0].target
        assert target is not None
        leg = target[:2] - start[:2]
        if np.linalg.norm(leg) > 3.0:
            break
    vehicle = np.r_[start[:2] + 1.5 * leg / np.linalg.norm(leg), 1.4]
    payload = vehicle - np.array([0.0, 0.0, 0.77])
    closest = np.inf
    for _ in range(200):  # 10 s
        world.step(0.05, avoid=(vehicle, payload))
        closest = min(closest, float(np.linalg.norm(world.obstacles[0].center_enu_m[:2] - vehicle[:2])))
    return closest


def test_a_walker_that_keeps_away_gives_the_vehicle_room_and_an_oblivious_one_walks_into_it() -> None:
    assert _walker_heading_at_a_hovering_vehicle(0.0) < 0.1    # the default: straight through
    assert _walker_heading_at_a_hovering_vehicle(1.0) > 0.45   # turned away and slowed down
    with pytest.raises(ValidationError, match="keep_away_m needs"):
        ObstacleSpec(name="w", kind="random_walk", relax_s=0.0, keep_away_m=1.0)


def test_walkers_that_keep_away_do_not_crowd_a_hovering_vehicle() -> None:
    specs = [ObstacleSpec(name=f"person{i}", kind="random_walk", keep_away_m=1.5) for i in range(4)]
    oblivious = [ObstacleSpec(name=f"person{i}", kind="random_walk") for i in range(4)]
    vehicle, payload = np.array([0.0, 0.0, 1.4]), np.array([0.0, 0.0, 0.63])
    share = {}
    for label, sp in (("aware", specs), ("oblivious", oblivious)):
        world, near = World(sp, Workspace(), seed=2), 0
        for _ in range(1200):  # 60 s
            world.step(0.05, avoid=(vehicle, payload))
            near += sum(float(np.linalg.norm(o.center_enu_m[:2] - vehicle[:2])) < 1.0 for o in world.obstacles)
        share[label] = near / (1200 * 4)
    # the random-waypoint walk crosses the room's middle often: a third of the time within 1 m of the vehicle
    assert share["oblivious"] > 0.2 and share["aware"] < 0.1 * share["oblivious"], share
