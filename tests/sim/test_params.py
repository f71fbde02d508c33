"""The parameter server: ArduCopter names and units, ranges clamped, NaN and unknown names refused."""

from __future__ import annotations

import math

import pytest

from sim_bridge.params import ParamServer, ParamType, SetResult


def test_defaults_are_arducopters_where_they_matter():
    p = ParamServer()
    assert p["GUID_TIMEOUT"] == 3.0
    assert p["WPNAV_SPEED_UP"] == 250.0
    assert p["WPNAV_SPEED_DN"] == 150.0
    assert p["GUID_OPTIONS"] == 0
    assert p["SYSID_THISMAV"] == 1


def test_out_of_range_values_are_clamped_to_the_documented_range():
    p = ParamServer()
    assert p.set("GUID_TIMEOUT", 9.0) == (SetResult.CLAMPED, 5.0)
    assert p.set("GUID_TIMEOUT", 0.0) == (SetResult.CLAMPED, 0.1)
    assert p["GUID_TIMEOUT"] == 0.1
    assert p.set("GUID_TIMEOUT", 1.5) == (SetResult.OK, 1.5)


def test_non_finite_values_and_unknown_names_change_nothing():
    p = ParamServer()
    assert p.set("ANGLE_MAX", math.nan) == (SetResult.NOT_FINITE, 3000.0)
    assert p.set("ANGLE_MAX", math.inf)[0] == SetResult.NOT_FINITE
    assert p["ANGLE_MAX"] == 3000.0
    assert p.set("NO_SUCH_PARAM", 1.0) == (SetResult.UNKNOWN, None)


def test_integer_parameters_are_rounded_and_typed():
    p = ParamServer()
    assert p.set("GUID_OPTIONS", 8.4) == (SetResult.OK, 8.0)
    assert p.spec("GUID_OPTIONS").ptype == ParamType.INT32
    assert p.spec("GUID_TIMEOUT").ptype == ParamType.REAL32


def test_indices_are_stable_and_names_fit_mavlink():
    p = ParamServer()
    for i, name in enumerate(p.names()):
        assert p.by_index(i) == name and p.index(name) == i
        assert len(name) <= 16
    assert p.by_index(len(p)) is None


def test_a_bad_override_fails_loudly():
    with pytest.raises(KeyError, match="known"):
        ParamServer({"GUID_TIMOUT": 1.0})
