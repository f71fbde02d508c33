"""The companion computer's shipped config (deploy/etc/onboard.yaml) is a valid OnboardConfig: every key it
sets exists (unknown keys are refused) and holds a value the schema accepts."""

from __future__ import annotations

from pathlib import Path

import yaml

from onboard.config import OnboardConfig

REPO = Path(__file__).resolve().parents[2]


def test_the_deployed_onboard_config_validates_and_budgets_real_time_solves() -> None:
    raw = yaml.safe_load((REPO / "deploy" / "etc" / "onboard.yaml").read_text())
    assert raw["link_signing_key_hex"] == "<64-hex-digit-key>"   # a placeholder, filled in on the vehicle
    raw["link_signing_key_hex"] = "ab" * 32
    cfg = OnboardConfig(**raw)
    assert not cfg.lockstep and cfg.rate_hz == 20
    assert cfg.planner_budget_s(None) == 0.7 / 20
