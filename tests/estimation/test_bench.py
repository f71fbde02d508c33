"""The bench's JSON carries the documented, stable keys."""

from __future__ import annotations

import json
from pathlib import Path

from onboard.estimation.bench import ROWS, bench_estimator


def test_the_bench_json_has_the_documented_keys(tmp_path: Path) -> None:
    out = tmp_path / "bench.json"
    bench_estimator(json_path=out, seeds=1)
    data = json.loads(out.read_text())
    assert data["schema"] == "mavp.bench.estimator/1"
    assert set(data) == {"schema", "nrmse_definition", "seeds", "configs", "cases", "timing", "targets"}
    assert set(data["cases"]) == {"thesis_all", "default_all", "default_all_mismatch", "thesis_rates",
                                  "default_rates", "default_rates_mismatch"}
    row = data["cases"]["default_all"]["rows"]["vx_q"]
    assert set(row) == {"unit", "rmse", "nrmse", "nrmse_min", "thesis_rmse", "thesis_nrmse"}
    assert set(data["cases"]["default_all"]["rows"]) == set(ROWS)
    assert {"median_ms", "p95_ms", "max_ms", "n", "rate_hz"} <= set(data["timing"])
    # the tuned filter beats Table 11-2's tuning on the rates it is there for
    rows = data["cases"]
    assert rows["default_all"]["rows"]["theta_l_dot"]["nrmse"] > rows["thesis_all"]["rows"]["theta_l_dot"]["nrmse"]
