"""A lane that ends and begins again (an auxiliary lane from one junction to the next, then
again): its stretches of road, the starts it refuses, the next end ahead that the planners
stop before and merge ahead of, and road departures in the gap between two stretches."""

from __future__ import annotations

import math

import numpy as np
import pytest

from muacp.models.road import LaneEnd, LaneStart, Road
from muacp.models.vehicle import VehicleGeometry
from muacp.planning.lane_ends import closure_neighbours, end_speed_cap
from muacp.planning.neighbours import Neighbours
from muacp.scenario import ScenarioError, scenario_from_dict

TWICE = Road(
    lanes=3,
    lane_width=3.7,
    lane_ends=(LaneEnd(0, 100.0), LaneEnd(0, 300.0)),
    lane_starts=(LaneStart(0, 200.0),),
)


def test_the_stretches_of_a_lane_that_ends_and_begins_again():
    assert TWICE.stretches(0) == ((-math.inf, 100.0), (200.0, 300.0))
    assert TWICE.stretches(1) == ((-math.inf, math.inf),)
    opened = {x: TWICE.is_open(0, x) for x in (50.0, 99.9, 100.0, 150.0, 200.0, 299.0, 300.0)}
    assert opened == {
        50.0: True, 99.9: True, 100.0: False, 150.0: False, 200.0: True, 299.0: True,
        300.0: False,
    }  # fmt: skip
    assert not TWICE.is_open(0, 250.0, ahead=60.0) and TWICE.is_open(0, 250.0, ahead=40.0)
    assert sorted(TWICE.closed_spans()) == [(0, 100.0, 200.0), (0, 300.0, math.inf)]
    assert [TWICE.end_of(0, x) for x in (50.0, 150.0, 250.0, 350.0)] == [100.0, 300.0, 300.0, None]
    assert [TWICE.start_of(0, x) for x in (50.0, 150.0, 250.0, 350.0)] == [None, 200.0, 200.0, None]
    assert TWICE.end_of(0) == 100.0 and TWICE.start_of(0) == 200.0  # the first of each


def test_oncoming_traffic_meets_the_marks_from_the_other_end():
    road = Road(
        lanes=2,
        oncoming_lanes=1,
        lane_starts=(LaneStart(1, 400.0), LaneStart(1, 150.0)),
        lane_ends=(LaneEnd(1, 250.0),),
    )  # -x traffic: lane 1 begins at 400 m, ends at 250 m, begins again at 150 m
    assert road.stretches(1) == ((400.0, 250.0), (150.0, -math.inf))
    assert [road.is_open(1, x) for x in (450.0, 300.0, 200.0, 100.0)] == [False, True, False, True]
    assert sorted(road.closed_spans()) == [(1, 150.0, 250.0), (1, 400.0, math.inf)]
    assert road.end_of(1, 300.0) == 250.0 and road.end_of(1, 100.0) is None


@pytest.mark.parametrize(
    ("ends", "starts", "message"),
    [
        (
            (LaneEnd(0, 100.0), LaneEnd(0, 300.0)),
            (),
            r"^lane_ends\[1\]\.lane: lane 0 already ends at 100 m and does not begin again "
            r"before 300 m$",
        ),
        (
            (LaneEnd(0, 300.0),),
            (LaneStart(0, 100.0), LaneStart(0, 200.0)),
            r"^lane_starts\[1\]\.lane: lane 0 already begins at 100 m and does not end before "
            r"200 m$",
        ),
        ((LaneEnd(0, 100.0),), (LaneStart(0, 100.0),), r"^lane_starts\[0\]\.at: lane 0 begins "),
    ],
)
def test_starts_and_ends_that_do_not_alternate_are_refused(ends, starts, message):
    with pytest.raises(ValueError, match=message):
        Road(lanes=3, lane_ends=ends, lane_starts=starts)


def _road_block():
    return {
        "lanes": 3,
        "lane_ends": [{"lane": 0, "at": 100.0}, {"lane": 0, "at": 300.0}],
        "lane_starts": [{"lane": 0, "at": 200.0}],
    }


@pytest.mark.parametrize(
    ("x", "message"),
    [
        (150.0, r"^vehicles\[1\]\.x: 150 m is before the start of lane 0 \(200 m\)$"),
        (320.0, r"^vehicles\[1\]\.x: 320 m is past the end of lane 0 \(300 m\)$"),
    ],
)
def test_a_start_between_or_past_the_stretches_is_one_line(x, message):
    vehicles = [
        {"id": "lv", "role": "LV", "lane": 1, "x": 240.0, "v": 20.0},
        {"id": "fv", "role": "FV", "lane": 0, "x": x, "v": 20.0},
    ]
    with pytest.raises(ScenarioError, match=message):
        scenario_from_dict({"name": "twice", "road": _road_block(), "vehicles": vehicles})


def test_a_vehicle_on_the_second_stretch_stops_before_its_end_not_the_first():
    geometry = VehicleGeometry()
    z0 = np.array([220.0, TWICE.lane_centre(0), 0.0, 20.0])
    cap = end_speed_cap(TWICE, 1, z0, 30, 0.05, geometry, 0.5, 6.0)
    assert cap is not None  # the first end, at 100 m, is behind it
    x, brake = 220.0, 0.5 * 6.0  # END_BRAKING of the braking limit
    gap = 300.0 - x - geometry.length / 2 - 0.5  # to the box at 300 m, d_min 0.5 m
    assert cap[0] == pytest.approx(max(math.sqrt(2 * brake * gap), 20.0))
    empty = Neighbours((), np.zeros((0, 31, 4)), np.zeros((0, 30)), None)
    seen = closure_neighbours(TWICE, 1, z0, empty, 150.0, 0.5)
    assert [d.id for d in seen.detections] == ["lane_end:0@300"]
    centre = seen.detections[0].state[0]
    assert centre == pytest.approx(310.0)  # the 20 m box from the end on


def test_an_fv_on_the_second_stretch_merges_before_its_end():
    from muacp.experiments.running.run import run_episode

    vehicles = [
        {"id": "lv", "role": "LV", "lane": 1, "x": 250.0, "v": 20.0},
        {"id": "fv", "role": "FV", "lane": 0, "x": 215.0, "v": 20.0},
    ]
    sc = scenario_from_dict(
        {
            "name": "twice",
            "steps": 140,
            "road": _road_block(),
            "solver": {"deadline": None},
            "vehicles": vehicles,
        }
    )
    episode, metrics = run_episode(sc, "muacp", seed=0)
    assert not metrics.collision and metrics.road_departures == 0
    fv = episode.states()[:, episode.ids.index("fv")]
    lane_of = np.array([sc.road.lane_of(float(y)) for y in fv[:, 1]])
    merged = np.flatnonzero(lane_of == 1)
    assert merged.size and fv[merged[0], 0] < 300.0  # in lane 1 before lane 0's second end
    assert np.all(lane_of[merged[0] :] == 1)
