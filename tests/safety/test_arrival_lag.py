"""The mocap arrival lag (onboard.safety.arrival_lag): what the real-time mocap-age failsafe adds for poses
that arrive on time but late."""

from __future__ import annotations

import math

import numpy as np
import pytest

from onboard.safety.arrival_lag import ArrivalLag


def feed(lag: ArrivalLag, stamps: np.ndarray, arrivals: np.ndarray) -> np.ndarray:
    return np.array([lag.update(float(s), float(a)) for s, a in zip(stamps, arrivals, strict=True)])


def test_a_constant_delay_and_clock_offset_are_no_lag_and_a_backlog_shows_as_its_size():
    stamps = np.arange(0, 20, 1 / 120)
    delay = 1234.5 + 0.004 + 0.002 * np.random.default_rng(0).random(stamps.size)   # offset + transport
    backlog = np.clip((stamps - 10.0) * 0.5, 0.0, 1.5)           # an intake falling behind from 10 s, 1.5 s at most
    lags = feed(ArrivalLag(), stamps, stamps + delay + backlog)
    assert lags[stamps < 10].max() < 0.003                       # jitter only
    assert lags[-1] == pytest.approx(1.5, abs=0.004)
    assert lags[(stamps > 12.2) & (stamps < 13.0)].min() > 1.0   # seen while it lasts
    assert (lags >= 0).all()


def test_clocks_drifting_apart_within_the_allowance_never_show_as_lag():
    stamps = np.arange(0, 600, 0.05)                               # ten minutes
    for ppm in (-150.0, 150.0):
        lags = feed(ArrivalLag(drift_ppm=200.0), stamps, stamps * (1 + ppm * 1e-6) + 7.0)
        assert lags.max() < 1e-6
    lags = feed(ArrivalLag(drift_ppm=0.0), stamps, stamps * (1 + 150e-6) + 7.0)
    assert lags[-1] == pytest.approx(600 * 150e-6, rel=1e-3)       # without the allowance it would


def test_non_finite_times_leave_the_lag_as_it_was():
    lag = ArrivalLag()
    lag.update(0.0, 10.0)
    assert lag.update(1.0, 11.5) == pytest.approx(0.5, abs=1e-3)  # (less the drift allowance)
    assert lag.update(math.nan, 12.0) == pytest.approx(0.5, abs=1e-3)
    assert lag.update(2.0, math.inf) == pytest.approx(0.5, abs=1e-3)
    with pytest.raises(ValueError):
        ArrivalLag(drift_ppm=-1.0)
