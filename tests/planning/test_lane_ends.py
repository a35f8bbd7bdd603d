"""Lanes that end: refused starts and targets, the static box and the stopping cap the
planners get, departures past an end, and an on-ramp where the ramp vehicle must merge."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from muacp.models.road import LaneEnd, Road
from muacp.models.vehicle import VehicleGeometry
from muacp.planning.lane_ends import CLOSURE_LENGTH, closure_neighbours, end_speed_cap
from muacp.planning.neighbours import Neighbours
from muacp.scenario import ScenarioError, load_scenario, scenario_from_dict

RAMP = Road(lanes=3, lane_width=3.7, lane_ends=(LaneEnd(0, 160.0),))


@pytest.mark.parametrize(
    ("ends", "message"),
    [
        ((LaneEnd(5, 10.0),), r"^lane_ends\[0\]\.lane: "),
        ((LaneEnd(0, 10.0), LaneEnd(0, 20.0)), r"^lane_ends\[1\]\.lane: lane 0 already ends"),
        ((LaneEnd(0, 1.0), LaneEnd(1, 1.0), LaneEnd(2, 1.0)), "^lane_ends: every lane"),
    ],
)
def test_bad_lane_ends_are_refused(ends, message):
    with pytest.raises(ValueError, match=message):
        Road(lanes=3, lane_ends=ends)


def _ramp(vehicles):
    return {
        "name": "ramp",
        "road": {"lanes": 3, "lane_ends": [{"lane": 0, "at": 160.0}]},
        "vehicles": vehicles,
    }


def test_a_start_past_the_end_or_a_target_lane_that_ends_is_one_line():
    with pytest.raises(ScenarioError, match=r"^vehicles\[1\]\.x: 170 m is past the end of lane 0"):
        scenario_from_dict(
            _ramp(
                [
                    {"id": "lv", "role": "LV", "lane": 1, "x": 50, "v": 20},
                    {"id": "f", "role": "FV", "lane": 0, "x": 170, "v": 20},
                ]
            )
        )
    with pytest.raises(
        ScenarioError, match=r"^vehicles\[0\]\.lane: the vehicle's target lane 0 ends"
    ):
        scenario_from_dict(
            _ramp(
                [
                    {"id": "lv", "role": "LV", "lane": 0, "x": 50, "v": 20},
                    {"id": "f", "role": "FV", "lane": 1, "x": 20, "v": 20},
                ]
            )
        )


def test_the_planner_sees_the_end_as_a_static_box_within_reach():
    empty = Neighbours((), np.zeros((0, 4, 4)), np.zeros((0, 3)), None, ())
    near = closure_neighbours(RAMP, 1, np.array([100.0, 1.85, 0.0, 20.0]), empty, 80.0, 0.5)
    assert [d.id for d in near.detections] == ["lane_end:0"]
    box = near.detections[0]
    assert box.state[0] - box.length / 2 == pytest.approx(160.0)  # its rear at the end
    assert box.length == CLOSURE_LENGTH and box.confidence == 1.0
    assert np.all(near.predictions[0] == near.predictions[0][0])  # it never moves
    assert near.margins.shape == (1, 3) and np.all(near.margins == 0.5)
    far = closure_neighbours(RAMP, 1, np.array([0.0, 1.85, 0.0, 20.0]), empty, 80.0, 0.5)
    assert far.detections == ()
    passed = closure_neighbours(RAMP, 1, np.array([400.0, 5.55, 0.0, 20.0]), empty, 80.0, 0.5)
    assert passed.detections == ()


def test_the_stopping_cap_stops_before_the_end_and_never_asks_the_impossible():
    geo, dt, brake = VehicleGeometry(), 0.05, 6.0
    z0 = np.array([100.0, 1.85, 0.0, 20.0])
    cap = end_speed_cap(RAMP, 1, z0, 30, dt, geo, 0.5, brake)
    k = np.arange(31)
    assert np.all(cap >= z0[3] - brake * k * dt - 1e-12)  # full braking can meet it
    x = z0[0] + np.concatenate([[0.0], np.cumsum(cap[:-1] * dt)])
    gap = 160.0 - x - geo.length / 2 - 0.5
    assert np.all(
        cap <= np.maximum(np.sqrt(2 * 3.0 * np.maximum(gap, 0.0)), z0[3] - brake * k * dt) + 1e-9
    )
    far = end_speed_cap(RAMP, 1, np.array([0.0, 1.85, 0.0, 20.0]), 30, dt, geo, 0.5, brake)
    assert np.all(far >= 20.0)  # 160 m away it does not bind at 20 m/s
    assert (
        end_speed_cap(RAMP, 1, np.array([100.0, 5.55, 0.0, 20.0]), 30, dt, geo, 0.5, brake) is None
    )


def test_a_corner_past_the_end_in_the_ended_lane_is_a_departure():
    from muacp.experiments.measures.ground_truth import road_departures

    sc = load_scenario("on_ramp_4")
    states = np.zeros((3, len(sc.vehicles), 4))
    for k, spec in enumerate(sc.vehicles):
        states[:, k] = [spec.x, sc.road.lane_centre(spec.lane), 0.0, 20.0]
    ramp = [v.id for v in sc.vehicles].index("fv2")
    states[1:, ramp, 0] = [158.0, 170.0]  # its front past the end, then all of it
    episode = SimpleNamespace(scenario=sc, states=lambda: states)
    assert road_departures(episode) == 2


@pytest.mark.slow
def test_a_lane_that_ends_forces_a_merge_before_its_end():
    from muacp.experiments.running.run import run_episode

    sc = load_scenario("on_ramp_4", {"solver.deadline": None})  # the same on a loaded machine
    episode, metrics = run_episode(sc, "muacp")
    assert metrics.success and not metrics.collision and metrics.road_departures == 0
    ramp = [v.id for v in sc.vehicles].index("fv2")
    path = episode.states()[:, ramp]
    in_ramp = path[:, 1] < sc.road.lane_width  # centre still in lane 0
    assert in_ramp[0] and not in_ramp[-1]
    front = path[in_ramp, 0] + sc.vehicles[ramp].geometry.length / 2
    assert front.max() < 160.0


@pytest.mark.slow
def test_human_drivers_leave_a_lane_before_it_ends_and_never_start_past_it():
    from muacp.experiments.running.run import run_episode

    sc = scenario_from_dict(
        {
            "name": "ramp_humans",
            "steps": 200,
            "road": {"lanes": 3, "lane_ends": [{"lane": 0, "at": 160.0}]},
            "solver": {"deadline": None},
            "traffic": {"density": 15.0, "extent": [60.0, 150.0]},
            "vehicles": [
                {"id": "lv", "role": "LV", "lane": 1, "x": 40, "v": 20},
                {"id": "fv1", "role": "FV", "lane": 2, "x": 20, "v": 20},
                {"id": "h1", "role": "HV", "lane": 0, "x": 60, "v": 18},
                {"id": "h2", "role": "HV", "lane": 0, "x": 20, "v": 20},
            ],
        }
    )
    episode, metrics = run_episode(sc, "muacp")
    assert not metrics.collision and metrics.humans["human_human"] == 0
    traffic = episode.traffic_states()
    in_ended = traffic[..., 1] < sc.road.lane_width  # centre in lane 0
    fronts = traffic[..., 0] + 2.25
    assert not np.any(in_ended & (fronts > 160.0))
    assert in_ended[0].sum() >= 2 and in_ended[-1].sum() < in_ended[0].sum()  # some left it
