"""Globalisation of the real-time iteration: a full Gauss-Newton step that makes the plan worse than the
shifted previous plan is shortened. Table IV's slalom (our layout, configs/scenarios/slalom_task.yaml) in
front of its first gate drove the plain RTI into a period-2 oscillation: plan A's step landed on plan B and
B's back on A, full-deflection pitch commands every other cycle, and the vehicle hovered in place."""

from __future__ import annotations

import numpy as np
import pytest

from mavp.sim.scenario import load_scenario
from onboard import model
from onboard.planner.planner import Planner
from onboard.planner.types import ObstacleEstimate

GOAL = (2.5, 0.0, 1.0)


def _slalom() -> list[ObstacleEstimate]:
    return [ObstacleEstimate(o.name, np.array(o.position_m), np.zeros(3), np.array(o.size_m), "static")
            for o in load_scenario("slalom_task").obstacles]


@pytest.mark.parametrize("damped", [True, False])
def test_the_damped_rti_does_not_oscillate_in_front_of_the_first_gate_where_the_plain_one_does(
        small_config, vehicle, damped: bool) -> None:
    # the damping alone: without the deadlock breaker's detours (tests/planner/test_deadlock.py has those, and
    # with them the slalom is flown), so both sit in the potential field's basin in front of the first gate;
    # the basin of the panels' field with beta_e = 1.0 (the people's, and once the static structure's: the
    # smaller static default, 0.3 m, lets the plan reach the gate, where the detours take over)
    cfg = small_config.replace(solver={**small_config.solver.model_dump(),
                                       "step_fractions": (0.5, 0.25) if damped else ()},
                               deadlock={**small_config.deadlock.model_dump(), "detour_s": 0.0},
                               obstacles={**small_config.obstacles.model_dump(), "static_expanded_buffer_m": None})
    planner, x, obs = Planner(cfg, vehicle, progress=False), model.hover_state((-2.5, 0.0, 1.0)), _slalom()
    jumps, prev = 0, None
    for _ in range(240):   # 12 s on the planner's own model
        u = planner.solve(x, GOAL, obs).u0.as_array()
        if prev is not None and abs(u[0] - prev[0]) > np.radians(20):
            jumps += 1     # a pitch command 20 deg away from the last one, 50 ms earlier
        prev = u
        x = model.step(x, u, cfg.dt_s, "rk2", vehicle)
    assert x[6] < -2.0     # in front of the gate
    if damped:
        assert jumps <= 10
    else:
        assert jumps > 80  # a period-2 oscillation: full-scale pitch flips every other cycle
