"""`mavp bench stack`'s scene: the thesis' two-people scene with n walkers, none where the vehicle takes off."""

from __future__ import annotations

import itertools
import math

import pytest

from mavp.sim.bench import bench_scenario
from mavp.sim.scenario import load_scenario


@pytest.mark.parametrize("people", [0, 2, 5, 10])
def test_walkers_start_clear_of_the_vehicle_and_of_each_other_and_move_from_the_mission_start(people):
    sc = bench_scenario(people, 30.0, 20.0)
    thesis = load_scenario("two_people")
    assert len(sc.obstacles) == people and sc.duration_s == 30.0 and sc.end.land is False
    assert sc.obstacles_start_with_mission and sc.goal == thesis.goal and sc.start_enu_m == thesis.start_enu_m
    assert list(sc.obstacles[:2]) == list(thesis.obstacles[:people])      # the thesis' two, as in its file
    start = sc.start_enu_m[:2]
    for o in sc.obstacles:
        assert o.kind == "random_walk" and o.size_m == (0.5, 0.5, 1.8)
        assert math.dist(o.position_m[:2], start) >= 1.0                   # (a walker at the origin walked
    for a, b in itertools.combinations(sc.obstacles, 2):                  #  through the take-off: session 28)
        assert math.dist(a.position_m[:2], b.position_m[:2]) >= 0.75
    assert len({o.name for o in sc.obstacles}) == people


def test_more_walkers_than_start_points_is_refused():
    with pytest.raises(ValueError, match="start points for 10"):
        bench_scenario(11, 30.0, 20.0)
