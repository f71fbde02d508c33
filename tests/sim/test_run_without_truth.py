"""A flight whose simulator wrote no truth record is aborted, never "0 collisions"."""

from __future__ import annotations

import json
from pathlib import Path

from mavp.sim.metrics import compute_metrics
from mavp.sim.run import SimRun
from mavp.sim.scenario import SCENARIO_DIR, load_scenario


def test_no_truth_record_aborts_the_run_and_leaves_collisions_unknown(tmp_path: Path) -> None:
    run = SimRun(load_scenario(SCENARIO_DIR / "simple_task.yaml"), tmp_path, seed=0)
    m = run.finish("completed")
    assert m["outcome"].startswith("aborted: the simulator wrote no truth record")
    assert m["collisions"] is None and m["workspace_breaches"] is None
    on_disk = json.loads((tmp_path / "metrics.json").read_text())
    assert on_disk["collisions"] is None and on_disk["outcome"] == m["outcome"]
    assert "collisions: **unknown (no truth record)**" in (tmp_path / "report.md").read_text()


def test_a_clearance_record_with_no_contact_counts_zero(tmp_path: Path) -> None:
    truth = {"clearance": {"collision_count": 0, "workspace_breach_count": 0, "min_clearance_m": {}}}
    m = compute_metrics("x", 0, True, truth, tmp_path / "absent.mcap", None)
    assert m["collisions"] == 0 and m["workspace_breaches"] == 0
