"""The planner's configuration is a schema: defaults from the thesis, typos refused by name."""

from __future__ import annotations

import pytest
import yaml

from mavp.schema import ConfigError
from onboard.planner.config import PLANNER_DIR, PlannerConfig, load_planner_config


def test_default_file_carries_the_thesis_table_iii_weights_and_limits() -> None:
    cfg = load_planner_config()
    w = cfg.weights
    assert (w.navigation, w.inputs, w.potential_field, w.swing, w.steering, w.slack) == (
        1.0, 0.01, 1.2, 0.001, 0.05, 1.0e4)
    assert cfg.limits.tilt_max_deg == 15.0 and cfg.limits.climb_rate_max_m_s == 1.0
    assert cfg.obstacles.detection_range_m == 3.5
    assert (cfg.obstacles.buffer_m, cfg.obstacles.expanded_buffer_m) == (0.2, 1.0)
    assert cfg.obstacles.buffer_for("static") == cfg.obstacles.buffer_for("person") == 0.2  # thesis: one beta_o
    # beta_e: the thesis' 1.0 for people (VI-B); static structure, for which it gives none, has its own 0.3
    assert (cfg.obstacles.expanded_for("person"), cfg.obstacles.expanded_for("static")) == (1.0, 0.3)
    assert cfg.workspace.min_enu_m == (-3.0, -1.5, 0.0) and cfg.workspace.max_enu_m == (3.0, 1.5, 2.6)
    assert cfg.horizon == 18 and cfg.dt_s == 0.05
    assert cfg == PlannerConfig()  # the file and the schema defaults say the same


def test_a_misspelled_weight_fails_with_a_message_naming_the_legal_keys(tmp_path) -> None:
    data = yaml.safe_load((PLANNER_DIR / "default.yaml").read_text())
    data["weights"]["potential_feild"] = data["weights"].pop("potential_field")
    bad = tmp_path / "typo.yaml"
    bad.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError) as err:
        load_planner_config(bad)
    msg = str(err.value)
    assert "potential_feild" in msg and "did you mean 'potential_field'" in msg
    for key in ("navigation", "inputs", "potential_field", "swing", "steering", "slack"):
        assert key in msg


def test_an_inverted_workspace_is_refused(tmp_path) -> None:
    bad = tmp_path / "ws.yaml"
    bad.write_text("workspace: {min_enu_m: [1, 0, 0], max_enu_m: [0, 1, 1]}\n")
    with pytest.raises(ConfigError, match="workspace min"):
        load_planner_config(bad)


def test_replace_with_a_partial_section_changes_only_the_keys_it_names() -> None:
    base = load_planner_config()
    changed = base.replace(limits={"tilt_max_deg": 20.0}, horizon=14)
    assert changed.limits.tilt_max_deg == 20.0 and changed.horizon == 14
    assert changed.limits.climb_rate_max_m_s == base.limits.climb_rate_max_m_s
    assert changed.limits.model_dump(exclude={"tilt_max_deg"}) == base.limits.model_dump(exclude={"tilt_max_deg"})
    with pytest.raises(ValueError, match="tilt_max_dg"):
        base.replace(limits={"tilt_max_dg": 20.0})
