"""Oncoming lanes of a curved CommonRoad map: a two-way road on an arc of radius 400 m, built
with commonroad-io, and the reactive planner's two-way rural road (tests/data/commonroad/),
checked against the lanelets' own vertices."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("commonroad")

RADIUS = 400.0
"""Radius of the road's right edge [m]; the road bends left about (0, RADIUS)."""
WIDTH, ONCOMING = 3.5, 3.25
"""Widths of the two lanes of the ego's direction and of the oncoming lane [m]."""


def _arc(radius, a0, a1):
    """Points of the circle of ``radius`` about (0, RADIUS) from angle ``a0`` to ``a1``, about
    a metre apart on the road's edge (angle 0 is the origin for RADIUS, heading +x)."""
    n = max(2, int(abs(a1 - a0) * RADIUS) + 1)
    t = np.linspace(a0, a1, n)[:, None]
    return np.hstack([radius * np.sin(t), RADIUS - radius * np.cos(t)])


def _lanelet(lid, inner, width, a0, a1, **links):
    """A lanelet between radii ``inner`` and ``inner - width`` (the latter on the driver's
    left when ``a0 < a1``), driven from angle ``a0`` to ``a1``."""
    from commonroad.scenario.lanelet import Lanelet

    right, left = _arc(inner, a0, a1), _arc(inner - width, a0, a1)
    if a1 < a0:  # driving the other way round: the driver's left is outside
        left, right = right, left
    return Lanelet(left, 0.5 * (left + right), right, lid, **links)


def _two_way(cuts, oncoming):
    """Two lanes of the road's direction cut at the angles ``cuts`` (sections of lanelets 10k
    + 1 and 10k + 2) and one oncoming lane beside it wherever ``oncoming`` (section indices
    -> lanelet id 10k + 3) says: a network of ``LaneletNetwork``."""
    from commonroad.scenario.lanelet import LaneletNetwork

    out = []
    for k, (a0, a1) in enumerate(zip(cuts[:-1], cuts[1:], strict=True)):
        first, last = k == 0, k == len(cuts) - 2
        ids = [10 * k + 1, 10 * k + 2, 10 * k + 3]
        pre = [] if first else [10 * (k - 1) + 1, 10 * (k - 1) + 2]
        suc = [] if last else [10 * (k + 1) + 1, 10 * (k + 1) + 2]
        two = k in oncoming
        out.append(
            _lanelet(ids[0], RADIUS, WIDTH, a0, a1, predecessor=pre[:1], successor=suc[:1],
                     adjacent_left=ids[1], adjacent_left_same_direction=True)
        )  # fmt: skip
        out.append(
            _lanelet(ids[1], RADIUS - WIDTH, WIDTH, a0, a1, predecessor=pre[1:], successor=suc[1:],
                     adjacent_right=ids[0], adjacent_right_same_direction=True,
                     adjacent_left=ids[2] if two else None,
                     adjacent_left_same_direction=False if two else None)
        )  # fmt: skip
        if two:  # driven from a1 to a0; its successor is the oncoming lanelet of section k-1
            out.append(
                _lanelet(ids[2], RADIUS - 2 * WIDTH, ONCOMING, a1, a0,
                         predecessor=[10 * (k + 1) + 3] if k + 1 in oncoming else [],
                         successor=[10 * (k - 1) + 3] if k - 1 in oncoming else [],
                         adjacent_left=ids[1], adjacent_left_same_direction=False)
            )  # fmt: skip
    return LaneletNetwork.create_from_lanelet_list(out)


def test_the_reactive_planners_two_way_rural_road_keeps_its_oncoming_lane():
    """ZAM_Over-1_1 (the CommonRoad reactive planner's overtaking example): a two-way road of
    one 3.25 m lane each way, 201 m, bending by 0.4 rad; lanelet 1001 is 1000's neighbour of
    the other direction. Each muacp lane runs on its lanelet's centre vertices."""
    from commonroad.common.file_reader import CommonRoadFileReader

    from muacp.adapters.commonroad_import import scenario_from_commonroad

    path = Path(__file__).parent.parent / "data" / "commonroad" / "ZAM_Over-1_1.xml"
    network = CommonRoadFileReader(str(path)).open()[0].lanelet_network
    sc = scenario_from_commonroad(path)
    road = sc.road
    assert road.curved and road.lanes == 2 and road.oncoming_lanes == 1
    assert road.lane_width == pytest.approx(3.25, abs=1e-3) and road.uniform
    assert [road.direction(0), road.direction(1)] == [1, -1]
    assert not road.lane_starts and not road.lane_ends
    assert "oncoming lane 1 (lanelets [1001])" in sc.description
    for lane, lanelet_id in ((0, 1000), (1, 1001)):
        centre = np.asarray(network.find_lanelet_by_id(lanelet_id).center_vertices)
        d = _distance(centre, _lane_line(road, lane))
        assert np.median(d) < 0.01 and d.max() < 0.1, lanelet_id
    c = np.asarray(network.find_lanelet_by_id(1001).center_vertices)
    for j in range(10, len(c) - 10, 20):  # heading along lanelet 1001: the lane's, pi
        own = np.arctan2(*(c[j + 1] - c[j])[::-1])
        s, d, phi = sc.road.to_frenet(np.array([*c[j], own]))
        assert road.lane_of(d) == 1 and abs(_wrap(phi - road.heading(1))) < 0.01


def _start():
    return _arc(RADIUS - 0.5 * WIDTH, 0.05, 0.05)[0]


def _lane_line(road, lane):
    """World points of ``lane``'s centre, every 0.25 m along the road."""
    s = np.arange(0.0, road.line.length, 0.25)
    return road.to_world(np.column_stack([s, np.full_like(s, road.lane_centre(lane)), 0 * s]))


def _wrap(angle):
    return float(np.remainder(angle + np.pi, 2 * np.pi) - np.pi)


def _distance(points, line):
    """Distance of each of ``points`` to the polyline ``line`` [m]."""
    import shapely

    return shapely.distance(shapely.points(points), shapely.LineString(line[:, :2]))


def test_a_curved_two_way_road_takes_its_oncoming_lane_with_its_own_width():
    from muacp.adapters.commonroad_import import curved_road_of

    network = _two_way([0.0, 0.5, 1.0], {0, 1})  # 400 m, two sections
    road, frame, read = curved_road_of(network, _start())
    assert road.lanes == 3 and road.oncoming_lanes == 1
    assert road.lane_widths == pytest.approx((WIDTH, WIDTH, ONCOMING), abs=1e-3)
    assert [road.direction(k) for k in range(3)] == [1, 1, -1]
    assert not road.lane_starts and not road.lane_ends
    assert road.line.length == pytest.approx(RADIUS, abs=0.5)
    assert read["oncoming"] == [(2, read["oncoming"][0][1], [3, 13])]
    # each lane's centre runs on its lanelets' centre vertices: as near as the reference line
    # runs to the right edge (it smooths by 5 cm RMS, up to 0.2 m at its very ends)
    medians = []
    for lane, ids in enumerate([(1, 11), (2, 12), (3, 13)]):
        line = _lane_line(road, lane)
        for i in ids:
            d = _distance(np.asarray(network.find_lanelet_by_id(i).center_vertices), line)
            assert np.median(d) < 0.06 and np.percentile(d, 95) < 0.1 and d.max() < 0.25
            medians.append(np.median(d))
    assert np.ptp(medians[0::2]) < 0.002 and np.ptp(medians[1::2]) < 0.002  # lane 2 as lane 0
    # a car heading along the oncoming lanelet: muacp's heading of the lane, pi
    lanelet = network.find_lanelet_by_id(13)
    c = np.asarray(lanelet.center_vertices)
    for j in range(5, len(c) - 5, 40):
        own = np.arctan2(*(c[j + 1] - c[j])[::-1])
        s, d, phi = frame.to_muacp(c[j], own)
        assert road.lane_of(d) == 2 and abs(_wrap(phi - road.heading(2))) < 0.01
        world = road.to_world(np.array([s, road.lane_centre(2), road.heading(2)]))
        assert abs(_wrap(world[2] - own)) < 0.01


def test_an_oncoming_lane_beside_part_of_the_road_ends_and_begins_again():
    from muacp.adapters.commonroad_import import curved_road_of

    cuts = [0.0, 0.125, 0.375, 0.625, 0.875, 1.0]  # 0, 50, 150, 250, 350, 400 m
    road, _, read = curved_road_of(_two_way(cuts, {1, 3}), _start())
    assert road.oncoming_lanes == 1 and road.lanes == 3
    # its traffic comes from 400 m: road from 350 to 250 m and again from 150 to 50 m
    stretches = road.stretches(2)
    assert len(stretches) == 2
    assert np.ravel(stretches) == pytest.approx([350.0, 250.0, 150.0, 50.0], abs=0.5)
    assert road.width_of(2) == pytest.approx(ONCOMING, abs=1e-3)
    assert road.is_open(2, 300.0) and not road.is_open(2, 200.0) and not road.is_open(2, 20.0)
    assert sorted(i for i in read["oncoming"][0][2]) == [13, 33]


def test_an_oncoming_lanelet_that_turns_across_the_road_is_refused_as_a_junction():
    """A left turn of the oncoming traffic: a successor of oncoming lanelet 13 that runs
    beside the road for 20 m from 300 m, then turns across the ego's lanes."""
    from commonroad.scenario.lanelet import Lanelet, LaneletNetwork

    from muacp.adapters.commonroad_import import curved_road_of

    network = _two_way([0.0, 0.5, 1.0], {0, 1})
    beside = _arc(RADIUS - 2 * WIDTH - 0.5 * ONCOMING, 0.75, 0.7)
    out = (beside[-1] - (0.0, RADIUS)) / np.linalg.norm(beside[-1] - (0.0, RADIUS))
    centre = np.vstack([beside, beside[-1] + np.arange(1.0, 31.0)[:, None] * out])
    tangent = np.gradient(centre, axis=0)
    normal = np.column_stack([-tangent[:, 1], tangent[:, 0]])
    normal /= np.linalg.norm(normal, axis=1)[:, None]
    half = 0.5 * ONCOMING * normal
    turn = Lanelet(centre + half, centre, centre - half, 50, predecessor=[13])
    lanelets = [*network.lanelets, turn]
    for lanelet in lanelets:
        if lanelet.lanelet_id == 13:
            lanelet.successor = [3, 50]  # the turn branches off beside it
    with pytest.raises(ValueError, match=r"^lanelet 50: crosses the road \(a junction"):
        curved_road_of(LaneletNetwork.create_from_lanelet_list(lanelets), _start())


def test_oncoming_lanelets_away_from_the_road_are_left_out_and_the_description_says_so():
    from types import SimpleNamespace as NS

    from commonroad.scenario.lanelet import LaneletNetwork

    from muacp.adapters.commonroad_import import _read_road

    ours = _lanelet(1, RADIUS, WIDTH, 0.0, 1.0, adjacent_left=2,
                    adjacent_left_same_direction=False)  # fmt: skip
    # CommonRoad's neighbour of lanelet 1, but 10 m beyond its edge
    far = _lanelet(2, RADIUS - WIDTH - 10.0, ONCOMING, 1.0, 0.0, adjacent_left=1,
                   adjacent_left_same_direction=False)  # fmt: skip
    cr = NS(lanelet_network=LaneletNetwork.create_from_lanelet_list([ours, far]))
    problems = NS(planning_problem_dict={1: NS(initial_state=NS(position=_start()))})
    road, _, note = _read_road(cr, problems, 0.2)
    assert road.lanes == 1 and road.oncoming_lanes == 0
    assert note.endswith("; oncoming lanes left out (lanelets [2]: do not run beside the road)")


def test_oncoming_lanes_on_the_right_are_refused_with_one_line():
    from commonroad.scenario.lanelet import LaneletNetwork

    from muacp.adapters.commonroad_import import curved_road_of

    ours = _lanelet(1, RADIUS - ONCOMING, WIDTH, 0.0, 1.0, adjacent_right=2,
                    adjacent_right_same_direction=False)  # fmt: skip
    theirs = _lanelet(2, RADIUS, ONCOMING, 1.0, 0.0, adjacent_right=1,
                      adjacent_right_same_direction=False)  # fmt: skip
    network = LaneletNetwork.create_from_lanelet_list([ours, theirs])
    start = _arc(RADIUS - ONCOMING - 0.5 * WIDTH, 0.05, 0.05)[0]
    with pytest.raises(ValueError, match=r"^lanelet 2: oncoming lanes on the right of the road"):
        curved_road_of(network, start)


def _benchmark(path, network):
    """A CommonRoad benchmark on ``network``: the ego on lane 0 at 20 m, 15 m/s, its goal 60 m
    on within 5 s; a car recorded on the oncoming lane (obstacle 7), from 90 m towards the
    ego at 15 m/s for 4 s: they pass after 2.3 s."""
    from commonroad.common.file_writer import CommonRoadFileWriter, OverwriteExistingFile
    from commonroad.common.util import Interval
    from commonroad.geometry.shape import Rectangle
    from commonroad.planning.goal import GoalRegion
    from commonroad.planning.planning_problem import PlanningProblem, PlanningProblemSet
    from commonroad.prediction.prediction import TrajectoryPrediction
    from commonroad.scenario.obstacle import DynamicObstacle, ObstacleType
    from commonroad.scenario.scenario import Location, ScenarioID
    from commonroad.scenario.scenario import Scenario as CRScenario
    from commonroad.scenario.state import CustomState, InitialState, KSState
    from commonroad.scenario.trajectory import Trajectory

    cr = CRScenario(0.1, ScenarioID(map_name="TwoWay", map_id=1))
    cr.add_objects(network)
    r = RADIUS - 2 * WIDTH - 0.5 * ONCOMING

    def state(kind, k):
        t = 90.0 / RADIUS - 1.5 * k / r  # from 90 m, 1.5 m a step along its centre
        p = _arc(r, t, t)[0]
        return kind(position=p, orientation=t + np.pi, velocity=15.0, time_step=k,
                    **({"steering_angle": 0.0} if kind is KSState else
                       {"yaw_rate": 0.0, "slip_angle": 0.0, "acceleration": 0.0}))  # fmt: skip

    shape = Rectangle(4.5, 1.8)
    rows = [state(KSState, k) for k in range(1, 41)]
    cr.add_objects(
        DynamicObstacle(7, ObstacleType.CAR, shape, state(InitialState, 0),
                        TrajectoryPrediction(Trajectory(1, rows), shape))
    )  # fmt: skip
    ego = InitialState(position=_arc(RADIUS - 0.5 * WIDTH, 0.05, 0.05)[0], orientation=0.05,
                       velocity=15.0, time_step=0, yaw_rate=0.0, slip_angle=0.0,
                       acceleration=0.0)  # fmt: skip
    goal_at = _arc(RADIUS - 0.5 * WIDTH, 0.2, 0.2)[0]
    goal = GoalRegion([CustomState(
        position=Rectangle(10.0, 3.0, center=goal_at, orientation=0.2), time_step=Interval(0, 50)
    )])  # fmt: skip
    problems = PlanningProblemSet([PlanningProblem(1, ego, goal)])
    writer = CommonRoadFileWriter(cr, problems, "t", "t", "t", set(), Location())
    writer.write_to_file(str(path), OverwriteExistingFile.ALWAYS)


@pytest.mark.slow
def test_a_car_recorded_on_the_oncoming_lanelet_is_replayed_in_its_lane_past_the_ego(tmp_path):
    from muacp.adapters.commonroad_import import scenario_from_commonroad
    from muacp.experiments.running.run import run_episode

    path = tmp_path / "ZAM_TwoWay-1_1_T-1.xml"
    _benchmark(path, _two_way([0.0, 0.5, 1.0], {0, 1}))
    sc = scenario_from_commonroad(path)
    road = sc.road
    assert road.oncoming_lanes == 1 and [v.id for v in sc.vehicles] == ["ego1"]
    assert "oncoming lane 2 (lanelets [3, 13])" in sc.description
    (car,) = sc.recorded
    low, high = road.edge(2), road.edge(3)
    for s, d, phi, _ in car.states:  # in its lane's band, heading -s
        assert low + 0.9 < d < high - 0.9 and abs(_wrap(phi - np.pi)) < 0.01, (s, d)
    sc = replace(sc, steps=60, solver=replace(sc.solver, deadline=None))
    episode, metrics = run_episode(sc, "muacp")
    assert not metrics.collision and metrics.road_departures == 0
    assert metrics.line_crossings == 0
    assert metrics.humans is not None and metrics.humans["vehicles"] == 1
    traffic, ego = episode.traffic_states()[:, 0], episode.states()[:, 0]
    assert sc.dt == 0.05 and traffic[-1, 0] < ego[-1, 0] - 10.0  # it passed the ego
    assert np.all((traffic[:, 1] > low + 0.9) & (traffic[:, 1] < high - 0.9))
    assert np.all(ego[:, 1] < low - 0.8)  # the ego kept to its own carriageway


@pytest.mark.slow
def test_a_car_taken_over_on_the_oncoming_lane_is_a_fleet_of_its_own(tmp_path):
    from muacp.adapters.commonroad_import import scenario_from_commonroad
    from muacp.cli import main
    from muacp.experiments.running.run import run_episode
    from muacp.scenario import load_scenario

    path = tmp_path / "ZAM_TwoWay-1_1_T-1.xml"
    _benchmark(path, _two_way([0.0, 0.5, 1.0], {0, 1}))
    sc = scenario_from_commonroad(path, fleet=2)
    assert [(v.id, v.fleet, v.lane, v.role) for v in sc.vehicles] == [
        ("ego1", "A", 0, "LV"),
        ("obs7", "B", 2, "LV"),
    ]
    out = tmp_path / "two_way.yaml"
    assert main(["import", "commonroad", str(path), "--fleet", "2", "-o", str(out), "-q"]) == 0
    assert load_scenario(out).road == sc.road
    sc = replace(sc, steps=60, solver=replace(sc.solver, deadline=None))
    episode, metrics = run_episode(sc, "muacp")
    assert not metrics.collision and metrics.road_departures == 0
    assert metrics.line_crossings == 0
    z = episode.states()
    assert z[-1, 1, 0] < z[-1, 0, 0] - 10.0  # they passed each other
