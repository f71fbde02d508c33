"""The scout (onboard/planner/scout.py): its input shifts and resampling, and the planner flying its plan while a
person walks at the vehicle, for its hold after, then the fine plan again. The closed-loop benefit, on two recorded
misses, is tested in ``tests/eval/test_scout.py``."""

from __future__ import annotations

import numpy as np
import pytest

from onboard import model
from onboard.planner.config import PlannerConfig, load_planner_config
from onboard.planner.planner import Planner
from onboard.planner.scout import resample_inputs, shift_inputs, tilt_inputs

from .conftest import person


def test_inputs_shifted_by_a_third_of_a_stage_are_interpolated_and_by_a_whole_one_drop_the_first() -> None:
    U = np.vstack([np.arange(5.0), 10 * np.arange(5.0), np.zeros(5)])
    third = shift_inputs(U, 0.15, 0.05)
    np.testing.assert_allclose(third[0], [1 / 3, 4 / 3, 7 / 3, 10 / 3, 4.0])   # the last input held
    np.testing.assert_allclose(third[1], 10 * third[0])
    whole = shift_inputs(U, 0.15, 0.15)
    np.testing.assert_allclose(whole, np.concatenate([U[:, 1:], U[:, -1:]], axis=1))
    np.testing.assert_allclose(shift_inputs(U, 0.15, 0.0), U)


def test_coarse_inputs_resampled_onto_fine_stages_hold_each_coarse_input_for_its_stage() -> None:
    U = np.vstack([np.arange(4.0), -np.arange(4.0), np.ones(4)])
    fine = resample_inputs(U, 0.15, 18, 0.05)
    assert fine.shape == (3, 18)
    np.testing.assert_allclose(fine[0], np.repeat(np.arange(4.0), 3)[:12].tolist() + [3.0] * 6)  # held past the end
    np.testing.assert_allclose(resample_inputs(U, 0.15, 4, 0.075)[0], [0.0, 0.0, 1.0, 1.0])  # by each middle


def _scouting(cfg: PlannerConfig, **kw: object) -> PlannerConfig:
    return cfg.replace(scout={**cfg.scout.model_dump(), "enabled": True, **kw})


def test_the_tilt_guesses_are_at_the_limit_in_evenly_spaced_directions_for_half_the_horizon(small_config,
                                                                                          vehicle) -> None:
    pl = Planner(small_config.replace(horizon=20, dt_s=0.15), vehicle, progress=False)
    guesses = tilt_inputs(pl, 4)
    tilt = np.radians(small_config.limits.tilt_max_deg)
    heads = np.array([g[:2, 0] for g in guesses])
    np.testing.assert_allclose(np.linalg.norm(heads, axis=1), tilt)
    np.testing.assert_allclose(heads @ heads.T / tilt**2, np.round(heads @ heads.T / tilt**2), atol=1e-12)  # 90 deg
    assert all(np.all(g[:2, 10:] == 0) and np.all(g[2] == 0) for g in guesses)


def test_a_guess_tilts_for_guess_tilt_s_at_most_half_the_horizon_and_the_scout_takes_the_configs(small_config,
                                                                                                 vehicle) -> None:
    pl = Planner(small_config.replace(horizon=30, dt_s=0.15), vehicle, progress=False)
    tilted = [int(np.sum(np.any(g[:2] != 0, axis=0))) for g in tilt_inputs(pl, 4, tilt_s=1.5)]
    assert tilted == [10] * 4                                          # 1.5 s of the 4.5 s, then level
    assert all(np.all(g[:2, 10:] == 0) for g in tilt_inputs(pl, 4, tilt_s=1.5))
    assert [int(np.sum(np.any(g[:2] != 0, axis=0))) for g in tilt_inputs(pl, 4, tilt_s=9.0)] == [15] * 4  # half
    cfg = _scouting(small_config, horizon=30, guess_tilt_s=0.6)
    guesses = Planner(cfg, vehicle, progress=False)._scout._guesses
    assert len(guesses) == cfg.scout.starts - 1
    assert all(int(np.sum(np.any(g[:2] != 0, axis=0))) == 4 for g in guesses)   # 0.6 s of 0.15 s stages


def test_the_planner_flies_the_scouts_plan_while_threatened_for_its_hold_after_then_its_own(small_config,
                                                                                           vehicle) -> None:
    cfg = _scouting(small_config, hold_s=0.1)
    pl = Planner(cfg, vehicle, progress=False)
    x = model.hover_state((1.5, 0.9, 1.2))
    goal = (1.5, 0.9, 1.2)                   # hovering at the goal; a person walks along y = 0.9 at it from 3 m
    r = pl.solve(x, goal, [person("w", -1.5, 0.9, vx=1.0)])
    assert r.message.startswith(f"scout {cfg.scout.horizon} x {cfg.scout.dt_s:g} s") and r.status.fresh
    assert r.x_traj.shape == (cfg.horizon + 1, 16) and r.u_traj.shape == (cfg.horizon, 3)
    coarse = pl._scout.coarse.problem
    assert cfg.scout.horizon == coarse.N and coarse.dt == pytest.approx(cfg.scout.dt_s)
    scout_plan = pl._scout._plan
    np.testing.assert_allclose(r.u_traj[0], scout_plan.u_traj[0])           # its first input is flown
    np.testing.assert_allclose(r.u_traj[:3], np.repeat(scout_plan.u_traj[:1], 3, axis=0))  # for a whole coarse stage
    # the fine plan is the scout's inputs through the one model (RK2, one step a 0.05 s stage)
    np.testing.assert_allclose(r.x_traj[1], model.step(x, r.u_traj[0], cfg.dt_s, "rk2", vehicle), atol=1e-9)
    assert r.x_traj[-1, 7] < 0.9 - 0.1       # already moving off the walker's line
    gone = [person("w", -1.5, 0.9, vx=-1.0)]  # walking away: no threat, the scout's hold (2 periods), then not
    notes = [pl.solve(x, goal, gone).message for _ in range(3)]
    assert [n.startswith("scout") for n in notes] == [True, True, False]


def test_without_a_threat_the_scout_stays_out_and_a_cable_length_reaches_its_model(small_config, vehicle) -> None:
    pl = Planner(_scouting(small_config), vehicle, progress=False)
    x = model.hover_state((0.0, 0.0, 1.0))
    r = pl.solve(x, (2.0, 0.0, 1.0), [person("still", 0.0, 1.2)])   # standing: no threat
    assert "scout" not in r.message and pl._scout._plan is None
    pl.set_cable_length(0.8 * vehicle.cable_length_m)
    assert pl._scout.coarse.cable_length_m == pytest.approx(0.8 * vehicle.cable_length_m)


def test_the_default_planner_leaves_a_corner_a_person_walks_into_with_the_scout(vehicle) -> None:
    # test_refuge's corner: the refuge needs the person's field scaled down to leave it; the scout, flying the
    # default config (its field at full weight), leaves as well, clear of the person and inside the room
    from .test_refuge import _cornered

    cfg = load_planner_config()
    assert cfg.scout.enabled                 # the default since session 26
    out, closest, notes = _cornered(cfg, vehicle)
    assert out <= 0.0 and closest > 0.3
    assert sum(n.startswith("scout") for n in notes) >= 10 and not any("refuge" in n for n in notes)


def test_a_budget_cuts_the_search_to_the_starts_that_fit_and_the_untried_guesses_come_next(small_config,
                                                                                          vehicle) -> None:
    # real time: the first start always, the rest while the time left holds one more; the guesses a cut search
    # did not try are the next in turn (tried one a period beside the previous plan), none skipped
    pl = Planner(_scouting(small_config, starts=5, guesses_per_period=1), vehicle, progress=False)
    x = model.hover_state((1.5, 0.9, 1.2))
    walker = [person("w", -1.5, 0.9, vx=1.0)]
    r = pl.solve(x, (1.5, 0.9, 1.2), walker, t_budget_s=1e-6)          # afresh: the fine plan's start only
    sc = pl._scout
    assert (sc.tried, sc.offered, sc._next) == (1, 5, 0)
    assert r.status.name == "TIME_BUDGET" and r.message.endswith(", 1 of 5 starts in the budget")
    assert r.iterations == 1                 # its SQP cut after one iteration too (the config's are 5)
    r = pl.solve(x, (1.5, 0.9, 1.2), walker)                           # no budget: the shifted plan and guess 0
    assert (sc.tried, sc.offered, sc._next) == (2, 2, 1) and "in the budget" not in r.message
    assert r.status.fresh and r.status.name != "TIME_BUDGET"
    sc.reset()
    pl.solve(x, (1.5, 0.9, 1.2), walker)                               # afresh, no budget: every start
    assert (sc.tried, sc.offered, sc._next) == (5, 5, 0)


def test_the_onboard_loop_budgets_real_time_solves_only() -> None:
    from onboard.config import OnboardConfig

    assert OnboardConfig(rate_hz=20.0).planner_budget_s(None) == pytest.approx(0.035)    # 0.7 of 50 ms
    assert OnboardConfig(rate_hz=20.0, lockstep=True).planner_budget_s(None) is None    # a seed repeats
    assert OnboardConfig(planner_budget_fraction=None).planner_budget_s(None) is None
    assert OnboardConfig().planner_budget_s(0.02) is None    # the planner config's own budget applies instead
    with pytest.raises(ValueError):
        OnboardConfig(planner_budget_fraction=1.5)


def test_a_start_whose_coarse_rollout_diverges_is_left_out_and_the_solve_does_not_raise(vehicle) -> None:
    # a real-time flight's state (late mocap): swing rates of 8 rad/s, on which the coarse RK2 over 0.15 s
    # diverges; before, its warm start raised PlannerInputError out of solve and ended the onboard process
    cfg = load_planner_config()
    pl = Planner(cfg, vehicle, progress=False)
    x = model.hover_state((0.0, 0.0, 1.2))
    x[12], x[14], x[15] = 1.2, 8.0, -8.0
    assert not np.isfinite(pl._scout.coarse.rollout(x, np.zeros((3, cfg.scout.horizon)))).all()
    r = pl.solve(x, (0.0, 0.0, 1.2), [person("w", -1.5, 0.0, vx=1.0)])   # threatened: the scout searches
    assert np.isfinite(r.u_traj).all() and pl._scout.tried < pl._scout.offered
    assert not pl._scout.cut and "in the budget" not in r.message    # left out, not cut: there was no budget


def test_a_warm_search_that_plans_into_a_person_tries_every_guess_with_refresh_slack(small_config, vehicle) -> None:
    # a walker 0.6 m away coming at 1 m/s: every plan needs slack; with refresh_slack the warm search (the shifted
    # plan and one guess a period) goes on to the other guesses that period, and its plan costs no more
    x = model.hover_state((1.5, 0.9, 1.2))
    walker = [person("w", 0.9, 0.9, vx=1.0)]
    found = {}
    for refresh in (None, 0.01):
        pl = Planner(_scouting(small_config, starts=5, guesses_per_period=1, refresh_slack=refresh), vehicle,
                     progress=False)
        pl.solve(x, (1.5, 0.9, 1.2), walker)                            # afresh: every start
        sc = pl._scout
        assert (sc.tried, sc._next) == (5, 0)
        r = pl.solve(x, (1.5, 0.9, 1.2), walker)                        # warm
        assert r.message.startswith("scout") and sc._plan is not None and sc._plan.max_slack > 0.01
        assert ("every guess (refresh_slack)" in r.message) == (refresh is not None) == sc.refreshed
        found[refresh] = (sc.tried, sc.offered, sc._next, sc._plan.cost)
    assert found[None][:3] == (2, 2, 1)
    assert found[0.01][:3] == (5, 5, 0)                                 # every guess once, the turn back at 0
    assert found[0.01][3] <= found[None][3]
