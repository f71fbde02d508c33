"""The ground config schema, the mocap -> ENU frame transform and the body-name map."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from groundstation.config import BodyMap, FrameTransformConfig, GroundConfig
from groundstation.frames import BodyMapper, FrameError, FrameTransform, RawBody
from mavp.schema import CONFIG_DIR, ConfigError, load_yaml

EXAMPLES = sorted((CONFIG_DIR / "ground").glob("*.yaml"))


def quat_rotate(q: tuple[float, ...], v: np.ndarray) -> np.ndarray:
    w, x, y, z = q
    r = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                  [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                  [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
    return r @ v


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_every_example_ground_config_loads(path: Path) -> None:
    cfg = load_yaml(GroundConfig, path)
    assert cfg.vehicle


def test_there_is_a_documented_example_config() -> None:
    assert any(p.name == "example.yaml" for p in EXAMPLES)


def test_a_misspelled_key_is_refused_with_the_legal_keys_listed(tmp_path: Path) -> None:
    bad = tmp_path / "g.yaml"
    bad.write_text("vehicle: v1\nmocap:\n  kind: vicon\n  hostnme: mocap-server.local\n")
    with pytest.raises(ConfigError, match=r"hostnme.*did you mean 'hostname'"):
        load_yaml(GroundConfig, bad)


def test_a_goal_program_is_chosen_by_kind_and_checks_its_own_keys(tmp_path: Path) -> None:
    cfg = GroundConfig.model_validate({"goal": {"kind": "ellipse", "period_s": 6.0}})
    assert cfg.goal.kind == "ellipse" and cfg.goal.semi_axes_m == (1.6, 0.4)
    with pytest.raises(ValueError, match="tolerance_m"):
        GroundConfig.model_validate({"goal": {"kind": "ellipse", "tolerance_m": 0.1}})
    with pytest.raises(ValueError, match="log_path"):
        GroundConfig.model_validate({"mocap": {"kind": "replay"}})


def test_people_default_to_the_simulators_person_size() -> None:
    from sim_bridge.world import PERSON_SIZE_M

    cfg = GroundConfig.model_validate({"obstacles": [{"name": "alice"}]})
    assert cfg.obstacles[0].size_m == PERSON_SIZE_M and cfg.obstacles[0].kind == "person"
    with pytest.raises(ValueError, match="reserved"):
        GroundConfig.model_validate({"obstacles": [{"name": "vehicle"}]})


def test_y_up_maps_the_mocap_up_axis_to_enu_up_and_keeps_handedness() -> None:
    t = FrameTransform(FrameTransformConfig(rotation="y_up", translation_m=(0.5, 0.0, 0.0)))
    # a point 2 m up (mocap +Y) and 1 m along mocap +Z, which is ENU -y
    assert np.allclose(t.position((0.0, 2.0, 1.0)), (0.5, -1.0, 2.0))
    assert np.isclose(np.linalg.det(t.r_enu_mocap), 1.0)


def test_a_body_yawed_in_a_y_up_system_is_yawed_about_enu_up() -> None:
    """Motive's yaw is about +Y (up); with body axes defined parallel to the mocap world, the body's
    nose (mocap +X) after a yaw of +30 deg about up must point 30 deg left of ENU +x, about ENU +z."""
    t = FrameTransform(FrameTransformConfig(rotation="y_up"))
    a = math.radians(30.0)
    q_mocap = (math.cos(a / 2), 0.0, math.sin(a / 2), 0.0)   # +30 deg about mocap +Y
    q = t.orientation(q_mocap)
    assert np.allclose(quat_rotate(q, np.array([1.0, 0.0, 0.0])), (math.cos(a), math.sin(a), 0.0), atol=1e-9)
    assert np.allclose(quat_rotate(q, np.array([0.0, 0.0, 1.0])), (0.0, 0.0, 1.0), atol=1e-9)
    assert np.isclose(q[0], math.cos(a / 2)) and np.isclose(q[3], math.sin(a / 2))


def test_a_matrix_that_is_not_a_rotation_is_refused() -> None:
    with pytest.raises(FrameError, match="proper rotation"):
        FrameTransform(FrameTransformConfig(matrix=((1, 0, 0), (0, 1, 0), (0, 0, -1))))


def test_the_body_map_names_vehicle_and_payload_renames_and_ignores() -> None:
    m = BodyMapper(BodyMap(vehicle="bebop", payload="load", rename={"helmet1": "alice"}, ignore=("wand",)))
    raw = [RawBody("bebop", 1.0, 7, (0.0, 0.0, 1.0), (1.0, 0.0, 0.0, 0.0)),
           RawBody("load", 1.0, 7, (0.0, 0.0, 0.2), (1.0, 0.0, 0.0, 0.0)),
           RawBody("helmet1", 1.0, 7, (1.0, 1.0, 1.7), (1.0, 0.0, 0.0, 0.0)),
           RawBody("bob", 1.0, 7, (2.0, 1.0, 1.7), None),
           RawBody("wand", 1.0, 7, (0.0, 0.0, 0.0), None),
           RawBody("vehicle", 1.0, 7, (9.0, 9.0, 9.0), None)]   # someone else's body named like ours
    poses = m.map_all(raw)
    assert [p.body for p in poses] == ["vehicle", "payload", "alice", "bob"]
    assert poses[1].q_wxyz_body_to_enu is None   # a payload marker has no orientation
    assert m.dropped_ignored == 2


def test_an_occluded_body_with_nan_is_dropped_and_counted_not_published() -> None:
    m = BodyMapper()
    out = m.map_all([RawBody("vehicle", 1.0, 1, (math.nan, 0.0, 1.0), (1.0, 0.0, 0.0, 0.0)),
                     RawBody("bad name!", 1.0, 1, (0.0, 0.0, 1.0), None),
                     RawBody("payload", 1.0, 1, (0.0, 0.0, 0.3), None)])
    assert [p.body for p in out] == ["payload"]
    assert m.dropped_invalid == 2
