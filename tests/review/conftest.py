"""One real ``mavp sim`` run (crossing_perpendicular, ~15 s) per session, reviewed once."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from mavp.schema import REPO_ROOT

SCENARIO = REPO_ROOT / "configs" / "scenarios" / "crossing_perpendicular.yaml"


@pytest.fixture(scope="session")
def sim_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from mavp.sim.run import run_scenario
    from mavp.sim.scenario import load_scenario

    outcomes = []
    for _ in range(2):  # one retry: on a loaded 2-core machine a run can hit a wall-clock start-up timeout
        out = tmp_path_factory.mktemp("review_sim")
        metrics = run_scenario(load_scenario(SCENARIO), out, quiet=True)
        if metrics["outcome"] == "completed":
            return out
        outcomes.append(metrics["outcome"])
    raise AssertionError(f"mavp sim did not complete: {outcomes}")


@pytest.fixture(scope="session")
def flight(sim_dir: Path) -> Any:
    from mavp.review.load import load_flight

    return load_flight(sim_dir)
