"""The two model errors the onboard process corrects for, each flown by the real three-process stack.

* A known actuation lag (``onboard.actuation_lag_s``): the planner plans from the state the setpoints already
  sent lead to by the time the new one acts. Table IV's simple task with a 0.2 s lag in the simulated vehicle
  (at 0.1 s the globalised RTI copes without it: 3.1 s blind, 3.2 s told).
* A steady external force (wind): the estimator's force states hand it to the planner's model
  (``onboard.use_disturbance_estimate``), so the vehicle settles on the goal instead of short of it.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from mavp.sim.run import run_scenario
from mavp.sim.scenario import Scenario, load_scenario


def _fly(tmp_path: Path, name: str, hold_s: float = 1.0, check_safe: bool = True, **changes: Any) -> dict[str, Any]:
    data = load_scenario("simple_task").model_dump(mode="json", exclude_none=True)
    data.update(changes)
    data["end"] = {"hold_at_goal_s": hold_s, "land": False}
    m = run_scenario(Scenario.model_validate(data), tmp_path / name, quiet=True)
    if check_safe:
        assert m["collisions"] == 0 and m["workspace_breaches"] == 0
    return m


def test_a_known_actuation_lag_is_planned_around(tmp_path: Path) -> None:
    lagged = {"fidelity": {"actuation_lag_s": 0.2}, "duration_s": 14.0}
    blind = _fly(tmp_path, "blind", check_safe=False, onboard={"actuation_lag_s": 0.0}, **lagged)
    told = _fly(tmp_path, "told", onboard={"actuation_lag_s": 0.2}, **lagged)
    assert told["reached_goal"], told["outcome"]
    # measured: 3.8 s told; blind 12.7 s, with workspace breaches (the lag drives a swinging approach that
    # overshoots); nominal plant: 3.0 s
    assert not blind["reached_goal"] or blind["time_to_goal_s"] > 1.5 * told["time_to_goal_s"]


@pytest.mark.parametrize("use", [True, False])
def test_a_steady_wind_is_estimated_and_planned_against(tmp_path: Path, use: bool) -> None:
    """0.67 m/s of wind against the flight (0.19 N of drag): the last 2 s of a 14 s flight, mean distance."""
    m = _fly(tmp_path, f"wind_{use}", hold_s=14.0, fidelity={"wind_mean_enu_m_s": [-0.6, 0.3, 0.0]},
             duration_s=14.0, onboard={"use_disturbance_estimate": use})
    traj = json.loads((tmp_path / f"wind_{use}" / "truth.json").read_text())["trajectory"]
    end = traj[-1]["t_s"]
    late = np.array([r["pos_enu_m"] for r in traj if r["t_s"] > end - 2.0])
    offset = float(np.mean(np.linalg.norm(late - np.asarray(m["goal_enu_m"]), axis=1)))
    if use:
        assert offset < 0.05
    else:
        assert offset > 0.1
