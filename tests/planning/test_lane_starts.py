"""Lanes that begin (``road.lane_starts``): refused starts, the road's open stretches, road
departures before a start, and human drivers who never change into a lane before it
begins."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from muacp.models.road import LaneEnd, LaneStart, Road
from muacp.scenario import ScenarioError, scenario_from_dict

JOIN = Road(
    lanes=3, lane_width=3.7, lane_starts=(LaneStart(0, 50.0),), lane_ends=(LaneEnd(0, 160.0),)
)


@pytest.mark.parametrize(
    ("starts", "message"),
    [
        ((LaneStart(5, 10.0),), r"^lane_starts\[0\]\.lane: "),
        ((LaneStart(0, 10.0), LaneStart(0, 20.0)), r"^lane_starts\[1\]\.lane: lane 0 already"),
        ((LaneStart(0, 160.0),), r"^lane_starts\[0\]\.at: lane 0 begins where it ends \(160 m\)"),
    ],
)
def test_bad_lane_starts_are_refused(starts, message):
    with pytest.raises(ValueError, match=message):
        Road(lanes=3, lane_starts=starts, lane_ends=(LaneEnd(0, 160.0),))


def test_a_lane_is_road_from_its_start_to_its_end_in_its_direction():
    assert not JOIN.is_open(0, 49.9) and JOIN.is_open(0, 50.0) and JOIN.is_open(0, 159.0)
    assert not JOIN.is_open(0, 150.0, ahead=10.0) and not JOIN.is_open(0, 160.0)
    assert JOIN.is_open(1, -1e5) and JOIN.is_open(1, 1e5)
    assert sorted(JOIN.closed_spans()) == [(0, -math.inf, 50.0), (0, 160.0, math.inf)]
    two_way = Road(lanes=2, oncoming_lanes=1, lane_starts=(LaneStart(1, 100.0),))
    assert two_way.closed_spans() == [(1, 100.0, math.inf)]  # -x traffic begins at 100 m
    assert two_way.is_open(1, 99.0) and not two_way.is_open(1, 101.0)


def _join(vehicles):
    return {
        "name": "join",
        "road": {
            "lanes": 3,
            "lane_starts": [{"lane": 0, "at": 50.0}],
            "lane_ends": [{"lane": 0, "at": 160.0}],
        },
        "vehicles": vehicles,
    }


def test_a_start_before_a_lane_begins_or_a_target_lane_ahead_is_one_line():
    with pytest.raises(
        ScenarioError, match=r"^vehicles\[1\]\.x: 30 m is before the start of lane 0 \(50 m\)$"
    ):
        scenario_from_dict(
            _join(
                [
                    {"id": "lv", "role": "LV", "lane": 1, "x": 60, "v": 20},
                    {"id": "f", "role": "FV", "lane": 0, "x": 30, "v": 20},
                ]
            )
        )
    with pytest.raises(ScenarioError, match=r"^vehicles\[1\]\.x: 10 m is before the start"):
        scenario_from_dict(
            _join(
                [
                    {"id": "lv", "role": "LV", "lane": 1, "x": 60, "v": 20},
                    {"id": "h", "role": "HV", "lane": 0, "x": 10, "v": 20},
                ]
            )
        )
    start_lane = Road(lanes=3, lane_starts=(LaneStart(2, 80.0),))
    with pytest.raises(
        ScenarioError, match=r"^vehicles\[1\]\.target_lane: the vehicle's target lane 2 begins"
    ):
        scenario_from_dict(
            {
                "name": "added",
                "road": {"lanes": 3, "lane_starts": [{"lane": 2, "at": 80.0}]},
                "vehicles": [
                    {"id": "lv", "role": "LV", "lane": 1, "x": 60, "v": 20, "target_lane": 1},
                    {"id": "f", "role": "FV", "lane": 1, "x": 30, "v": 20, "target_lane": 2},
                ],
            }
        )
    assert start_lane.start_of(2) == 80.0 and start_lane.start_of(1) is None


def test_a_corner_in_a_lane_before_it_begins_is_a_departure():
    from muacp.experiments.measures.ground_truth import road_departures

    sc = scenario_from_dict(
        _join(
            [
                {"id": "lv", "role": "LV", "lane": 1, "x": 60, "v": 20},
                {"id": "f", "role": "FV", "lane": 0, "x": 80, "v": 20},
            ]
        )
    )
    states = np.zeros((4, 2, 4))
    states[:, 0] = [60.0, sc.road.lane_centre(1), 0.0, 20.0]
    states[:, 1] = [80.0, sc.road.lane_centre(0), 0.0, 20.0]
    states[1, 1, 0] = 51.0  # its rear 1.25 m before the start
    states[2, 1, 0] = 40.0  # all of it before the start
    episode = SimpleNamespace(scenario=sc, states=lambda: states)
    assert road_departures(episode) == 2
    states[1:3, 1, 0] = 53.0  # wholly past it
    assert road_departures(episode) == 0


def _humans_behind_a_slow_car(starts):
    return scenario_from_dict(
        {
            "name": "join_humans",
            "steps": 10,
            "road": {"lanes": 3, "lane_starts": starts},
            "vehicles": [
                {"id": "lv", "role": "LV", "lane": 2, "x": 400, "v": 20},
                {"id": "fv1", "role": "FV", "lane": 2, "x": 380, "v": 20},
                {
                    "id": "slow",
                    "role": "HV",
                    "lane": 1,
                    "x": 60,
                    "v": 10,
                    "driver": {"desired_speed": 10.0},
                },
                {
                    "id": "fast",
                    "role": "HV",
                    "lane": 1,
                    "x": 30,
                    "v": 20,
                    "driver": {"desired_speed": 25.0, "politeness": 0.0},
                },
            ],
        }
    )


def _lanes_of_fast(sc, seconds):
    from muacp.simulation.humans import HumanTraffic, place_humans

    fleet = {v.id: np.array([v.x, sc.road.lane_centre(v.lane), 0.0, v.v]) for v in sc.vehicles}
    starts, unplaced = place_humans(sc, fleet, np.random.default_rng(0))
    assert unplaced == 0
    traffic = HumanTraffic(sc, starts)
    geometry = {v.id: v.geometry for v in sc.vehicles}
    out = []
    for k in range(int(seconds / sc.dt)):
        fleet = {i: z + np.array([z[3] * sc.dt, 0, 0, 0]) for i, z in fleet.items()}
        traffic.step(fleet, geometry, k * sc.dt)
        z = traffic.states()["fast"]
        out.append((float(z[0]), sc.road.lane_of(float(z[1]))))
    return out


def test_human_drivers_never_change_into_a_lane_before_it_begins():
    free = _lanes_of_fast(_humans_behind_a_slow_car([]), 4.0)
    assert any(lane == 0 for _, lane in free)  # with lane 0 there, it overtakes on the right
    later = _lanes_of_fast(_humans_behind_a_slow_car([{"lane": 0, "at": 1000.0}]), 4.0)
    assert all(lane != 0 for _, lane in later)  # lane 0 begins far ahead: it stays out


def test_traffic_is_placed_only_where_a_lane_has_begun():
    from muacp.simulation.humans import place_humans

    sc = scenario_from_dict(
        {
            "name": "join_traffic",
            "road": {"lanes": 3, "lane_starts": [{"lane": 0, "at": 200.0}]},
            "traffic": {"density": 30.0, "extent": [0.0, 400.0]},
            "vehicles": [
                {"id": "lv", "role": "LV", "lane": 2, "x": 100, "v": 20},
                {"id": "fv1", "role": "FV", "lane": 2, "x": 80, "v": 20},
            ],
        }
    )
    fleet = {v.id: np.array([v.x, sc.road.lane_centre(v.lane), 0.0, v.v]) for v in sc.vehicles}
    starts, _ = place_humans(sc, fleet, np.random.default_rng(1))
    in_lane0 = [s for s in starts if s.lane == 0]
    assert in_lane0 and len(starts) > len(in_lane0)  # lane 0 has cars, past its start only
    assert all(s.state[0] - s.geometry.length / 2 >= 200.0 for s in in_lane0)
