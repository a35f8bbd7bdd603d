"""Real CommonRoad benchmarks (commonroad-io's own test set, tests/data/commonroad/): curved
highways import, their recorded vehicles are replayed where the file puts them, and the
planning problem's ego drives among them."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from muacp.config import RecordedVehicle
from muacp.simulation.replay import Replay, recorded_state

pytest.importorskip("commonroad")

DATA = Path(__file__).parent.parent / "data" / "commonroad"
A9 = DATA / "DEU_A9-3_1_T-1.xml"
US101 = DATA / "USA_US101-4_1_T-1.xml"
RAMP = DATA / "ZAM-Ramp-1_1-T-1.xml"


def _read(path):
    from commonroad.common.file_reader import CommonRoadFileReader

    return CommonRoadFileReader(str(path)).open()


@pytest.mark.parametrize(("path", "lanes"), [(A9, 5), (US101, 6)])  # an auxiliary lane each
def test_a_curved_highway_imports_with_its_ego_leading_and_traffic_replayed(path, lanes):
    from muacp.adapters.commonroad_import import scenario_from_commonroad

    cr, problems = _read(path)
    sc = scenario_from_commonroad(path)
    assert sc.road.curved and sc.road.lanes == lanes
    assert [v.id for v in sc.vehicles] == [f"ego{p}" for p in problems.planning_problem_dict]
    assert sc.vehicles[0].role == "LV"
    assert len(sc.recorded) == len(cr.dynamic_obstacles)
    assert "recorded vehicles replayed" in sc.description
    four = scenario_from_commonroad(path, fleet=4)
    assert len(four.vehicles) == 4 and len(four.recorded) == len(cr.dynamic_obstacles) - 3
    roles = {v.id: v.role for v in four.vehicles}
    assert [roles[f"ego{p}"] for p in problems.planning_problem_dict] == ["LV"]
    assert sorted(roles.values()) == ["FV", "FV", "FV", "LV"]


def test_replayed_positions_equal_the_xml_at_the_recorded_times():
    from muacp.adapters.commonroad_import import scenario_from_commonroad

    cr, _ = _read(US101)
    sc = scenario_from_commonroad(US101)
    replay = Replay(sc.recorded)
    obstacles = {f"obs{o.obstacle_id}": o for o in cr.dynamic_obstacles}
    checked = 0
    for rec in sc.recorded:
        obstacle = obstacles[rec.id]
        for state in obstacle.prediction.trajectory.state_list[::3]:
            t = state.time_step * cr.dt
            world = sc.road.to_world(replay.states(t)[rec.id])
            assert world[:2] == pytest.approx(np.asarray(state.position), abs=1e-3)
            assert world[3] == pytest.approx(state.velocity, abs=1e-6)
            checked += 1
    assert checked > 20


def test_a_replay_interpolates_between_records_and_drives_on_past_them():
    rec = RecordedVehicle("r", ((0.0, 1.0, 0.0, 10.0), (1.0, 1.2, 0.0, 12.0)), start=0.5, step=0.1)
    assert recorded_state(rec, 0.55) == pytest.approx([0.5, 1.1, 0.0, 11.0])
    assert recorded_state(rec, 0.6) == pytest.approx([1.0, 1.2, 0.0, 12.0])
    assert recorded_state(rec, 0.7) == pytest.approx([2.2, 1.2, 0.0, 12.0])  # on at 12 m/s
    assert recorded_state(rec, 0.3) == pytest.approx([-2.0, 1.0, 0.0, 10.0])  # back at 10 m/s


@pytest.mark.parametrize("path", [A9, US101])
def test_the_ego_drives_the_real_road_among_replayed_traffic(path):
    from muacp.adapters.commonroad_import import scenario_from_commonroad
    from muacp.experiments.running.run import run_episode

    sc = scenario_from_commonroad(path)
    sc = replace(sc, solver=replace(sc.solver, deadline=None))  # the same on a loaded machine
    episode, metrics = run_episode(sc, "muacp")
    assert not metrics.collision and metrics.road_departures == 0
    assert set(episode.traffic_ids) == {r.id for r in sc.recorded}
    assert metrics.humans is not None and metrics.humans["vehicles"] == len(sc.recorded)


def test_a_bad_fleet_size_is_one_line(capsys):
    from muacp.cli import main

    assert main(["run", str(A9), "--fleet", "99", "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--fleet: must be in [1, 10], got 99" in err[0]
    assert main(["run", "lane_change_3", "--fleet", "2", "--quiet"]) == 2
    assert "--fleet: applies to a CommonRoad file" in capsys.readouterr().err


def test_a_bent_lanelet_becomes_a_curved_road_through_its_right_edge():
    from commonroad.scenario.lanelet import Lanelet, LaneletNetwork

    from muacp.adapters.commonroad_import import curved_road_of

    xs = np.linspace(0.0, 100.0, 21)
    lift = 4.0 * (xs / 100.0) ** 2
    right = np.column_stack([xs, lift])
    left = np.column_stack([xs, lift + 3.5])
    network = LaneletNetwork.create_from_lanelet_list([Lanelet(left, (left + right) / 2, right, 1)])
    road, frame, read = curved_road_of(network, np.array([50.0, 2.75]))
    assert road.curved and road.lanes == 1 and road.lane_width == pytest.approx(3.5, abs=0.05)
    assert read["lanelets"] == [[1]]
    s, d, _ = frame.to_muacp(np.array([50.0, 1.0 + 1.75]), 0.0)
    assert s == pytest.approx(50.0, abs=0.5) and d == pytest.approx(1.75, abs=0.05)
    with pytest.raises(ValueError, match="no lanelet under"):
        curved_road_of(network, np.array([50.0, 40.0]))


def test_a_benchmark_run_writes_a_solution_commonroads_checkers_accept(tmp_path):
    pytest.importorskip("commonroad_dc")
    import json

    from muacp.cli import main

    out = tmp_path / "run"
    args = ["run", str(US101), "--out", str(out), "--quiet", "--no-figures"]
    assert main([*args, "--set", "solver.deadline=null"]) == 0
    block = json.loads((out / "result.json").read_text())["commonroad"]
    assert block["benchmark"] == "USA_US101-4_1_T-1" and block["problems"] == [458]
    assert block["feasible"] and block["collision_free"] and block["goal_reached"]
    assert block["cost"]["458"] > 0.0
    assert (out / "commonroad" / "solution_USA_US101-4_1_T-1.xml").is_file()


def test_the_a9s_auxiliary_lane_ends_and_begins_again_where_its_lanelets_do():
    from muacp.adapters.commonroad_import import scenario_from_commonroad

    cr, _ = _read(A9)
    road = scenario_from_commonroad(A9).road
    assert len(road.stretches(0)) == 2  # two junctions' auxiliary lanes, one lane
    (a0, a1), (b0, b1) = road.stretches(0)

    def lanelets_at(s):  # commonroad-io's own lookup, at lane 0's centre
        world = road.to_world(np.array([s, road.lane_centre(0), 0.0, 0.0]))[:2]
        return cr.lanelet_network.find_lanelet_by_position([world])[0]

    for s in (a0 + 5.0, 0.5 * (a0 + a1), a1 - 5.0, b0 + 5.0, 0.5 * (b0 + b1), b1 - 5.0):
        assert road.is_open(0, s) and lanelets_at(s)  # road where a lanelet is
    assert not road.is_open(0, 0.5 * (a1 + b0)) and not lanelets_at(0.5 * (a1 + b0))


def test_the_reference_line_of_a_real_map_is_smooth_and_near_its_edge():
    from muacp.adapters.commonroad_import import scenario_from_commonroad

    sc = scenario_from_commonroad(A9)
    line = sc.road.line
    assert np.max(np.abs(line.curvature(np.arange(0.0, line.length, 0.5)))) < 1e-3
    pts = np.asarray(sc.road.path.points)
    offsets = line.to_frenet(np.column_stack([pts, np.zeros(len(pts))]))[:, 1]
    assert np.sqrt(np.mean(offsets**2)) < 0.06 and np.max(np.abs(offsets)) < 0.25
    assert sc.dt == 0.05 and sc.steps == 4 * 30  # the records' 0.2 s, planned at 0.05 s


def test_a_junction_is_refused_with_one_line():
    from commonroad.scenario.lanelet import Lanelet, LaneletNetwork

    from muacp.adapters.commonroad_import import curved_road_of

    def lanelet(lid, start, end, width=3.5):
        start, end = np.asarray(start, float), np.asarray(end, float)
        e = (end - start) / np.linalg.norm(end - start)
        n = np.array([-e[1], e[0]])
        u = np.linspace(0.0, 1.0, 11)[:, None]
        right = start + u * (end - start)
        return Lanelet(right + width * n, right + 0.5 * width * n, right, lid)

    road = lanelet(1, (0.0, 0.0), (200.0, 0.0))
    crossing = lanelet(2, (100.0, -30.0), (100.0, 30.0))
    network = LaneletNetwork.create_from_lanelet_list([road, crossing])
    with pytest.raises(ValueError, match=r"^lanelet 2: crosses the road \(a junction"):
        curved_road_of(network, np.array([50.0, 1.75]))
    ramp = lanelet(3, (60.0, -20.0), (120.0, -3.6))  # joins from the right, outside the road
    ok, _, _ = curved_road_of(LaneletNetwork.create_from_lanelet_list([road, ramp]), [50.0, 1.75])
    assert ok.lanes == 1


def test_without_the_checker_the_result_says_the_solution_was_not_checked(tmp_path, monkeypatch):
    import json

    from muacp.adapters import commonroad_solution

    monkeypatch.setattr(commonroad_solution, "checker_available", lambda: False)
    (tmp_path / "result.json").write_text(json.dumps({"success": True}))
    commonroad_solution.solution_writer(US101)(tmp_path)
    block = json.loads((tmp_path / "result.json").read_text())["commonroad"]
    assert "not installed" in block["error"] and "feasible" not in block


def test_import_writes_a_scenario_with_its_fleet_and_recorded_traffic(tmp_path):
    from muacp.cli import main
    from muacp.scenario import load_scenario

    out = tmp_path / "a9.yaml"
    assert main(["import", "commonroad", str(A9), "--fleet", "2", "-o", str(out), "-q"]) == 0
    sc = load_scenario(out)
    assert len(sc.vehicles) == 2 and len(sc.recorded) == 8 and sc.road.curved
    assert sc.road.path.smoothing == pytest.approx(0.05)


def test_an_on_ramp_beside_the_road_is_a_lane_that_begins_and_ends():
    """The reactive planner's example on-ramp: two main lanes, and from x = 20 m to 160 m an
    acceleration lane on their right, reached by a bent ramp (lanelet 2) and left by a taper
    (lanelet 4). The acceleration lane is lane 0, from where the ramp runs within a quarter
    lane of its centre to where the taper leaves it."""
    from muacp.adapters.commonroad_import import scenario_from_commonroad

    cr, _ = _read(RAMP)
    sc = scenario_from_commonroad(RAMP)
    road = sc.road
    assert road.lanes == 3 and road.lane_width == pytest.approx(3.5)
    (start,) = road.lane_starts
    (end,) = road.lane_ends
    assert start.lane == 0 and end.lane == 0
    # the ramp's centre comes within 3.5 / 4 m of the lane's (y = -1.75 m) a few metres
    # before x = 20 m; the taper leaves it within a few metres after x = 160 m
    assert 0.0 < start.at < 20.0 and 160.0 < end.at < 170.0
    world = road.to_world(np.array([[100.0, road.lane_centre(0), 0.0]]))[0]
    assert world[:2] == pytest.approx([100.0, -1.75], abs=0.02)  # lane 0 is the ramp's lane
    assert sc.vehicles[0].id == "ego1" and sc.vehicles[0].lane == 1
    ramp_car = next(r for r in sc.recorded if r.id == "obs15")
    assert road.lane_of(ramp_car.states[0][1]) == 0  # recorded on the acceleration lane
    assert "lane 0 (lanelets [2, 3, 4])" in sc.description
    four = scenario_from_commonroad(RAMP, fleet=4)  # every vehicle planned: the ego leads
    assert {v.id: v.role for v in four.vehicles}["ego1"] == "LV" and not four.recorded


def test_an_ego_from_rest_cruises_at_the_speed_that_reaches_its_goal_in_time():
    from types import SimpleNamespace as NS

    from muacp.adapters.commonroad_import import goal_speed

    state = NS(time_step=NS(start=0, end=100), velocity=NS(start=0.0, end=50.0))
    # 50 m ahead, the time interval's middle at 5 s (steps of 0.1 s): 10 m/s
    assert goal_speed(state, 50.0, 0.0, 0.1) == pytest.approx(10.0)
    assert goal_speed(state, 50.0, 6.0, 0.1) is None  # 6 m/s covers 60 m in 10 s
    assert goal_speed(
        NS(time_step=NS(start=0, end=100), velocity=NS(start=0.0, end=4.0)), 50.0, 0.0, 0.1
    ) == pytest.approx(4.0)  # the goal's velocity caps it
    assert goal_speed(NS(time_step=NS(start=0, end=100)), -5.0, 0.0, 0.1) is None  # behind


def test_the_on_ramp_benchmark_reaches_its_goal_and_passes_the_checkers(tmp_path):
    pytest.importorskip("commonroad_dc")
    import json

    from muacp.adapters.commonroad_import import scenario_from_commonroad
    from muacp.cli import main

    lv = scenario_from_commonroad(RAMP).vehicles[0]
    assert lv.v == 0.0 and lv.speed == pytest.approx(10.0)  # from rest, to x = 50 m by 5 s
    out = tmp_path / "run"
    args = ["run", str(RAMP), "--out", str(out), "--quiet", "--no-figures"]
    assert main([*args, "--set", "solver.deadline=null"]) == 0
    block = json.loads((out / "result.json").read_text())["commonroad"]
    assert block["feasible"] and block["collision_free"] and block["goal_reached"]


def test_us101_lanes_take_their_lanelets_mean_widths_and_centres():
    """US-101's lanes are 3.3 to 3.8 m wide: each muacp lane has the mean width of its
    lanelets' vertices (the auxiliary lane beside the road their median), computed here from
    commonroad-io, and its centre runs on its lanelets' centre line."""
    import shapely

    from muacp.adapters.commonroad_import import scenario_from_commonroad

    cr, problems = _read(US101)
    net = cr.lanelet_network
    start = next(iter(problems.planning_problem_dict.values())).initial_state.position
    lanelet = net.find_lanelet_by_id(net.find_lanelet_by_position([start])[0][0])
    while lanelet.adj_right is not None and lanelet.adj_right_same_direction:
        lanelet = net.find_lanelet_by_id(lanelet.adj_right)
    section = [lanelet]  # right to left
    while section[-1].adj_left is not None and section[-1].adj_left_same_direction:
        section.append(net.find_lanelet_by_id(section[-1].adj_left))

    def chain(lanelet_id):  # one lane's lanelets, first to last
        ids = [lanelet_id]
        while net.find_lanelet_by_id(ids[0]).predecessor:
            ids.insert(0, net.find_lanelet_by_id(ids[0]).predecessor[0])
        while net.find_lanelet_by_id(ids[-1]).successor:
            ids.append(net.find_lanelet_by_id(ids[-1]).successor[0])
        return ids

    def widths(ids):
        parts = [net.find_lanelet_by_id(i) for i in ids]
        return np.concatenate([np.hypot(*(p.left_vertices - p.right_vertices).T) for p in parts])

    lanes = [chain(s.lanelet_id) for s in section]
    beside = next(
        net.find_lanelet_by_id(i).adj_right
        for i in lanes[0]
        if net.find_lanelet_by_id(i).adj_right is not None
    )
    side = chain(beside)  # the auxiliary lane right of the carriageway
    expected = [np.median(widths(side))] + [np.mean(widths(ids)) for ids in lanes]
    road = scenario_from_commonroad(US101).road
    assert road.lane_widths == pytest.approx(expected, abs=1e-4)
    assert max(expected) - min(expected) > 0.4  # truly of different widths
    s = np.linspace(5.0, road.line.length - 5.0, 40)
    for k, ids in enumerate(lanes, start=1):
        line = shapely.LineString(
            np.vstack([net.find_lanelet_by_id(i).center_vertices for i in ids])
        )
        centre = road.to_world(np.column_stack([s, np.full_like(s, road.lane_centre(k)), 0 * s]))
        off = [line.distance(shapely.Point(p)) for p in centre[:, :2]]
        assert np.median(off) < 0.1, (k, np.median(off))  # one mean width: 0.35-0.56 m off
