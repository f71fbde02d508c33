"""The Foxglove scene (onboard.scene): entities, the planner's ellipsoid shells, the logged topics."""

from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from mavp.flightlog import FlightLog, read_records
from onboard.model import hover_state, payload_position
from onboard.model.geometry import quadric
from onboard.planner.types import ObstacleEstimate
from onboard.scene import Person, SceneLogger, SceneState, log_scene, scene_entities, scene_update

PEOPLE = (Person("alice", (1.0, 0.5, 0.9), (0.5, 0.5, 1.8)), Person("bob", (-1.0, -0.5, 0.85), (0.6, 0.4, 1.7)))


def full_scene() -> SceneState:
    plan_q = tuple((0.1 * k, 0.0, 1.0) for k in range(19))
    plan_l = tuple((0.1 * k, 0.0, 0.23) for k in range(19))
    return SceneState((0.0, 0.0, 1.0), (0.0, 0.0, 0.23), (1.0, 0.0, 0.0, 0.0), PEOPLE, plan_q, plan_l,
                      (1.5, 0.0, 1.9))


def test_the_scene_has_vehicle_payload_cable_plans_goal_and_three_entities_per_person() -> None:
    ents = {e.id: e for e in scene_entities(full_scene())}
    assert set(ents) == {"quadrotor", "payload", "cable", "plan/quadrotor", "plan/payload", "goal",
                         "alice", "alice/S_o", "alice/S_e", "bob", "bob/S_o", "bob/S_e"}
    assert len(ents["plan/quadrotor"].shapes[0].points_enu_m) == 19          # N + 1 predicted positions
    assert ents["cable"].shapes[0].points_enu_m == ((0.0, 0.0, 1.0), (0.0, 0.0, 0.23))
    assert len(scene_entities(full_scene(), workspace_enu_m=((-3, -1.5, 0), (3, 1.5, 2.6)))) == 13
    scene_update(list(ents.values()), 1_000_000_000)   # every shape converts to a Foxglove primitive


@pytest.mark.parametrize("shell, beta", [("S_o", 0.2), ("S_e", 1.0)])
def test_shell_diameters_are_twice_sqrt3_over_2_times_the_cuboid_plus_beta(shell: str, beta: float) -> None:
    ents = {e.id: e for e in scene_entities(full_scene(), beta_o_m=0.2, beta_e_m=1.0)}
    for p in PEOPLE:
        sphere = ents[f"{p.name}/{shell}"].shapes[0]
        assert sphere.kind == "sphere" and sphere.center_enu_m == p.center_enu_m
        want = [2.0 * (math.sqrt(3.0) / 2.0 * s + beta) for s in p.size_m]
        assert sphere.size_m == pytest.approx(want, rel=1e-12)


def test_static_structure_is_drawn_with_its_own_buffers_as_the_planner_uses_them() -> None:
    from onboard.planner.config import load_planner_config

    pole = Person("pole", (0.0, 0.0, 1.3), (0.1, 0.1, 2.6), kind="static")
    s = SceneState(people=(PEOPLE[0], pole))
    cfg = load_planner_config().replace(obstacles={"person_buffer_m": 0.35})  # people.yaml's buffer
    oc, logger = cfg.obstacles, SceneLogger(None, cfg)
    assert (logger.beta_o_m, logger.beta_e_m) == (0.35, 1.0) and logger.static_betas_m == (0.2, 0.3)
    ents = {e.id: e for e in scene_entities(s, logger.beta_o_m, logger.beta_e_m,
                                            static_betas_m=logger.static_betas_m)}
    for p, shell, beta in ((pole, "S_e", oc.expanded_for("static")), (pole, "S_o", oc.buffer_for("static")),
                           (PEOPLE[0], "S_e", oc.expanded_for("person")), (PEOPLE[0], "S_o", 0.35)):
        want = [2.0 * (math.sqrt(3.0) / 2.0 * v + beta) for v in p.size_m]
        assert ents[f"{p.name}/{shell}"].shapes[0].size_m == pytest.approx(want, rel=1e-12), (p.name, shell)


def test_the_unbuffered_ellipsoid_passes_through_the_cuboid_corners() -> None:
    """With beta = 0 the shell is the ellipsoid through the cuboid's 8 corners (article II-C)."""
    p = PEOPLE[1]
    sphere = {e.id: e for e in scene_entities(full_scene(), beta_o_m=0.0)}[f"{p.name}/S_o"].shapes[0]
    axes = np.asarray(sphere.size_m) / 2
    for sx in (-1, 1):
        for sy in (-1, 1):
            for sz in (-1, 1):
                corner = np.asarray(p.center_enu_m) + np.array([sx, sy, sz]) * np.asarray(p.size_m) / 2
                assert float(quadric(corner, p.center_enu_m, axes)) == pytest.approx(0.0, abs=1e-12)


def test_log_scene_writes_scene_tf_and_status_on_fixed_topics(tmp_path: Path) -> None:
    x = hover_state((0.0, 0.0, 1.5), swing_rad=(0.2, -0.1))
    traj = np.tile(x, (19, 1))
    plan = SimpleNamespace(x_traj=traj, payload_traj=np.tile(payload_position(x), (19, 1)))
    person = ObstacleEstimate("p1", np.array([1.0, 0.0, 0.9]), np.zeros(3), np.array([0.5, 0.5, 1.8]))
    goal = np.array([1.5, 0.0, 1.9])
    with FlightLog(tmp_path / "scene.mcap", "onboard") as log:
        log_scene(log, 3.0, x, plan, [person], goal)
    recs = {r.topic: r for r in read_records(tmp_path / "scene.mcap")}
    assert recs["/scene"].schema == "foxglove.SceneUpdate"
    assert recs["/tf"].schema == "foxglove.FrameTransform"
    st = recs["/scene/status"].data
    assert st is not None and st["t_s"] == 3.0
    assert st["goal_distance_m"] == pytest.approx(float(np.linalg.norm(x[6:9] - goal)))
    # quadrotor at x = 0 faces the cuboid's face x = 0.75 (y, z inside): 0.75 m minus r_q = 0.15 m
    assert st["clearance_m"]["quad"] == pytest.approx(0.75 - 0.15)
    assert st["nearest_person"] == "p1"


def test_the_scene_logger_writes_at_10_hz_from_a_20_hz_loop(tmp_path: Path) -> None:
    with FlightLog(tmp_path / "scene.mcap", "onboard") as log:
        sl = SceneLogger(log, rate_hz=10.0)
        est = SimpleNamespace(x=hover_state((0.0, 0.0, 1.0)))
        for k in range(40):
            sl(0.05 * k, est, None, [], None)
    assert sl.written == 20
    assert sum(r.topic == "/scene" for r in read_records(tmp_path / "scene.mcap")) == 20
