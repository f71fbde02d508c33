"""The onboard loop's statistics live in fixed memory: a long flight keeps the last N samples, no more."""

from __future__ import annotations

import numpy as np

from onboard.loop import LoopStats, Window


def test_a_window_keeps_the_last_samples_in_preallocated_memory() -> None:
    w = Window(size=100)
    before = w._a.nbytes
    for v in range(250):
        w.append(float(v))
    assert len(w) == 100 and w._a.nbytes == before
    assert sorted(w.values()) == [float(v) for v in range(150, 250)]


def test_the_summary_reads_percentiles_and_max_of_the_window() -> None:
    s = LoopStats()
    assert s.summary()["loop_ms"] == {"median": None, "p99": None, "max": None}
    for v in np.linspace(0.0, 10.0, 101):
        s.loop_ms.append(float(v))
    out = s.summary()["loop_ms"]
    assert out["median"] == 5.0 and out["max"] == 10.0 and abs(out["p99"] - 9.9) < 1e-9
