"""The refuge from people walking at the vehicle (onboard/planner/refuge.py): found, taken, and left."""

from __future__ import annotations

import numpy as np

from onboard import model
from onboard.model.geometry import ellipsoid_axes_from_cuboid
from onboard.planner.config import PlannerConfig, load_planner_config
from onboard.planner.planner import Planner
from onboard.planner.refuge import best_refuge, threats

from .conftest import PERSON_SIZE_M, person

LO, HI = np.array([-2.6, -1.1]), np.array([2.6, 1.1])  # the default workspace less the 0.4 m wall margin
AB = np.array([0.78, 0.78])  # a person's S_o, horizontal semi-axes (beta_o 0.35)


def _cv(ob, t):  # straight-on constant velocity (no walls)
    return ob.center_enu_m[:, None] + ob.vel_enu_m_s[:, None] * t[None, :]


def test_a_person_walking_at_the_vehicle_is_a_threat_one_walking_away_or_standing_is_not() -> None:
    p = np.array([0.0, 0.0])
    at, away, still = person("at", -2.0, 0.0, vx=1.0), person("away", -1.5, 0.0, vx=-1.0), person("still", 0, 1.2)
    assert threats(p, [at, away, still], [AB] * 3, _cv, 2.0, 0.5, 0.2) == ["at"]
    assert threats(p, [at], [AB], _cv, 0.5, 0.5, 0.2) == []  # not within the look-ahead


def test_the_refuge_is_off_the_persons_path_and_out_of_the_corner_it_walks_into() -> None:
    # the vehicle near the north-east corner, a person walking at it from the west along the wall
    p = np.array([2.2, 0.9])
    walker = person("w", 0.2, 0.9, vx=1.0)
    point, score, cand, scores = best_refuge(p, np.array([2.4, 1.0]), [walker], [AB], _cv, LO, HI, 3.0, 0.2, 1.0)
    assert score > 0.3                       # a place that keeps clear of the person's S_o, with room to spare
    assert point[1] < 0.0                    # across the room from the person's line (y = 0.9)
    assert score > np.median(scores) + 0.2   # and much better than a typical candidate
    assert np.all(np.linalg.norm(cand - p, axis=1) <= 3.0 + 1e-9)  # within reach in the look-ahead
    corner = np.argmin(np.linalg.norm(cand - np.array([2.6, 1.1]), axis=1))
    assert scores[corner] < 0.0              # staying in the corner: the person reaches it


def _with_refuge(cfg: PlannerConfig, **kw: object) -> PlannerConfig:
    """The refuge on, and the scout off: the scout flies instead of the refuge while a person walks at the vehicle
    (test_scout.py)."""
    return cfg.replace(refuge={**cfg.refuge.model_dump(), "enabled": True, **kw}, scout={"enabled": False})


def test_the_planner_flies_to_the_refuge_while_threatened_and_back_to_the_goal_after(small_config, vehicle) -> None:
    pl = Planner(_with_refuge(small_config, lookahead_s=3.0), vehicle, progress=False)
    x = model.hover_state((1.5, 0.9, 1.2))
    goal = (1.5, 0.9, 1.2)  # hovering at the goal; a person walks along y = 0.9 at it from 3 m away
    walker = person("w", -1.5, 0.9, vx=1.0)
    r = pl.solve(x, goal, [walker])
    assert "refuge" in r.message and r.status.fresh
    pl_off = Planner(small_config.replace(refuge={"enabled": False}), vehicle, progress=False)
    r_off = pl_off.solve(x, goal, [walker])
    assert "refuge" not in r_off.message
    # already moving off the walker's line, where without the refuge the plan holds at the goal
    assert r.x_traj[-1, 7] < 0.9 - 0.1 and abs(r_off.x_traj[-1, 7] - 0.9) < 0.05
    gone = person("w", -1.5, 0.9, vx=-1.0)  # walking away: no threat, the goal again
    r2 = pl.solve(x, goal, [gone])
    assert "refuge" not in r2.message


def test_refuge_changes_counts_the_refuges_the_planners_own_notes_name_in_a_flight_log(small_config, vehicle,
                                                                                      tmp_path) -> None:
    from mavp.flightlog import FlightLog
    from tools.refuge_changes import refuge_changes

    pl = Planner(_with_refuge(small_config, lookahead_s=3.0), vehicle, progress=False)
    x, goal = model.hover_state((1.5, 0.9, 1.2)), (1.5, 0.9, 1.2)
    taken = pl.solve(x, goal, [person("w", -1.5, 0.9, vx=1.0)]).message      # the planner's own note
    plain = pl.solve(x, goal, [person("w", -1.5, 0.9, vx=-1.0)]).message
    assert "refuge" in taken and "refuge" not in plain
    far = taken.split("refuge ")[0] + "refuge (-2.00, -1.00) from w"          # the same note, another spot
    # refuge, gone one cycle, refuge, moved > 1 m, no plan (skipped), plain, plain, refuge
    notes = [taken, plain, taken, far, None, plain, plain, taken]
    with FlightLog(tmp_path / "onboard.mcap", "onboard") as log:
        for i, note in enumerate(notes):
            log.record("/onboard/cycle", {"t_s": 0.05 * i, "plan": {"message": note} if note else None})
    c = refuge_changes(tmp_path / "onboard.mcap")
    assert c == {"cycles": 7, "refuge_share": 4 / 7, "starts": 3, "restarts_after_one_cycle": 1, "moves": 1,
                 "moves_over_1m": 1}


def test_clearance_beyond_enough_counts_no_more_so_the_refuge_stays_near_the_goal() -> None:
    p, goal = np.array([1.5, 0.9]), np.array([1.5, 0.9])
    walker = person("w", -1.5, 0.9, vx=1.0)
    far, s_far, _, _ = best_refuge(p, goal, [walker], [AB], _cv, LO, HI, 3.0, 0.2, 1.0)
    near, s_near, cand, scores = best_refuge(p, goal, [walker], [AB], _cv, LO, HI, 3.0, 0.2, 1.0, enough_m=0.6)
    assert s_far > s_near >= 0.6 - 0.025                      # enough, if not the most
    assert np.linalg.norm(near - goal) < np.linalg.norm(far - goal) - 0.5
    ok = scores >= 0.6 - 0.025
    assert np.linalg.norm(near - goal) <= np.linalg.norm(cand[ok] - goal, axis=1).min() + 1e-9


def test_a_workspace_too_narrow_for_the_wall_margin_still_gives_a_refuge_and_a_pillar_is_scored(small_config,
                                                                                               vehicle) -> None:
    from onboard.planner.refuge import candidates
    one = candidates(np.array([0.0, 0.0]), np.array([-2.6, 0.3]), np.array([2.6, -0.3]), 0.25, 3.0)
    assert len(one) > 0 and np.allclose(one[:, 1], 0.0)  # lo > hi in y: the middle line
    far = candidates(np.array([10.0, 0.0]), LO, HI, 0.25, 1.0)
    assert far.shape == (1, 2) and np.allclose(far, [2.6, 0.0])  # nothing in reach: the nearest point
    narrow = small_config.replace(workspace={"min_enu_m": [-3.0, -0.35, 0.0], "max_enu_m": [3.0, 0.35, 2.6]})
    pl = Planner(_with_refuge(narrow), vehicle, progress=False)
    r = pl.solve(model.hover_state((1.5, 0.0, 1.2)), (1.5, 0.0, 1.2), [person("w", -1.5, 0.0, vx=1.0)])
    assert r.status.fresh  # no crash on an empty grid
    from onboard.planner.types import ObstacleEstimate
    walker, here = person("w", -1.5, 0.9, vx=1.0), np.array([1.5, 0.9])
    free = best_refuge(here, here, [walker], [AB], _cv, LO, HI, 3.0, 0.2, 1.0)[0]
    pillar = ObstacleEstimate("pillar", np.r_[free, 1.3], np.zeros(3), np.array([0.3, 0.3, 2.6]), "static")
    moved, score, _, _ = best_refuge(here, here, [walker, pillar], [AB, np.array([0.46, 0.46])], _cv, LO, HI,
                                     3.0, 0.2, 1.0)
    assert score > 0.3 and float(np.linalg.norm((moved - free) / 0.46)) > 1.0 + 0.3  # clear of the pillar


def _cornered(cfg: PlannerConfig, vehicle, periods: int = 100) -> tuple[float, float, list[str]]:
    """Hover near the north-east corner while a person walks diagonally into it from 2.3 m away at 0.6 m/s
    (reflected at the walls, as the planner predicts), closed loop on the one model: (how far the quadrotor
    left the room [m], its least horizontal distance to the person's S_o (beta_o 0.2) [m], the plans' notes)."""
    pl = Planner(cfg, vehicle, progress=False)
    x = model.hover_state((2.88, 1.38, 1.0))
    c, v = np.array([1.2, -0.1]), np.array([0.42, 0.42])
    a_o = float(ellipsoid_axes_from_cuboid(PERSON_SIZE_M, 0.2)[0])  # S_o's horizontal semi-axis
    out, closest, notes = 0.0, np.inf, []
    for _ in range(periods):
        r = pl.solve(x, (2.5, 1.0, 1.0), [person("w", c[0], c[1], v[0], v[1])])
        notes.append(r.message)
        x = model.step(x, r.u0.as_array(), cfg.dt_s)
        c = c + v * cfg.dt_s
        v = np.where(np.abs(c) > [2.75, 1.25], -v, v)  # the footprint meets a wall: back
        out = max(out, float(np.max(np.abs(x[6:8]) - [3.0, 1.5])))
        closest = min(closest, float(np.linalg.norm(x[6:8] - c)) - a_o)
    return out, closest, notes


def test_a_cornered_vehicle_leaves_for_the_refuge_once_the_persons_field_is_scaled_down(vehicle) -> None:
    cfg = _with_refuge(load_planner_config())
    out, closest, notes = _cornered(cfg, vehicle)
    assert out <= 0.0 and closest > 0.3  # it left the corner before the person came: clear, inside the room
    # the flight log's plan notes name the refuge, also on cycles whose plan took a refining iteration
    assert any("refined" in n and "refuge (2.40, -0.85)" in n for n in notes)
    # the refuge with the field at full weight: the plan for the refuge past the person kept turning back,
    # the vehicle stayed cornered and was pushed out of the room into the person's S_o
    out_1, closest_1, _ = _cornered(cfg.replace(refuge={**cfg.refuge.model_dump(), "field_scale": 1.0}), vehicle)
    assert out_1 > 0.05 and closest_1 < 0.0


def test_with_field_scale_wall_m_the_field_is_scaled_only_near_a_side_wall(vehicle) -> None:
    default = load_planner_config().refuge
    assert default.field_scale_wall_m is None and default.field_scale == 0.1  # the default: scaled everywhere
    cfg = _with_refuge(load_planner_config(), field_scale_wall_m=0.6)

    def first_plan(x0: tuple[float, float, float], walker, **refuge_kw: object) -> tuple[str, np.ndarray]:
        r = Planner(_with_refuge(cfg, **refuge_kw), vehicle, progress=False).solve(
            model.hover_state(x0), x0, [walker])
        return r.message, r.x_traj

    # in the open (1.5 m from every side wall): a refuge, and the plan is the one with the field at full weight
    open_x0, at_it = (0.0, 0.0, 1.2), person("w", -2.0, 0.0, vx=1.0)
    note, plan = first_plan(open_x0, at_it)
    assert "refuge" in note
    assert np.array_equal(plan, first_plan(open_x0, at_it, field_scale=1.0)[1])
    assert not np.allclose(plan, first_plan(open_x0, at_it, field_scale_wall_m=None)[1], atol=1e-6)
    # 0.12 m from two walls, a person walking into the corner 1.25 m away: the plan of the field scaled everywhere
    corner_x0, diagonal = (2.88, 1.38, 1.0), person("w", 1.9, 0.6, vx=0.42, vy=0.42)
    note, plan = first_plan(corner_x0, diagonal)
    assert "refuge" in note
    assert np.array_equal(plan, first_plan(corner_x0, diagonal, field_scale_wall_m=None)[1])
    assert not np.allclose(plan, first_plan(corner_x0, diagonal, field_scale=1.0)[1], atol=1e-6)
