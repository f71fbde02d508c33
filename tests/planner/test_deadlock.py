"""A pole exactly on the line to the goal (Table IV's simple task) is a saddle of the NMPC's cost: without
help the planner halts in front of it for ever; the deadlock breaker must make it go round, on a side it
chooses deterministically."""

from __future__ import annotations

import numpy as np
import pytest

from onboard import model
from onboard.planner.config import PlannerConfig
from onboard.planner.planner import Planner
from onboard.planner.types import ObstacleEstimate

POLE = ObstacleEstimate("pole", np.array([0.0, 0.0, 1.3]), np.zeros(3), np.array([0.1, 0.1, 2.6]))
GOAL = np.array([1.5, 0.0, 1.0])


def _fly(cfg: PlannerConfig, vehicle: model.VehicleParams, seconds: float) -> np.ndarray:
    """Closed loop on the planner's own model (RK2, as the thesis' simulations): quadrotor positions."""
    planner = Planner(cfg, vehicle, progress=False)
    x = model.hover_state((-1.5, 0.0, 1.0))
    path = []
    for _ in range(round(seconds / cfg.dt_s)):
        plan = planner.solve(x, GOAL, [POLE])
        x = model.step(x, plan.u0.as_array(), cfg.dt_s, "rk2", vehicle)
        path.append(x[6:9].copy())
    return np.array(path)


@pytest.mark.parametrize("enabled", [True, False])
def test_the_planner_goes_round_a_pole_on_the_line_only_with_the_deadlock_breaker(small_config, vehicle,
                                                                                enabled: bool) -> None:
    cfg = small_config.replace(deadlock={**small_config.deadlock.model_dump(), "enabled": enabled})
    path = _fly(cfg, vehicle, 7.0)
    if enabled:
        assert np.linalg.norm(path[-1] - GOAL) < 0.2
        assert path[:, 1].max() > 0.3  # round the pole, on the left of the goal direction (+y here)
    else:
        assert np.abs(path[:, 1]).max() < 1e-6  # the symmetry holds: it never leaves the line
        assert path[-1, 0] < -0.8  # stuck in front of the pole's potential field


def test_the_sideways_side_is_away_from_the_obstacle_then_the_roomier_side_then_left(small_config,
                                                                                     vehicle) -> None:
    planner = Planner(small_config, vehicle, progress=False)
    x = model.hover_state((-1.5, 0.0, 1.0))

    def pole(y: float) -> ObstacleEstimate:
        return ObstacleEstimate("pole", np.array([0.0, y, 1.3]), np.zeros(3), np.array([0.1, 0.1, 2.6]))

    np.testing.assert_allclose(planner.stall_side(x, GOAL, [pole(0.1)], ["pole"]), [0.0, -1.0])
    np.testing.assert_allclose(planner.stall_side(x, GOAL, [pole(-0.1)], ["pole"]), [0.0, 1.0])
    np.testing.assert_allclose(planner.stall_side(x, GOAL, [pole(0.0)], ["pole"]), [0.0, 1.0])  # a tie: left
    x_near_left_wall = model.hover_state((-1.5, 1.0, 1.0))
    goal = np.array([1.5, 1.0, 1.0])
    np.testing.assert_allclose(planner.stall_side(x_near_left_wall, goal, [pole(1.0)], ["pole"]), [0.0, -1.0])


def test_a_certain_stall_is_broken_at_once_not_after_the_slow_down(small_config, vehicle) -> None:
    """With the pole's centre on the line and a plan along it, the biased guess comes on the first cycles;
    the stall detector alone (symmetric_offset_m = 0) waits for the vehicle to slow down in front of it."""
    def first_sideways_s(offset_m: float) -> float:
        cfg = small_config.replace(deadlock={**small_config.deadlock.model_dump(), "symmetric_offset_m": offset_m})
        path = _fly(cfg, vehicle, 4.0)
        return float(np.argmax(np.abs(path[:, 1]) > 0.05) * cfg.dt_s)

    at_once, waited = first_sideways_s(0.02), first_sideways_s(0.0)
    assert at_once < 0.6
    assert waited > at_once + 0.5


def _slalom() -> list[ObstacleEstimate]:
    from mavp.sim.scenario import load_scenario

    return [ObstacleEstimate(o.name, np.array(o.position_m), np.zeros(3), np.array(o.size_m), "static")
            for o in load_scenario("slalom_task").obstacles]


def test_the_side_is_the_one_with_the_gap_not_the_one_away_from_the_nearest_centre(small_config, vehicle) -> None:
    # past the slalom's first gate, in the corner by the second gate's panel (configs/scenarios/slalom_task.yaml):
    # the nearest centre (the first pole, behind) lies on the gap's side, so "away from it" meant the panel's
    # corner for good; the gap across the blocker (the panel, whose S_o reaches y = +0.07 m) is the other way
    cfg = small_config.replace(obstacles={**small_config.obstacles.model_dump(), "slots": 6})
    planner, obs = Planner(cfg, vehicle, progress=False), _slalom()
    x = model.hover_state((-1.11, -1.24, 1.0))
    gap, _ = planner._gap(x, np.array([2.5, 0.0, 1.0]), obs, [o.name for o in obs])
    assert gap.side[1] > 0.9
    assert gap.blocker is not None and obs[gap.blocker].name == "wall2"
    assert gap.point is not None and gap.point[1] > 0.07
    for o in obs:  # the gap point is clear of every S_o (beta_o = 0.2 m; the poles span the room's height)
        ax = np.sqrt(3) / 2 * o.size_m + cfg.obstacles.buffer_m
        assert np.sum(((gap.point[:2] - o.center_enu_m[:2]) / ax[:2]) ** 2) > 1.0


def _fly_slalom(cfg: PlannerConfig, vehicle: model.VehicleParams) -> tuple[float | None, int, int]:
    """30 s on the model: (time to the goal or None, detours after a stall, detours ahead)."""
    planner, obs, goal = Planner(cfg, vehicle, progress=False), _slalom(), np.array([2.5, 0.0, 1.0])
    x = model.hover_state((-2.5, 0.0, 1.0))
    after, ahead = 0, 0
    for k in range(round(30.0 / cfg.dt_s)):
        plan = planner.solve(x, goal, obs)
        after += "stall: sideways guess, detour via" in plan.message
        ahead += "detour ahead via" in plan.message
        # the weaker field of a detour: the state stays (to 1 % of the quadric, ~1 mm) outside every S_o, whose
        # buffer beta_o = 0.2 m is itself a margin beyond the bodies' radii
        assert float(np.max(plan.slack_traj[0])) < 1e-2
        x = model.step(x, plan.u0.as_array(), cfg.dt_s, "rk4", vehicle)
        if np.linalg.norm(x[6:9] - goal) < 0.1:
            return (k + 1) * cfg.dt_s, after, ahead
    return None, after, ahead


def test_the_slalom_is_flown_only_with_detours_through_the_gaps_and_faster_taken_ahead(small_config,
                                                                                      vehicle) -> None:
    def cfg(**deadlock: float) -> PlannerConfig:
        return small_config.replace(obstacles={**small_config.obstacles.model_dump(), "slots": 6},
                                    deadlock={**small_config.deadlock.model_dump(), **deadlock})

    t_none, after, ahead = _fly_slalom(cfg(detour_s=0.0), vehicle)
    assert t_none is None and after == ahead == 0           # the potential field's basins hold it
    t_after, after, ahead = _fly_slalom(cfg(detour_ahead_m=0.0), vehicle)
    assert t_after is not None and after >= 2 and ahead == 0  # each gate: stall, then the detour
    t_ahead, _, ahead = _fly_slalom(cfg(), vehicle)
    assert t_ahead is not None and ahead >= 2
    assert t_ahead < t_after - 2.0                          # no waiting for the stalls


@pytest.mark.parametrize(("kind", "speed"), [("static", 0.0), ("person", 0.0), ("person", 0.3)])
def test_a_detour_goes_round_static_structure_never_round_a_person(small_config, vehicle, kind: str,
                                                                  speed: float) -> None:
    # the breaker fires (forced here: the stall count at its threshold) in front of a box / a person just off
    # the line; only the box gets a detour (its weaker field is no place near a person, standing or walking)
    ob = ObstacleEstimate("ob", np.array([0.0, 0.1, 0.9]), np.array([speed, 0.0, 0.0]), np.array([0.5, 0.5, 1.8]),
                          kind)
    cfg = small_config.replace(deadlock={**small_config.deadlock.model_dump(), "detour_ahead_m": 0.0})
    planner = Planner(cfg, vehicle, progress=False)
    x = model.hover_state((-1.5, 0.0, 1.0))
    planner.solve(x, GOAL, [ob])
    planner._stalled = cfg.deadlock.cycles
    message = planner.solve(x, GOAL, [ob]).message
    assert "stall: sideways guess" in message
    assert ("detour via" in message) == (kind == "static")


def test_no_detour_ahead_round_a_pole_open_on_both_sides(small_config, vehicle) -> None:
    # slightly off the line to the goal (as wind leaves it): the pole can be passed either way, so the plain
    # plan is kept (a detour to the nearer gap beside it took 5.1 s instead of 3.7 s in a wind)
    pole = ObstacleEstimate("pole", np.array([0.0, 0.0, 1.3]), np.zeros(3), np.array([0.1, 0.1, 2.6]), "static")
    planner = Planner(small_config, vehicle, progress=False)
    x = model.hover_state((-1.5, 0.05, 1.0))
    gap, _ = planner._gap(x, GOAL, [pole], ["pole"])
    assert gap.point is not None and not gap.one_way
    messages = []
    for _ in range(20):
        plan = planner.solve(x, GOAL, [pole])
        messages.append(plan.message)
        x = model.step(x, plan.u0.as_array(), small_config.dt_s, "rk2", vehicle)
    assert not any("detour ahead" in m for m in messages)
