"""Named regions as (time window, first-state interval) boxes: hand-worked cases."""

from __future__ import annotations

import math

import pytest

from stmpc.io.scenario_file import scenario_from_dict
from stmpc.plotting.regions import RegionBox, first_state_interval, region_boxes
from stmpc.spec.parser import parse_state_formula

NAMES = ("z", "vz")


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("z in [12, 14]", (12.0, 14.0)),
        ("z >= 3", (3.0, math.inf)),
        ("!(z >= 3)", (-math.inf, 3.0)),
        ("2 * z <= 8 & z >= -1", (-1.0, 4.0)),
        ("z in [1, 2] | z in [5, 6]", None),  # two disjuncts
        ("vz in [0, 1]", None),  # not on the first state
        ("z + vz >= 1", None),
        ("z >= 4 & z <= 3", None),  # empty
        ("true", None),
    ],
)
def test_first_state_interval(text, expected):
    got = first_state_interval(parse_state_formula(text, NAMES), 2)
    assert got == expected


def test_drone_regions_are_drawn_over_their_windows(drone):
    assert region_boxes(drone) == [
        RegionBox("A1", 12.0, 14.0, ((0, 8),)),
        RegionBox("A2", 5.0, 15.0, ((0, 8),)),
        RegionBox("A3_1", 13.0, 23.0, ((12, 20),)),
        RegionBox("A3_2", 11.0, 15.0, ((12, 20),)),
    ]


def test_planar_regions_are_not_intervals_on_the_first_state(planar):
    assert region_boxes(planar) == []


def small_scenario(spec: str, regions: dict[str, str]):
    return scenario_from_dict({
        "name": "line",
        "system": {"states": list(NAMES), "inputs": ["u"], "A": [[1.0, 1.0], [0.0, 1.0]],
                   "B": [[0.0], [1.0]], "x0": [0.0, 0.0]},
        "sets": {"X": {"lower": [-10.0, -2.0], "upper": [10.0, 2.0]},
                 "U": {"lower": [-1.0], "upper": [1.0]},
                 "W": {"lower": [-0.01, -0.01], "upper": [0.01, 0.01]}},
        "task": {"horizon": 12, "spec": spec, "regions": regions},
    })


def test_until_keeps_its_left_region_from_zero_and_windows_merge():
    scenario = small_scenario(
        "(z >= -3) U[2,6] (z in [4,5]) & G[8,10] (z in [4,5]) & F[9,11] (z <= 9)",
        {"up": "z >= -3", "goal": "z in [4, 5]", "top": "z <= 9", "unused": "z in [0, 1]",
         "speed": "vz in [0, 1]"},
    )
    assert region_boxes(scenario) == [
        RegionBox("up", -3.0, math.inf, ((0, 6),)),  # G[0,2] and U'[2,6] merged
        RegionBox("goal", 4.0, 5.0, ((2, 6), (8, 10))),
        RegionBox("top", -math.inf, 9.0, ((9, 11),)),
    ]


def test_region_written_differently_still_matches_by_geometry():
    scenario = small_scenario("G[0,4] (z >= 1 & z <= 2)", {"band": "z in [1, 2]"})
    assert region_boxes(scenario) == [RegionBox("band", 1.0, 2.0, ((0, 4),))]
