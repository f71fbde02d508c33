"""NMPC trajectory planner for the quadrotor with a cable-suspended payload (Potdar 2018, article III).

    from onboard.model import default_vehicle, hover_state
    from onboard.planner import ObstacleEstimate, Planner, load_planner_config

    planner = Planner(load_planner_config(), default_vehicle())      # configs/planner/default.yaml
    person = ObstacleEstimate("p1", center_enu_m=[2.0, 0.0, 0.9], vel_enu_m_s=[-0.5, 0.0, 0.0],
                              size_m=[0.5, 0.5, 1.8])
    plan = planner.solve(hover_state((-2.0, 0.0, 1.1)), goal_enu_m=(2.0, 0.0, 1.1), obstacles=[person])
    plan.u0            # Setpoint(pitch_cmd_rad, roll_cmd_rad, climb_rate_cmd_m_s) to send now
    plan.status        # PlanStatus: CONVERGED / ITERATE / TIME_BUDGET fresh; FALLBACK / NO_PLAN not

Layers: :mod:`~onboard.planner.problem` (the problem as data: costs as residuals, constraints, bounds),
:mod:`~onboard.planner.nlp` (IPOPT, the converged reference) and :mod:`~onboard.planner.rti` (Gauss-Newton
real-time iteration on a structured HPIPM QP, the default) as methods, :mod:`~onboard.planner.planner`
(receding horizon: warm start, fallbacks, failure count), :mod:`~onboard.planner.baselines` (Table IV),
:mod:`~onboard.planner.bench` (``mavp bench planner``).
"""

from onboard.planner.config import PlannerConfig, SolverMethod, load_planner_config
from onboard.planner.planner import Planner, PlannerInputError
from onboard.planner.types import (
    ObstacleEstimate,
    PlanResult,
    PlanStatus,
    Setpoint,
    TrajectoryPlanner,
)

__all__ = [
    "ObstacleEstimate", "PlanResult", "PlanStatus", "Planner", "PlannerConfig", "PlannerInputError",
    "Setpoint", "SolverMethod", "TrajectoryPlanner", "load_planner_config",
]
