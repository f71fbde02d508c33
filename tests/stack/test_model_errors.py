"""The model errors the onboard process corrects for, each flown by the real three-process stack.

* A known actuation lag (``onboard.actuation_lag_s``): the planner plans from the state the setpoints already
  sent lead to by the time the new one acts. Table IV's simple task with a 0.25 s lag in the simulated vehicle
  (at 0.2 s the globalised RTI nearly copes without it: 4.8 s blind, 3.3 s told; at 0.1 s 3.1 / 3.2 s).
* A steady external force (wind): the estimator's force states hand it to the planner's model
  (``onboard.use_disturbance_estimate``), so the vehicle settles on the goal instead of short of it; and, by
  ``failsafe.takeoff_settle_distance_m``, the task starts over its take-off point, not where the wind drifted
  the autopilot's climb.
* A filter that lets its positions wander (estimator ``q_config_diag``): with wind, default.yaml's velocity
  lags the vehicle's; ``kinematic.yaml`` (positions' process noise 1e-6, the flown default) keeps it on the truth.
* Commands it does not know: while the autopilot flies its own take-off, the estimator's input model is told
  the climb rate it sees (not a zero command), so the planner that takes over knows the climb is the
  autopilot's and does not brake it into a sink.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from mavp.flightlog import read_records
from mavp.sim.run import run_scenario
from mavp.sim.scenario import Scenario, load_scenario
from onboard.model.layout import VEL


def _fly(tmp_path: Path, name: str, hold_s: float = 1.0, check_safe: bool = True, **changes: Any) -> dict[str, Any]:
    data = load_scenario("simple_task").model_dump(mode="json", exclude_none=True)
    data.update(changes)
    data["end"] = {"hold_at_goal_s": hold_s, "land": False}
    m = run_scenario(Scenario.model_validate(data), tmp_path / name, quiet=True)
    if check_safe:
        assert m["collisions"] == 0 and m["workspace_breaches"] == 0
    return m


def test_a_known_actuation_lag_is_planned_around(tmp_path: Path) -> None:
    lagged = {"fidelity": {"actuation_lag_s": 0.25}, "duration_s": 14.0}
    blind = _fly(tmp_path, "blind", check_safe=False, onboard={"actuation_lag_s": 0.0}, **lagged)
    told = _fly(tmp_path, "told", onboard={"actuation_lag_s": 0.25}, **lagged)
    assert told["reached_goal"], told["outcome"]
    # measured: 3.6 s told; blind 7.2 s, with 2 workspace breaches (the lag drives a swinging approach that
    # overshoots); nominal plant: 2.45 s
    assert not blind["reached_goal"] or blind["time_to_goal_s"] > 1.5 * told["time_to_goal_s"]


def test_a_steady_wind_is_estimated_and_planned_against(tmp_path: Path) -> None:
    """0.67 m/s of wind against the flight (0.19 N of drag): the last 2 s of a 16 s flight, mean distance (the
    task starts up to 3 s into it, after the hover over the take-off point)."""
    offset = {}
    for use in (True, False):
        m = _fly(tmp_path, f"wind_{use}", hold_s=16.0, fidelity={"wind_mean_enu_m_s": [-0.6, 0.3, 0.0]},
                 duration_s=16.0, onboard={"use_disturbance_estimate": use})
        traj = json.loads((tmp_path / f"wind_{use}" / "truth.json").read_text())["trajectory"]
        if use:  # the wind drifts the autopilot's climb; the hover after it flies back over the take-off point
            # (takeoff_settle_distance_m, 5 cm by default)
            start = next(r for r in traj if r["t_s"] >= m["mission_start_s"])["pos_enu_m"]
            drift = float(np.linalg.norm(np.subtract(start[:2], load_scenario("simple_task").start_enu_m[:2])))
            # measured: 0.035 m, settled 2.85 s into the flight (session 18, the bench-matched estimator: 0.079 m at
            # the hover's 3 s timeout; hovering where the take-off ended, 0.158 m)
            assert drift < 0.1, drift
        end = traj[-1]["t_s"]
        late = np.array([r["pos_enu_m"] for r in traj if r["t_s"] > end - 2.0])
        offset[use] = float(np.mean(np.linalg.norm(late - np.asarray(m["goal_enu_m"]), axis=1)))
    # without the estimate the model has no wind and the vehicle settles short of the goal
    assert offset[False] > 0.1
    # with it, within 6 cm and at most half as far: measured 1.0 cm with the defaults (session 19). With eq 28's
    # height error over the 3 m task and the bench-matched estimator it was 4.3-5.1 cm, the optimum of eq 28 against
    # eq 32, not an estimation error: the ~2 deg of tilt the wind needs cost w_in |u|^2 N ~ 2.6e-4 over the
    # horizon, comparable with a 4.5 cm terminal offset normalised by the 3 m task
    assert offset[True] < 0.06 and offset[True] < 0.5 * offset[False], offset


def test_the_planner_takes_over_from_the_take_off_without_a_sink(tmp_path: Path) -> None:
    """The thesis' many-movers start and goal, no obstacles: from hover at 1.0 m, 5.4 m away. Told a zero
    command during the take-off, the estimator's climb model expected the 0.8 m/s climb to stop at once; the
    hover that settles the take-off braked on that belief and the vehicle sank to 0.80 m in the mission's
    first second (the payload, 0.77 m below, 3 cm off the floor), which eq 28 normalised by 5.4 m hardly
    prices (measured: 0.82 m; with the climb rate seen as the command: 1.02 m)."""
    m = _fly(tmp_path, "diagonal", hold_s=0.5, start_enu_m=[-2.5, -1.0, 1.0],
             goal={"kind": "point", "point_m": [2.5, 1.0, 1.0]}, obstacles=[], duration_s=8.0)
    assert m["reached_goal"], m["outcome"]
    traj = json.loads((tmp_path / "diagonal" / "truth.json").read_text())["trajectory"]
    t0 = m["mission_start_s"]  # the planner takes the goal over (after the take-off and its settling)
    first = np.array([r["pos_enu_m"][2] for r in traj if t0 <= r["t_s"] <= t0 + 1.5])
    assert first.size > 10 and first.min() > 0.93, first.min()


def _velocity_bias(run: Path) -> np.ndarray:
    """Mean (estimate - truth) horizontal velocity over the planner's cycles [m/s]."""
    traj = json.loads((run / "truth.json").read_text())["trajectory"]
    t = np.array([r["t_s"] for r in traj])
    v = np.array([r["vel_enu_m_s"][:2] for r in traj])
    err = []
    for rec in read_records(run / "onboard.mcap", topics={"/onboard/cycle"}):
        d = rec.data
        if d.get("state") == "nmpc" and d.get("estimate"):
            err.append(np.asarray(d["estimate"]["x"])[VEL][:2] - v[min(np.searchsorted(t, d["t_s"]), len(t) - 1)])
    assert len(err) > 40
    return np.mean(err, axis=0)


def test_a_filter_whose_positions_follow_their_velocities_is_not_biased_by_wind(tmp_path: Path) -> None:
    """0.3 m/s of steady wind against the simple task's flight, no other error. The task starts once the hover is
    at rest, wherever the wind took it (the settle distance off), so both filters start it alike: with the distance
    the bench-matched filter's hover waits longer, and its force state converges meanwhile."""
    bias = {}
    for est in ("default", "kinematic"):
        _fly(tmp_path, est, duration_s=8.0, fidelity={"wind_mean_enu_m_s": [-0.3, 0.0, 0.0]},
             onboard={"estimator": est}, failsafe={"takeoff_settle_distance_m": None})
        bias[est] = _velocity_bias(tmp_path / est)
    # measured: default +0.059 m/s in x (the wind's force state converges in ~2 s; its positions meanwhile move
    # with the measurements), kinematic +0.007 m/s; time to the goal 2.69 / 2.62 s
    assert abs(bias["kinematic"][0]) < 0.02 and abs(bias["default"][0]) > 0.04, bias
