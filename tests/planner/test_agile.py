"""The thesis' agile window pass (VI-A (ii), configs/scenarios/agile_window.yaml) on the planner's model: the
frame's potential field must not hold the vehicle in front of it (static structure's beta_e, ours: 0.3 m;
with the people's 1.0 m the field is a basin the plan stops in), and the swung load must clear the frame."""

from __future__ import annotations

import numpy as np
import pytest

from mavp.sim.scenario import load_scenario
from onboard import model
from onboard.planner.config import load_planner_config
from onboard.planner.planner import Planner
from onboard.planner.types import ObstacleEstimate
from sim_bridge.clearance import point_box_signed_distance, segment_box_signed_distance


def _fly_through(static_expanded_buffer_m: float, vehicle: model.VehicleParams, seconds: float = 6.0
                 ) -> tuple[np.ndarray, np.ndarray, float]:
    """One pass from the scenario's start to its first waypoint: quadrotor and payload paths, and the smallest
    metric clearance of quadrotor, payload (their spheres) and cable to the frame's members [m]."""
    sc = load_scenario("agile_window")
    base = load_planner_config()
    cfg = base.replace(**sc.planner).replace(obstacles={**base.obstacles.model_dump(), "slots": 4,
                                                        "static_expanded_buffer_m": static_expanded_buffer_m})
    frame = [ObstacleEstimate(o.name, np.array(o.position_m), np.zeros(3), np.array(o.size_m), "static")
             for o in sc.obstacles]
    planner = Planner(cfg, vehicle, progress=False)
    x = model.hover_state(tuple(sc.start_enu_m))
    goal = np.array(sc.goal.waypoints_m[0])
    quad, load, clear = [], [], np.inf
    for _ in range(round(seconds / cfg.dt_s)):
        plan = planner.solve(x, goal, frame)
        x = model.step(x, plan.u0.as_array(), cfg.dt_s, "rk4", vehicle)
        pq, pl = x[6:9].copy(), np.asarray(model.payload_position(x, vehicle)).ravel()
        quad.append(pq)
        load.append(pl)
        for o in frame:
            h = o.size_m / 2
            clear = min(clear, point_box_signed_distance(pq, o.center_enu_m, h) - vehicle.quad_radius_m,
                        point_box_signed_distance(pl, o.center_enu_m, h) - vehicle.payload_radius_m,
                        segment_box_signed_distance(pq, pl, o.center_enu_m, h)[0])
    return np.array(quad), np.array(load), float(clear)


@pytest.mark.parametrize("beta_e", [0.3, 1.0])
def test_the_window_is_passed_with_the_static_field_and_not_with_the_peoples(vehicle, beta_e: float) -> None:
    quad, load, clear = _fly_through(beta_e, vehicle)
    if beta_e == 0.3:
        assert quad[-1, 0] > 1.0 and load[-1, 0] > 1.0   # both bodies through the opening, near the waypoint
        assert clear > 0.0                                 # the frame untouched by quadrotor, payload and cable
        cable = load - quad                                # ... which took a swing to fit: the cable's vertical
        at_frame = np.abs(quad[:, 0]) < 0.1                # extent below the 0.77 m it hangs
        assert at_frame.any() and np.all(-cable[at_frame, 2] < 0.74)
    else:
        assert quad[:, 0].max() < -0.5                     # held in the frame's field basin
