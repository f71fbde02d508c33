"""Closed-loop failures seen among many movers, each pinned by its cause.

* a fast large swing cannot be stopped before the swing bound: the QP with the state bounds is infeasible
  ("planner failed 5x" -> hold -> geofence land); the relaxed retry must still give a fresh plan;
* a person's potential field (eq 29) must not push the plan up or down: nothing passes over or under;
* a person walking into a wall is predicted to come back (the room keeps people in).
"""

from __future__ import annotations

import numpy as np
import pytest

from onboard import model
from onboard.model.geometry import ellipsoid_axes_from_cuboid
from onboard.planner.config import PlannerConfig
from onboard.planner.planner import Planner
from onboard.planner.problem import PLANAR_AXIS_M, PlannerProblem
from onboard.planner.rti import RELAXED_NOTE
from onboard.planner.types import ObstacleEstimate, PlanStatus

from .conftest import person

S = model.STATE_NAMES.index


def _with(cfg: PlannerConfig, section: str, **kw: object) -> PlannerConfig:
    return cfg.replace(**{section: {**getattr(cfg, section).model_dump(), **kw}})


def _fast_swing() -> np.ndarray:
    """A 45 deg swing growing at 4 rad/s: with 15 deg of tilt it overshoots the 60 deg bound (eq 35)."""
    x0 = model.hover_state((0.0, 0.0, 1.3), swing_rad=(0.0, np.radians(-45.0)), velocity_m_s=(0.0, 0.5, 0.0))
    x0[S("phi_l_dot_rad_s")] = -4.0
    return x0


def test_a_swing_too_fast_to_stop_inside_its_bound_fails_with_hard_state_bounds(small_config, vehicle) -> None:
    cfg = _with(small_config, "solver", relax_state_bounds=False)
    plan = Planner(cfg, vehicle, progress=False).solve(_fast_swing(), (1.0, 0.0, 1.3))
    assert not plan.status.fresh  # the failure that, five times in a row, made the failsafe hold and land


def test_the_relaxed_retry_plans_through_a_swing_too_fast_to_stop(small_config, vehicle) -> None:
    planner = Planner(small_config, vehicle, progress=False)
    plan = planner.solve(_fast_swing(), (1.0, 0.0, 1.3))
    assert plan.status.fresh and RELAXED_NOTE in plan.message, plan.message
    assert planner.consecutive_failures == 0
    swing = np.abs(plan.x_traj[:, S("phi_l_rad")])
    assert swing.max() > np.radians(small_config.limits.swing_angle_max_deg)  # the overshoot is physics
    assert swing[-1] < swing.max()  # and the plan brings it back


def test_the_relaxed_retry_also_works_through_casadis_qp_interface(small_config, vehicle) -> None:
    cfg = _with(small_config, "solver", qp_backend="casadi")
    plan = Planner(cfg, vehicle, progress=False).solve(_fast_swing(), (1.0, 0.0, 1.3))
    assert plan.status.fresh and RELAXED_NOTE in plan.message, plan.message


def test_a_person_blocks_the_rooms_height_and_a_low_bar_does_not(small_config, vehicle) -> None:
    pr = PlannerProblem(small_config, vehicle)
    b = small_config.obstacles.buffer_m
    assert pr.blocks_height(0.9, float(ellipsoid_axes_from_cuboid([0.5, 0.5, 1.8], b)[2]))
    assert not pr.blocks_height(0.93, float(ellipsoid_axes_from_cuboid([0.04, 3.0, 0.04], b)[2]))  # agile bar
    P = pr.parameters(model.hover_state((0.0, 0.0, 1.0)), (2.0, 0.0, 1.0), (0.0, 0.0, 1.0),
                      [person("p", 1.0, 0.0)]).P
    assert P[pr.layout.slot(0) + 11, 0] == PLANAR_AXIS_M  # S_e's vertical semi-axis
    assert P[pr.layout.slot(0) + 5, 0] == PLANAR_AXIS_M   # S_o: the cylinder around the ellipsoid
    assert P[pr.layout.slot(0) + 8, 0] == PLANAR_AXIS_M   # the cable's S_o too
    ellipsoid = PlannerProblem(_with(small_config, "obstacles", planar_collision=False), vehicle)
    P = ellipsoid.parameters(model.hover_state((0.0, 0.0, 1.0)), (2.0, 0.0, 1.0), (0.0, 0.0, 1.0),
                             [person("p", 1.0, 0.0)]).P
    assert P[pr.layout.slot(0) + 5, 0] < 2.0  # planar_collision off: S_o keeps its ellipsoid


def _height_profiles(cfg: PlannerConfig, vehicle: model.VehicleParams, person_x: float,
                     heights: tuple[float, float], solves: int, pushed_m: float) -> dict[float, np.ndarray]:
    """Hovering at its goal beside a person at x = person_x, at each height: the plan's height profile
    minus the height, after a few receding-horizon solves (so the RTI iterate settles); every plan must
    move away from the person by at least pushed_m."""
    planner = Planner(cfg, vehicle, progress=False)
    dz = {}
    for z in heights:
        planner.reset()
        x = model.hover_state((0.0, 0.0, z))
        for _ in range(solves):
            plan = planner.solve(x, (0.0, 0.0, z), [person("p", person_x, 0.0)])
        assert plan.x_traj[-1, 6] < -pushed_m
        dz[z] = plan.x_traj[:, 8] - z
    return dz


@pytest.mark.parametrize("planar", [True, False])
def test_inside_a_persons_collision_set_the_way_out_is_sideways_only_when_planar(small_config, vehicle,
                                                                               planar: bool) -> None:
    """Hovering 0.5 m beside a person (inside S_o, which reaches 0.63 m), once high and once low: the
    ellipsoid's constraint gradient also points up (above the person's centre) or down (below it), so the
    slackened plan climbs or sinks; the cylinder's only points away, so both plans have the same height
    profile (only the dodge's own coupling remains)."""
    # 5 cm tracking margin: hovering low, the payload hangs 0.13 m above the floor, and the default 10 cm margin's
    # floor row would shape that plan too
    cfg = _with(_with(small_config, "obstacles", planar_collision=planar), "workspace", tracking_margin_m=0.05)
    dz = _height_profiles(cfg, vehicle, person_x=0.5, heights=(1.9, 0.9), solves=5, pushed_m=0.1)
    if planar:
        np.testing.assert_allclose(dz[1.9], dz[0.9], atol=1e-3)
    else:
        assert np.max(dz[1.9] - dz[0.9]) > 0.05


@pytest.mark.parametrize("planar", [True, False])
def test_a_persons_field_moves_the_plan_up_or_down_only_when_not_planar(small_config, vehicle,
                                                                        planar: bool) -> None:
    """Hovering at its goal 1.2 m beside a person, once high (1.8 m) and once low (1.0 m, the payload then
    hangs below the person's centre): eq 29's full gradient lifts the first plan and sinks the second; the
    planar field gives the same height profile at both (only the dodge's own coupling remains)."""
    dz = _height_profiles(_with(small_config, "obstacles", planar_field=planar), vehicle, person_x=1.2,
                          heights=(1.8, 1.0), solves=10, pushed_m=0.05)
    if planar:
        np.testing.assert_allclose(dz[1.8], dz[1.0], atol=1e-3)
    else:
        assert dz[1.8][-1] > 0.03 and dz[1.0][-1] < -0.03


def test_a_person_walking_into_a_wall_is_predicted_to_come_back(small_config, vehicle) -> None:
    pr = PlannerProblem(small_config, vehicle)
    t = np.arange(pr.N + 1) * pr.dt
    ob = ObstacleEstimate("p", np.array([2.5, 0.0, 0.9]), np.array([1.0, 0.0, 0.0]), np.array([0.5, 0.5, 1.8]))
    c = pr.predict(ob, t)
    wall = small_config.workspace.max_enu_m[0] - 0.25  # where its footprint touches the wall
    assert np.max(c[0]) <= wall + 1e-12
    np.testing.assert_allclose(c[0, -1], wall - (2.5 + t[-1] - wall))  # elastic reflection
    far = ObstacleEstimate("q", np.array([0.0, 0.0, 0.9]), np.array([0.5, 0.2, 0.0]), np.array([0.5, 0.5, 1.8]))
    np.testing.assert_allclose(pr.predict(far, t), far.center_enu_m[:, None] + far.vel_enu_m_s[:, None] * t)
    straight = PlannerProblem(_with(small_config, "obstacles", reflect_at_walls=False), vehicle)
    assert straight.predict(ob, t)[0, -1] > small_config.workspace.max_enu_m[0]  # the thesis' prediction


def test_a_track_coasting_past_the_wall_is_predicted_back_from_the_wall(small_config, vehicle) -> None:
    # the people tracker coasts ~0.1 s on the old velocity when a person turns back (8 movers, mismatch, seed
    # 10: 2.78-2.82 m against the footprint's 2.75 m, still +0.73 m/s): at the wall, coming back; a centre
    # beyond the workspace itself (a pole in a wall) is predicted as measured
    pr = PlannerProblem(small_config, vehicle)
    t = np.arange(pr.N + 1) * pr.dt
    wall = small_config.workspace.max_enu_m[0] - 0.25
    size = np.array([0.5, 0.5, 1.8])
    past = ObstacleEstimate("p", np.array([wall + 0.05, 0.0, 0.9]), np.array([0.73, 0.0, 0.0]), size)
    c = pr.predict(past, t)
    np.testing.assert_allclose(c[0], wall - 0.73 * t)                  # back from the wall at once
    outside = ObstacleEstimate("q", np.array([small_config.workspace.max_enu_m[0] + 0.1, 0.0, 0.9]),
                               np.array([0.5, 0.0, 0.0]), size)
    np.testing.assert_allclose(pr.predict(outside, t)[0], outside.center_enu_m[0] + 0.5 * t)


def test_a_fresh_plan_follows_from_a_state_where_the_old_planner_failed(small_config, vehicle) -> None:
    """The state of a logged 'planner failed' cycle (many movers, mismatched plant): swinging 36/40 deg."""
    x0 = model.hover_state((-1.76, -1.28, 2.38), swing_rad=tuple(np.radians([-36.2, -39.7])),
                           velocity_m_s=(0.04, 0.51, 0.02))
    x0[S("theta_l_dot_rad_s")], x0[S("phi_l_dot_rad_s")] = -0.58, -3.6
    plan = Planner(small_config, vehicle, progress=False).solve(x0, (2.5, 1.0, 1.0))
    assert plan.status in (PlanStatus.ITERATE, PlanStatus.CONVERGED), plan.message


def test_the_wall_field_holds_a_plan_off_a_side_wall_only_when_on_and_a_person_is_about(small_config,
                                                                                       vehicle) -> None:
    """A goal 0.1 m from the y = +1.5 wall: with the field (reach 0.4 m) and a person in range the plan stops
    short of it; with the field but only static structure about, it does not (the slalom's gaps are there)."""
    goal = (0.0, 1.4, 1.2)
    far_person = person("walker", -2.5, -1.2)
    far_box = ObstacleEstimate("box", np.array([-2.5, -1.2, 0.5]), np.zeros(3), np.ones(3), "static")
    end_y = {}
    for w, ob in ((0.0, far_person), (2.0, far_person), (2.0, far_box)):
        cfg = small_config.replace(weights={**small_config.weights.model_dump(), "wall_field": w})
        planner, x = Planner(cfg, vehicle, progress=False), model.hover_state((0.0, 0.6, 1.2))
        for _ in range(80):
            x = model.step(x, planner.solve(x, goal, [ob]).u0.as_array(), cfg.dt_s, "rk2", vehicle)
        end_y[(w, ob.kind)] = float(x[7])
    assert abs(end_y[(0.0, "person")] - 1.4) < 0.05
    assert end_y[(2.0, "person")] < 1.4 - 0.05
    assert abs(end_y[(2.0, "static")] - 1.4) < 0.05


def test_a_walking_persons_collision_set_widens_along_the_horizon_a_standing_ones_does_not(small_config,
                                                                                           vehicle) -> None:
    # soak: 7 of 8 contacts followed a walker's turn that constant-velocity prediction could not foresee
    cfg = _with(small_config, "obstacles", moving_growth_m_s=0.6, moving_growth_cap_m=0.3)  # off by default
    pr = PlannerProblem(cfg, vehicle)
    oc, x0 = cfg.obstacles, model.hover_state((-1.5, 0.0, 1.0))
    walking, standing = person("a", 0.0, 1.0, vx=0.8), person("b", 0.0, -1.0)
    sp = pr.parameters(x0, (2.0, 0.0, 1.0), (-1.5, 0.0, 1.0), [walking, standing])
    t = np.arange(pr.N + 1) * cfg.dt_s
    base = ellipsoid_axes_from_cuboid(walking.size_m, oc.buffer_for("person"))
    cable = ellipsoid_axes_from_cuboid(walking.size_m, oc.cable_buffer_m)
    grow = np.minimum(oc.moving_growth_m_s * t, oc.moving_growth_cap_m)
    a, b = pr.layout.slot(0), pr.layout.slot(1)  # slots in name order
    for i in range(2):  # horizontal semi-axes of S_o and of the cable's S_o
        np.testing.assert_allclose(sp.P[a + 3 + i], base[i] + grow)
        np.testing.assert_allclose(sp.P[a + 6 + i], cable[i] + grow)
        np.testing.assert_allclose(sp.P[b + 3 + i], base[i])
    assert sp.P[a + 3, 0] == base[0]                                    # stage 0: the measured state's check
    assert sp.P[a + 3, -1] == pytest.approx(base[0] + oc.moving_growth_cap_m)  # capped (0.9 s x 0.6 > 0.3)


def test_a_persons_sets_widen_by_the_distance_that_cancels_the_closing_speed(small_config, vehicle) -> None:
    # two people, 150 s: the vehicle at 1.7 m/s and a walker coming at it were 2.6 m apart when the walker
    # entered the 0.9 s horizon; full braking then swung the payload to 0.1 m from S_o (docs/evaluation.md)
    cfg = _with(small_config, "obstacles", closing_field_cap_m=1.0, closing_collision_cap_m=0.1)  # off by default
    pr = PlannerProblem(cfg, vehicle)
    oc = cfg.obstacles
    x0 = model.hover_state((-1.5, 0.0, 1.0), velocity_m_s=(1.2, 0.0, 0.0))
    ahead, behind = person("a", 0.5, 0.0, vx=-0.5), person("b", -3.0, 0.0, vx=0.3)  # closing 1.7 / parting 0.9 m/s
    sp = pr.parameters(x0, (2.0, 0.0, 1.0), (-1.5, 0.0, 1.0), [ahead, behind])
    decel = vehicle.gravity_m_s2 * np.tan(np.radians(cfg.limits.tilt_max_deg))
    d = 1.7**2 / (2 * decel)  # 0.55 m
    assert pr.closing_distance_m(x0, ahead) == pytest.approx(d)
    assert pr.closing_distance_m(x0, behind) == 0.0
    a, b = pr.layout.slot(0), pr.layout.slot(1)
    s_o = ellipsoid_axes_from_cuboid(ahead.size_m, oc.buffer_for("person"))
    s_e = ellipsoid_axes_from_cuboid(ahead.size_m, oc.expanded_for("person"))
    cable = ellipsoid_axes_from_cuboid(ahead.size_m, oc.cable_buffer_m)
    for i in range(2):  # horizontal semi-axes, at every stage
        np.testing.assert_allclose(sp.P[a + 9 + i], s_e[i] + d)     # S_e: the whole distance (under its cap)
        np.testing.assert_allclose(sp.P[a + 3 + i], s_o[i] + 0.1)   # S_o: capped
        np.testing.assert_allclose(sp.P[a + 6 + i], cable[i] + 0.1)
        np.testing.assert_allclose(sp.P[b + 9 + i], s_e[i])         # parting: unchanged
        np.testing.assert_allclose(sp.P[b + 3 + i], s_o[i])
    assert sp.P[a + 11, 0] == PLANAR_AXIS_M                          # the vertical axis stays planar
    off = PlannerProblem(small_config, vehicle).parameters(x0, (2.0, 0.0, 1.0), (-1.5, 0.0, 1.0), [ahead, behind])
    np.testing.assert_allclose(off.P[a + 9], s_e[0])                 # the default: the thesis' sets
    # a person standing still: the vehicle's own speed closes on them; static structure never widens
    standing, pole = person("a", 0.5, 0.0), ObstacleEstimate("pole", np.array([0.5, 0.0, 1.3]), np.zeros(3),
                                                            np.array([0.1, 0.1, 2.6]), "static")
    for ob, widened in ((standing, 1.2**2 / (2 * decel)), (pole, 0.0)):
        sp = pr.parameters(x0, (2.0, 0.0, 1.0), (-1.5, 0.0, 1.0), [ob])
        base = ellipsoid_axes_from_cuboid(ob.size_m, oc.expanded_for(ob.kind))[0]
        assert sp.P[a + 9, -1] == pytest.approx(base + widened)


WALKER = person("a", 0.0, 1.0, vx=0.5)
POLE = ObstacleEstimate("pole", np.array([0.0, -1.0, 1.3]), np.zeros(3), np.array([0.1, 0.1, 2.6]), "static")


def _horizontal_axes(cfg: PlannerConfig, vehicle: model.VehicleParams, first: int) -> list[np.ndarray]:
    """Stage 0's horizontal semi-axes of the walker's and the pole's slots: first = 3 for S_o, 9 for S_e."""
    pr = PlannerProblem(cfg, vehicle)
    sp = pr.parameters(model.hover_state((-1.5, 0.0, 1.0)), (2.0, 0.0, 1.0), (-1.5, 0.0, 1.0), [WALKER, POLE])
    assert sp.used == ("a", "pole")
    return [sp.P[pr.layout.slot(j) + first:pr.layout.slot(j) + first + 2, 0] for j in range(2)]


def test_people_and_static_structure_get_their_own_collision_buffers(small_config, vehicle) -> None:
    own = _horizontal_axes(_with(small_config, "obstacles", person_buffer_m=0.35, static_buffer_m=0.12), vehicle, 3)
    for axes, ob, beta in zip(own, (WALKER, POLE), (0.35, 0.12), strict=True):
        np.testing.assert_allclose(axes, ellipsoid_axes_from_cuboid(ob.size_m, beta)[:2])
    thesis = _horizontal_axes(_with(small_config, "obstacles", person_buffer_m=None, static_buffer_m=None), vehicle, 3)
    for axes, ob in zip(thesis, (WALKER, POLE), strict=True):  # null: the thesis' single beta_o for both
        np.testing.assert_allclose(axes, ellipsoid_axes_from_cuboid(ob.size_m, small_config.obstacles.buffer_m)[:2])


def test_static_structure_has_its_own_potential_field_ellipsoid(small_config, vehicle) -> None:
    own = _horizontal_axes(_with(small_config, "obstacles", expanded_buffer_m=1.0, static_expanded_buffer_m=0.3),
                           vehicle, 9)  # S_e's horizontal semi-axes (its vertical one is planar for both)
    for axes, ob, beta_e in zip(own, (WALKER, POLE), (1.0, 0.3), strict=True):
        np.testing.assert_allclose(axes, ellipsoid_axes_from_cuboid(ob.size_m, beta_e)[:2])
    same = _horizontal_axes(_with(small_config, "obstacles", static_expanded_buffer_m=None), vehicle, 9)
    np.testing.assert_allclose(same[1],  # null: expanded_buffer_m for every kind
                               ellipsoid_axes_from_cuboid(POLE.size_m, small_config.obstacles.expanded_buffer_m)[:2])
