"""Shared pieces of the planner tests: the thesis vehicle, a small planner config, a person."""

from __future__ import annotations

import numpy as np
import pytest

from onboard.model import VehicleParams, default_vehicle
from onboard.planner.config import PlannerConfig, load_planner_config
from onboard.planner.types import ObstacleEstimate

PERSON_SIZE_M = np.array([0.5, 0.5, 1.8])  # SEED-NOTES: "choose one, e.g. 0.5 x 0.5 x 1.8 m"


def person(name: str, x: float, y: float, vx: float = 0.0, vy: float = 0.0) -> ObstacleEstimate:
    return ObstacleEstimate(name, np.array([x, y, 0.9]), np.array([vx, vy, 0.0]), PERSON_SIZE_M)


@pytest.fixture(scope="session")
def vehicle() -> VehicleParams:
    return default_vehicle()


@pytest.fixture(scope="session")
def small_config() -> PlannerConfig:
    """The default config with two obstacle slots (fast to build), a tight reference tolerance and the scout off:
    these tests are of the fine planner's pieces, which the scout flies instead of while a person walks at the
    vehicle (its own tests turn it on: test_scout.py)."""
    cfg = load_planner_config()
    return cfg.replace(obstacles={**cfg.obstacles.model_dump(), "slots": 2},
                       solver={**cfg.solver.model_dump(), "tolerance": 1e-8}, scout={"enabled": False})
