"""configs/foxglove/mavp-layout.json uses topics, schemas and fields that our logs actually carry."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from mavp.flightlog import read_records
from mavp.review.scenelog import write_scene_log
from mavp.schema import REPO_ROOT

LAYOUT = REPO_ROOT / "configs" / "foxglove" / "mavp-layout.json"
EXPECTED_SCHEMA = {"/scene": "foxglove.SceneUpdate", "/tf": "foxglove.FrameTransform", "/log": "foxglove.Log",
                   "/scene/status": "mavp.scene.status", "/onboard/cycle": "mavp.onboard.cycle",
                   "/events": "mavp.events"}


def panel_ids(node: Any) -> Iterator[str]:
    if isinstance(node, str):
        yield node
    else:
        yield from panel_ids(node["first"])
        yield from panel_ids(node["second"])


def referenced_paths(layout: dict[str, Any]) -> set[str]:
    """Every topic or message path the panels read: 3D topic keys, plot/state paths, log/raw topics."""
    out: set[str] = set()
    for cfg in layout["configById"].values():
        out |= set(cfg.get("topics", {}))
        out |= {p["value"] for p in cfg.get("paths", [])}
        out |= {cfg[k] for k in ("topicToRender", "topicPath") if cfg.get(k)}
    return out


def field_of(data: Any, dotted: str) -> Any:
    for part in dotted.split("."):
        if not isinstance(data, dict) or part not in data:
            raise KeyError(dotted)
        data = data[part]
    return data


def test_the_layout_tree_and_its_panel_configs_match() -> None:
    layout = json.loads(LAYOUT.read_text())
    ids = list(panel_ids(layout["layout"]))
    assert sorted(ids) == sorted(layout["configById"])
    assert {i.split("!")[0] for i in ids} == {"3D", "Plot", "StateTransitions", "RosOut", "RawMessages"}


@pytest.fixture(scope="module")
def logs(sim_dir: Path, flight: Any, tmp_path_factory: pytest.TempPathFactory) -> list[Path]:
    """The sim's onboard log and, for topics the onboard loop does not log yet, the scene rebuilt from it
    with the same builder (onboard.scene) the loop and the live stream use."""
    scene = tmp_path_factory.mktemp("layout") / "scene.mcap"
    assert write_scene_log(flight, scene) > 10
    return [sim_dir / "onboard.mcap", scene]


def test_every_topic_the_layout_uses_is_logged_with_the_expected_schema_and_fields(logs: list[Path]) -> None:
    layout = json.loads(LAYOUT.read_text())
    paths = referenced_paths(layout)
    schemas: dict[str, str] = {}
    sample: dict[str, list[dict[str, Any]]] = {}
    for path in logs:
        for rec in read_records(path):
            schemas.setdefault(rec.topic, rec.schema)   # the onboard log's own, once it logs the scene
            if rec.data is not None and len(sample.setdefault(rec.topic, [])) < 400:
                sample[rec.topic].append(rec.data)
    topics = set()
    for p in paths:
        topic, _, fld = p.partition(".")
        topics.add(topic)
        assert topic in schemas, f"layout reads {topic}, which no log carries"
        assert schemas[topic] == EXPECTED_SCHEMA[topic], topic
        if fld:   # a JSON field path: present in some record of that topic
            assert any(_has(d, fld) for d in sample[topic]), f"no {topic} record has field {fld}"
    assert {"/scene", "/tf", "/onboard/cycle", "/log"} <= topics


def _has(d: dict[str, Any], dotted: str) -> bool:
    try:
        field_of(d, dotted)
    except KeyError:
        return False
    return True
