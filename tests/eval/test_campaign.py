"""Campaign files expand into the runs the thesis' studies need; the realism preset really mismatches."""

from __future__ import annotations

import glob
from pathlib import Path

import numpy as np
import pytest

from mavp.eval.campaign import Campaign, expand, load_campaign
from mavp.eval.realism import mismatch_fidelity
from mavp.schema import CONFIG_DIR, ConfigError, load_model
from mavp.sim.scenario import load_scenario, resolve_scenario


def test_every_campaign_file_loads_and_expands() -> None:
    files = sorted(glob.glob(str(CONFIG_DIR / "campaigns" / "*.yaml")))
    assert len(files) >= 8
    for f in files:
        camp, path = load_campaign(f)
        assert expand(camp, path), f


def test_head_on_sweeps_horizon_and_steering_keeping_other_planner_defaults() -> None:
    camp, path = load_campaign("head_on")
    runs = expand(camp, path)
    assert len(runs) == 5 * 2 * 2 * 16
    r = next(r for r in runs if r.case == "N=10,steering=True" and r.variant == "mismatch")
    assert r.scenario.planner["horizon"] == 10
    assert r.scenario.planner["steering"]["enabled"] is True
    assert r.scenario.planner["steering"]["directions"] == 8   # the section's other keys kept (n_d = 8)


def test_one_at_a_time_varies_each_axis_alone() -> None:
    camp, path = load_campaign("robustness")
    cases = {r.case for r in expand(camp, path)}
    assert len(cases) == 5 + 3
    assert "dt_s=0.25,lag_s=0" in cases and "dt_s=0.05,lag_s=0.15" in cases
    r = next(r for r in expand(camp, path) if r.case == "dt_s=0.2,lag_s=0" and r.variant == "nominal")
    assert r.scenario.rate_hz == 5.0 and r.scenario.fidelity.actuation_lag_s == 0.0


def test_a_lag_axis_overrides_the_mismatch_preset_lag() -> None:
    camp, path = load_campaign("robustness")
    r = next(r for r in expand(camp, path) if r.case == "dt_s=0.05,lag_s=0.15" and r.variant == "mismatch")
    assert r.scenario.fidelity.actuation_lag_s == 0.15
    assert r.scenario.fidelity.payload_mass_scale in (0.8, 1.2)


def test_mismatch_preset_applies_the_full_parameter_error_with_a_seeded_sign() -> None:
    draws = [mismatch_fidelity(s) for s in range(32)]
    scales = {(round(f["payload_mass_scale"], 6), round(f["cable_length_scale"], 6)) for f in draws}
    assert {m for m, _ in scales} == {0.8, 1.2} and {c for _, c in scales} == {0.95, 1.05}
    f = mismatch_fidelity(3)
    assert f == mismatch_fidelity(3)
    assert np.hypot(*f["wind_mean_enu_m_s"][:2]) == pytest.approx(0.3)
    assert f["actuation_lag_s"] == 0.05 and f["mocap"]["dropout_probability"] == 0.02


def test_a_misspelled_campaign_key_fails_listing_the_legal_ones(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="legal keys"):
        load_model(Campaign, {"name": "x", "study": "V-C", "scenario": "simple_task", "seedz": 3})
    with pytest.raises(ConfigError, match="exactly one of"):
        load_model(Campaign, {"name": "x", "study": "V-C", "scenario": "simple_task",
                              "axes": [{"name": "a", "values": [1]}]})


def test_random_movers_are_seeded_keep_clear_of_start_and_goal_and_respect_the_speed_cap() -> None:
    sc = load_scenario("many_movers")
    a, b = resolve_scenario(sc, 5), resolve_scenario(sc, 5)
    assert a.scenario.obstacles == b.scenario.obstacles
    assert a.scenario.obstacles != resolve_scenario(sc, 6).scenario.obstacles
    assert len(a.scenario.obstacles) == 8
    for o in a.scenario.obstacles:
        assert o.position_m is not None
        p = np.array(o.position_m[:2])
        assert np.linalg.norm(p - np.array(sc.start_enu_m[:2])) >= 1.0
        assert np.linalg.norm(p - np.array([2.5, 1.0])) >= 1.0
        assert np.linalg.norm(o.velocity_m_s) <= 1.0 + 1e-12
        assert o.position_m[2] == pytest.approx(0.9)   # standing on the floor


def test_initial_swing_is_below_the_limit_and_seeded() -> None:
    sc = load_scenario("head_on")
    swings = [resolve_scenario(sc, s).initial_swing_rad for s in range(50)]
    arr = np.array(swings)
    assert np.all(np.abs(arr) < np.radians(10.0))
    assert np.abs(arr).max() > np.radians(7.0)   # the draws use the range, not a sliver of it


def test_the_mismatch_variant_tells_the_onboard_the_nominal_lag_only() -> None:
    camp, path = load_campaign("robustness")
    runs = expand(camp, path)
    mm = next(r for r in runs if r.case == "dt_s=0.05,lag_s=0.15" and r.variant == "mismatch")
    nom = next(r for r in runs if r.case == "dt_s=0.05,lag_s=0.15" and r.variant == "nominal")
    assert mm.scenario.onboard == {"actuation_lag_s": 0.05}   # the preset's 50 ms, not the swept 0.15 s
    assert nom.scenario.onboard == {}                          # the thesis' study: lag unknown to the planner


def test_a_scenario_may_not_set_the_onboard_keys_mavp_sim_owns() -> None:
    from mavp.sim.scenario import Scenario

    base = load_scenario("simple_task").model_dump(mode="json", exclude_none=True)
    with pytest.raises(ValueError, match="set by mavp sim"):
        Scenario.model_validate({**base, "onboard": {"link": "udpin://127.0.0.1:1"}})
    with pytest.raises(ValueError, match="actuation_lag"):
        Scenario.model_validate({**base, "onboard": {"actuation_lagg_s": 0.05}})
    assert Scenario.model_validate({**base, "onboard": {"actuation_lag_s": 0.05}}).onboard["actuation_lag_s"] == 0.05


def test_an_axis_may_set_a_field_of_one_listed_obstacle() -> None:
    camp, path = load_campaign(CONFIG_DIR / "campaigns" / "two_people.yaml")
    runs = {r.case_values["walkers"]: r for r in expand(camp, path) if r.variant == "nominal"}
    assert [o.keep_away_m for o in runs["aware"].scenario.obstacles] == [1.0, 1.0]
    assert [o.keep_away_m for o in runs["oblivious"].scenario.obstacles] == [0.0, 0.0]
    from mavp.eval.campaign import set_path

    with pytest.raises(ValueError, match="not an index"):
        set_path({"obstacles": [{}]}, "obstacles.3.keep_away_m", 1.0)
