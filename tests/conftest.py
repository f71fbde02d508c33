"""Suite-wide test settings.

Hypothesis' per-example deadline (200 ms by default) is a wall-clock assertion: on a loaded 2-core machine an
example of ``tests/common/test_frames.py`` once took 326 ms against 0.4 ms on its replay, and the suite failed on
timing alone. Speed lives in benchmarks (``mavp bench``), so the deadline is off; the examples and their
assertions are unchanged.
"""

from __future__ import annotations

from hypothesis import settings

settings.register_profile("mavp", deadline=None)
settings.load_profile("mavp")
