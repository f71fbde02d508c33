"""Hostile configuration files: every loader (bridge, vehicle, onboard, planner, estimator) raises nothing
but :class:`mavp.schema.ConfigError` on random text, on random YAML and on the shipped/default configs
with leaves replaced, deleted or added; and a config that does load validates again from its own dump."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pydantic import BaseModel

from mavp.schema import CONFIG_DIR, ConfigError, load_model, load_yaml
from onboard.config import OnboardConfig, load_onboard_config
from onboard.estimation.config import EstimatorConfig, load_estimator_config
from onboard.model.params import VehicleParams, load_vehicle
from onboard.planner.config import PlannerConfig, load_planner_config
from sim_bridge.config import BridgeConfig

FAST = settings(max_examples=60, deadline=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])


def _load_bridge(path: Path) -> BridgeConfig:
    return load_yaml(BridgeConfig, path)


LOADERS: dict[str, tuple[type[BaseModel], Callable[[Path], BaseModel], dict[str, Any]]] = {
    "bridge": (BridgeConfig, _load_bridge, BridgeConfig().model_dump(mode="json")),
    "vehicle": (VehicleParams, load_vehicle, yaml.safe_load((CONFIG_DIR / "vehicles/bebop2.yaml").read_text())),
    "onboard": (OnboardConfig, load_onboard_config, OnboardConfig().model_dump(mode="json")),
    "planner": (PlannerConfig, load_planner_config, yaml.safe_load((CONFIG_DIR / "planner/default.yaml").read_text())),
    "estimator": (EstimatorConfig, load_estimator_config,
                  yaml.safe_load((CONFIG_DIR / "estimator/default.yaml").read_text())),
}
NAMES = sorted(LOADERS)

leaves = st.one_of(st.none(), st.booleans(), st.integers(-(10**30), 10**30), st.floats(),
                   st.sampled_from([math.nan, math.inf, -math.inf, -1, 0, 1e308, "", "x" * 300, "bebop2",
                                    "tcp/127.0.0.1:7447", "../../etc/passwd", "GUIDED"]),
                   st.text(max_size=20))
values = st.recursive(leaves, lambda inner: st.one_of(
    st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=10), inner, max_size=4)), max_leaves=12)


@pytest.fixture(scope="module")
def cfg_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    # pytest's own temporary tree (pruned to the last three sessions), not a stray directory in /tmp per run
    return tmp_path_factory.mktemp("fuzz-cfg") / "config.yaml"


def only_config_errors(name: str, path: Path) -> BaseModel | None:
    model, loader, _ = LOADERS[name]
    try:
        cfg = loader(path)
    except ConfigError:
        return None
    again = load_model(model, cfg.model_dump(), "its own dump")   # what loads, reloads
    assert again == cfg
    return cfg


def paths_of(tree: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [prefix]
    if isinstance(tree, dict):
        for k, v in tree.items():
            out += paths_of(v, (*prefix, k))
    elif isinstance(tree, list):
        for i, v in enumerate(tree):
            out += paths_of(v, (*prefix, i))
    return out


@st.composite
def mutated_config(draw: st.DrawFn, base: dict[str, Any]) -> Any:
    tree = yaml.safe_load(yaml.safe_dump(base))    # a deep copy
    for _ in range(draw(st.integers(1, 4))):
        path = draw(st.sampled_from(paths_of(tree)))
        if not path:
            if draw(st.integers(0, 9)) == 0:
                tree = draw(values)
            continue
        parent = tree
        for k in path[:-1]:
            parent = parent[k]
        op = draw(st.sampled_from(["replace", "delete", "add"]))
        if op == "replace":
            parent[path[-1]] = draw(values)
        elif op == "delete":
            del parent[path[-1]]
        elif isinstance(parent, dict):
            parent[draw(st.text(max_size=10))] = draw(values)
        else:
            parent.append(draw(values))
        if not isinstance(tree, dict | list):
            break
    return tree


@FAST
@given(st.sampled_from(NAMES), st.text(max_size=300))
def test_random_text_loads_or_raises_config_error_only(cfg_file, name, text):
    cfg_file.write_text(text)
    only_config_errors(name, cfg_file)


@FAST
@given(st.sampled_from(NAMES), values)
def test_random_yaml_loads_or_raises_config_error_only(cfg_file, name, tree):
    cfg_file.write_text(yaml.safe_dump(tree))
    only_config_errors(name, cfg_file)


@pytest.mark.parametrize("name", NAMES)
def test_mutated_real_configs_load_or_raise_config_error_only(cfg_file, name):
    @FAST
    @given(mutated_config(LOADERS[name][2]))
    def check(tree: Any) -> None:
        cfg_file.write_text(yaml.safe_dump(tree))
        only_config_errors(name, cfg_file)

    check()


@pytest.mark.parametrize("name", NAMES)
def test_the_unmutated_base_configs_load(cfg_file, name):
    cfg_file.write_text(yaml.safe_dump(LOADERS[name][2]))
    assert only_config_errors(name, cfg_file) is not None


@FAST
@given(st.sampled_from(NAMES), st.binary(max_size=200))
def test_random_bytes_not_utf8_load_or_raise_config_error_only(cfg_file, name, data):
    cfg_file.write_bytes(data)
    only_config_errors(name, cfg_file)


@pytest.mark.parametrize("name", NAMES)
def test_a_directory_or_a_missing_file_is_a_config_error(cfg_file, name):
    for path in (cfg_file.parent, cfg_file.parent / "missing.yaml"):
        with pytest.raises(ConfigError):
            LOADERS[name][1](path)
