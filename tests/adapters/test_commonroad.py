"""CommonRoad export, import and criticality (extra ``muacp[commonroad]``).

The exported files are judged by CommonRoad's own tools: the drivability checker's
collision checker and road boundary, and the solution checker (feasibility of the KS
trajectories, goals, collisions); the criticality measures by hand-computable episodes and
an independent Shapely distance. Without the extra, the commands refuse with the install
hint. The criticality is off by default (``result.json``'s ``criticality_computed`` says so)
and ``--criticality`` without the extra is refused before the run."""

from __future__ import annotations

import json
import logging
import math
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

from muacp.adapters.criticality import available
from muacp.cli import main
from muacp.config import Scenario, VehicleSpec
from muacp.models.footprint import polygon
from muacp.models.road import Road
from muacp.records import RunFolder
from muacp.scenario import load_scenario

HAS_COMMONROAD = available()


@pytest.fixture(scope="module")
def lane_change_run(tmp_path_factory):
    """``muacp run lane_change_3`` (the paper's 3-vehicle lane change, 100 steps), with the
    criticality when the extra is installed."""
    out = tmp_path_factory.mktemp("cr") / "run"
    args = ["run", "lane_change_3", "--quiet", "--no-figures", "--out", str(out)]
    assert main(args + ["--criticality"] * HAS_COMMONROAD) == 0
    return out


@pytest.fixture(scope="module")
def exported(lane_change_run):
    if not HAS_COMMONROAD:
        pytest.skip("needs muacp[commonroad]")
    from commonroad.common.file_reader import CommonRoadFileReader
    from commonroad.common.solution import CommonRoadSolutionReader

    out = lane_change_run.parent / "exported"
    assert main(["export", "commonroad", str(lane_change_run), "-o", str(out)]) == 0
    (scenario_file,) = [p for p in out.glob("*.xml") if not p.name.startswith("solution_")]
    (solution_file,) = out.glob("solution_*.xml")
    cr, problems = CommonRoadFileReader(str(scenario_file)).open()
    solution = CommonRoadSolutionReader.open(str(solution_file))
    return SimpleNamespace(
        dir=out, file=scenario_file, scenario=cr, problems=problems, solution=solution
    )


def test_without_the_extra_the_commands_refuse_and_result_has_no_criticality(
    lane_change_run, tmp_path, capsys
):
    result = RunFolder(lane_change_run).result()
    assert ("criticality" in result) == HAS_COMMONROAD == result["criticality_computed"]
    if HAS_COMMONROAD:
        pytest.skip("muacp[commonroad] is installed")
    capsys.readouterr()
    assert main(["export", "commonroad", str(lane_change_run)]) == 2
    assert "pip install 'muacp[commonroad]'" in capsys.readouterr().err
    assert not (lane_change_run / "commonroad").exists()
    assert main(["import", "commonroad", str(tmp_path / "x.xml")]) == 2


def test_lanelets_follow_the_road_both_directions():
    pytest.importorskip("commonroad")
    from commonroad.scenario.lanelet import LineMarking

    from muacp.adapters.commonroad import LANELET_ID0, lanelet_network

    road = Road(lanes=5, lane_width=3.5, oncoming_lanes=2)
    net = lanelet_network(road, -10.0, 95.0)
    lanes = [net.find_lanelet_by_id(LANELET_ID0 + i) for i in range(5)]
    for i, lanelet in enumerate(lanes):
        c = lanelet.center_vertices
        assert np.allclose(c[:, 1], road.lane_centre(i))
        assert math.copysign(1, c[-1, 0] - c[0, 0]) == road.direction(i)
        assert np.allclose(np.hypot(*(lanelet.left_vertices - lanelet.right_vertices).T), 3.5)
        assert np.max(np.diff(np.abs(c[:, 0]))) <= 10.0 + 1e-9
    # +x lanes: left is up; across the centre line the neighbour drives the other way
    assert lanes[2].adj_left == LANELET_ID0 + 3 and lanes[2].adj_left_same_direction is False
    assert lanes[3].adj_left == LANELET_ID0 + 2 and lanes[3].adj_left_same_direction is False
    assert lanes[3].adj_right == LANELET_ID0 + 4 and lanes[3].adj_right_same_direction
    assert lanes[0].adj_right is None and lanes[4].adj_right is None
    assert lanes[2].line_marking_left_vertices == LineMarking.SOLID  # the centre line
    assert lanes[1].line_marking_left_vertices == LineMarking.DASHED
    assert lanes[0].line_marking_right_vertices == LineMarking.SOLID  # the outer edge


def test_lanelets_have_each_lanes_own_width():
    pytest.importorskip("commonroad")
    from muacp.adapters.commonroad import LANELET_ID0, lanelet_network
    from muacp.adapters.commonroad_import import road_of

    road = Road(lanes=4, lane_widths=(3.0, 3.5, 4.0, 3.25), oncoming_lanes=1)
    net = lanelet_network(road, -10.0, 95.0)
    for i, (low, high) in enumerate([(0.0, 3.0), (3.0, 6.5), (6.5, 10.5), (10.5, 13.75)]):
        lanelet = net.find_lanelet_by_id(LANELET_ID0 + i)
        bounds = np.vstack([lanelet.left_vertices, lanelet.right_vertices])[:, 1]
        assert sorted(set(np.round(bounds, 9))) == pytest.approx([low, high])
        assert np.allclose(lanelet.center_vertices[:, 1], (low + high) / 2)
    back, frame = road_of(net)  # and read back: the same lanes, the same frame
    assert back.lane_widths == pytest.approx(road.lane_widths)
    assert back.oncoming_lanes == 1
    assert frame.to_muacp((5.0, 8.5), 0.0)[1] == pytest.approx(8.5)  # x from its first vertex


def test_ks_track_reproduces_the_yaw_rate_of_the_bicycle():
    from muacp.adapters.commonroad import KS_LF, KS_LR, ks_track
    from muacp.models.vehicle import VehicleGeometry, exact_step

    geometry = VehicleGeometry(lf=KS_LF, lr=KS_LR)
    z, states = np.array([0.0, 1.0, 0.1, 12.0]), []
    deltas = 0.05 * np.sin(np.arange(40) / 6)
    for delta in deltas:
        states.append(z)
        z = exact_step(z, np.array([0.5, delta]), geometry, 0.05)
    ks = ks_track(np.array(states), 0.05, 0.0)
    np.testing.assert_allclose(ks[:-1, 4], deltas[:-1], atol=1e-9)  # the commanded angle
    beta = np.arctan(np.tan(deltas[:-1]) * KS_LR / (KS_LF + KS_LR))
    np.testing.assert_allclose(ks[:-1, 3], np.array(states)[:-1, 3] * np.cos(beta), rtol=1e-9)


def test_export_is_a_valid_benchmark(exported, lane_change_run):
    from commonroad_dc.feasibility import solution_checker as check

    cr, problems, solution = exported.scenario, exported.problems, exported.solution
    sc = RunFolder(lane_change_run).scenario()
    assert len(cr.lanelet_network.lanelets) == sc.road.lanes
    assert {o.obstacle_id for o in cr.dynamic_obstacles} == {2000}  # the LV
    assert sorted(problems.planning_problem_dict) == [4001, 4002]  # fv1, fv2
    assert str(solution.planning_problem_solutions[0].vehicle_model.name) == "KS"
    assert solution.planning_problem_solutions[0].vehicle_type.name == "BMW_320i"
    assert check.solved_all_problems(problems, solution)
    assert check.starts_at_correct_state(solution, problems)
    assert check.goal_reached(cr, problems, solution)
    assert check.obstacle_collision(cr, problems, solution) is False
    assert check.ego_collision(cr, problems, solution) is False
    feasible = check.solution_feasible(solution, cr.dt, problems)
    assert all(result[0] for result in feasible.values())


def test_export_keeps_to_the_road(exported):
    """Road compliance by the drivability checker's road boundary (oriented rectangles,
    which need no third-party triangulation): no FV and no obstacle touches it."""
    from commonroad.prediction.prediction import TrajectoryPrediction
    from commonroad_dc.boundary.boundary import create_road_boundary_obstacle
    from commonroad_dc.collision.collision_detection.pycrcc_collision_dispatch import (
        create_collision_object,
    )
    from commonroad_dc.feasibility.vehicle_dynamics import VehicleDynamics

    _, boundary = create_road_boundary_obstacle(exported.scenario, method="obb_rectangles")
    for s in exported.solution.planning_problem_solutions:
        shape = VehicleDynamics.from_model(s.vehicle_model, s.vehicle_type).shape
        fv = create_collision_object(TrajectoryPrediction(s.trajectory, shape))
        assert not boundary.collide(fv)
    for obstacle in exported.scenario.dynamic_obstacles:
        assert not boundary.collide(create_collision_object(obstacle.prediction))
    # and the check can fail: the LV moved 2.5 m to the right runs over the road's edge
    lv = exported.scenario.dynamic_obstacles[0]
    off = [replace_position(s, dy=-2.5) for s in lv.prediction.trajectory.state_list]
    moved = TrajectoryPrediction(type(lv.prediction.trajectory)(1, off), lv.obstacle_shape)
    assert boundary.collide(create_collision_object(moved))


def replace_position(state, dx: float = 0.0, dy: float = 0.0):
    out = state.__class__(**{a: getattr(state, a) for a in state.attributes})
    out.position = state.position + np.array([dx, dy])
    return out


def test_solution_checker_catches_a_bad_solution(exported):
    from commonroad.scenario.trajectory import Trajectory
    from commonroad_dc.feasibility import solution_checker as check

    cr, problems = exported.scenario, exported.problems
    good = exported.solution.planning_problem_solutions[0]
    states = list(good.trajectory.state_list)
    jump = [replace_position(s, dx=1.0) if s.time_step == 40 else s for s in states]
    good.trajectory = Trajectory(0, jump)  # a 1 m jump: no KS input makes it
    try:
        feasible = check.solution_feasible(exported.solution, cr.dt, problems)
        assert feasible[good.planning_problem_id][0] is False
        lv = cr.dynamic_obstacles[0].prediction.trajectory.state_list
        good.trajectory = Trajectory(0, [states[0]] + [replace_position(s) for s in lv])
        with pytest.raises(check.CollisionException):  # driving inside the LV
            check.obstacle_collision(cr, problems, exported.solution)
    finally:
        good.trajectory = Trajectory(0, states)


def test_valid_solution_with_the_triangle_package(exported):
    """The solution checker's own verdict; its boundary check triangulates the road with the
    ``triangle`` package (not a muacp dependency: its licence forbids commercial use)."""
    pytest.importorskip("triangle")
    from commonroad_dc.feasibility.solution_checker import valid_solution

    assert valid_solution(exported.scenario, exported.problems, exported.solution)[0]


def test_import_gives_the_start_back_and_runs(exported, lane_change_run, tmp_path):
    from muacp.adapters.commonroad_import import scenario_from_commonroad

    original = RunFolder(lane_change_run).scenario()
    imported = scenario_from_commonroad(exported.file)
    assert imported.road == original.road and imported.dt == original.dt
    by_x = sorted(imported.vehicles, key=lambda v: -v.x)
    ref = sorted(original.vehicles, key=lambda v: -v.x)
    assert [v.role for v in by_x] == [v.role for v in ref] == ["LV", "FV", "FV"]
    assert [v.lane for v in by_x] == [v.lane for v in ref]
    assert [imported.target_lane(v) for v in by_x] == [original.target_lane(v) for v in ref]
    gaps = np.diff([v.x for v in by_x])
    np.testing.assert_allclose(gaps, np.diff([v.x for v in ref]), atol=1e-3)
    np.testing.assert_allclose([v.v for v in by_x], [v.v for v in ref], atol=1e-3)
    out = tmp_path / "imported.yaml"
    assert main(["import", "commonroad", str(exported.file), "-o", str(out)]) == 0
    assert load_scenario(out) == imported
    run = tmp_path / "run"
    args = ["run", str(exported.file), "--steps", "3", "--quiet", "--no-figures"]
    assert main([*args, "--no-criticality", "--set", "seed=4", "--out", str(run)]) == 0
    assert RunFolder(run).result()["seed"] == 4


def _write_commonroad(path, lanelets):
    from commonroad.common.file_writer import CommonRoadFileWriter, OverwriteExistingFile
    from commonroad.planning.planning_problem import PlanningProblemSet
    from commonroad.scenario.lanelet import LaneletNetwork
    from commonroad.scenario.scenario import Location
    from commonroad.scenario.scenario import Scenario as CRScenario

    cr = CRScenario(0.1)
    cr.add_objects(LaneletNetwork.create_from_lanelet_list(lanelets))
    writer = CommonRoadFileWriter(cr, PlanningProblemSet(), "t", "t", "t", set(), Location())
    writer.write_to_file(str(path), OverwriteExistingFile.ALWAYS)


def _lanelet(lid, y_right, width, xs, bend=0.0):
    from commonroad.scenario.lanelet import Lanelet

    xs = np.asarray(xs, float)
    lift = bend * ((xs - xs[0]) / (xs[-1] - xs[0])) ** 2
    right = np.column_stack([xs, y_right + lift])
    left = np.column_stack([xs, y_right + width + lift])
    if xs[-1] < xs[0]:  # driving -x: the driver's left is -y
        left, right = right, left
    return Lanelet(left, 0.5 * (left + right), right, lid)


def test_import_refuses_an_empty_road_and_left_hand_traffic(tmp_path):
    pytest.importorskip("commonroad")
    from muacp.adapters.commonroad_import import scenario_from_commonroad

    curved = tmp_path / "curved.xml"
    _write_commonroad(curved, [_lanelet(1, 0.0, 3.5, np.linspace(0, 100, 11), bend=4.0)])
    with pytest.raises(ValueError, match="no planning problem and no vehicle"):
        scenario_from_commonroad(curved)  # a curved road is read now; it has no vehicle
    left_hand = tmp_path / "left_hand.xml"  # the oncoming lane on the right of +x traffic
    _write_commonroad(
        left_hand,
        [_lanelet(1, 3.5, 3.5, [0, 100]), _lanelet(2, 0.0, 3.5, [100, 0])],
    )
    with pytest.raises(ValueError, match="left-hand traffic"):
        scenario_from_commonroad(left_hand)
    assert main(["run", str(curved), "--quiet"]) == 2


def test_import_reads_a_split_two_way_road(tmp_path):
    """Lanes split into lanelets one after another, oncoming lanes on the left."""
    pytest.importorskip("commonroad")
    from commonroad.common.file_reader import CommonRoadFileReader

    from muacp.adapters.commonroad_import import road_of

    path = tmp_path / "two_way.xml"
    parts = [
        _lanelet(1, 0.0, 3.6, [0, 50]),
        _lanelet(2, 0.0, 3.6, [50, 120]),
        _lanelet(3, 3.6, 3.6, [0, 120]),
        _lanelet(4, 7.2, 3.6, [120, 0]),
    ]
    _write_commonroad(path, parts)
    cr, _ = CommonRoadFileReader(str(path)).open()
    road, frame = road_of(cr.lanelet_network)
    assert road == Road(lanes=3, lane_width=3.6, oncoming_lanes=1)
    assert frame.to_muacp((10.0, 5.4), 0.0)[:2] == pytest.approx((10.0, 5.4))


def test_import_reads_each_lanes_own_width_on_a_straight_road(tmp_path):
    """Lanes 3.0, 3.5 and 4.0 m wide (lane 1 split in two lanelets): each its own width,
    the frame at the right edge of lane 0; a lane missing or a lane whose lanelets differ
    in width is refused."""
    pytest.importorskip("commonroad")
    from commonroad.common.file_reader import CommonRoadFileReader

    from muacp.adapters.commonroad_import import road_of

    def read(parts, name):
        path = tmp_path / f"{name}.xml"
        _write_commonroad(path, parts)
        return CommonRoadFileReader(str(path)).open()[0].lanelet_network

    parts = [
        _lanelet(1, 0.0, 3.0, [0, 120]),
        _lanelet(2, 3.0, 3.5, [0, 50]),
        _lanelet(3, 3.0, 3.5, [50, 120]),
        _lanelet(4, 6.5, 4.0, [0, 120]),
    ]
    road, frame = road_of(read(parts, "widths"))
    assert road.lanes == 3 and road.lane_widths == pytest.approx((3.0, 3.5, 4.0))
    assert road.lane_centres() == pytest.approx([1.5, 4.75, 8.5])
    assert frame.to_muacp((10.0, 8.5), 0.0)[:2] == pytest.approx((10.0, 8.5))
    missing = [parts[0], _lanelet(4, 7.0, 4.0, [0, 120])]  # a 4 m gap beside lane 0
    with pytest.raises(ValueError, match="a lane is missing between the outer ones"):
        road_of(read(missing, "missing"))
    uneven = [*parts[:2], _lanelet(3, 2.75, 4.0, [50, 120]), parts[3]]  # one centre line
    with pytest.raises(ValueError, match="lanelets: one lane's lanelets are not all"):
        road_of(read(uneven, "uneven"))


# -- criticality ---------------------------------------------------------------------------
def _two_car_episode(v_fv: float, v_lv: float, gap0: float, steps: int = 40, dt: float = 0.1):
    """An FV behind its LV in one lane, both at constant speed: bumper gap ``gap0`` [m]."""
    road = Road(lanes=2, lane_width=3.7)
    sc = Scenario(
        name="two_cars",
        vehicles=(
            VehicleSpec(id="lv", role="LV", lane=0, x=gap0 + 4.5, v=v_lv),
            VehicleSpec(id="fv", role="FV", lane=0, x=0.0, v=v_fv),
        ),
        road=road,
        dt=dt,
        steps=steps,
    )
    t = np.arange(steps + 1) * dt
    states = np.zeros((steps + 1, 2, 4))
    for k, (x0, v) in enumerate(((gap0 + 4.5, v_lv), (0.0, v_fv))):
        states[:, k] = np.column_stack([x0 + v * t, np.full_like(t, 1.85), 0 * t, 0 * t + v])
    frames = SimpleNamespace(
        ids=np.array(["lv", "fv"]),
        states=states,
        sizes=np.array([[4.5, 1.8], [4.5, 1.8]]),
        traffic_ids=np.array([], dtype=str),
        traffic_states=np.zeros((steps + 1, 0, 4)),
        traffic_sizes=np.zeros((0, 2)),
    )
    return sc, frames


@pytest.mark.skipif(not HAS_COMMONROAD, reason="needs muacp[commonroad]")
def test_criticality_of_a_closing_follower_by_hand():
    """FV at 12 m/s, 25.5 m behind an LV at 10 m/s, for 4 s: the gap ends at 17.5 m."""
    from muacp.adapters.criticality import criticality_of

    sc, frames = _two_car_episode(12.0, 10.0, 25.5)
    fv = criticality_of(sc, frames)["fv"]
    assert fv["ttc"] == pytest.approx(17.5 / 2.0, abs=0.05)  # gap / closing speed, at the end
    # CriMe's DCE stops one step before the end (module docstring): the gap at 3.9 s
    assert fv["dce"] == pytest.approx(17.7, abs=0.01)
    # the time the FV's front needs to reach where the LV's rear is now, on its recorded
    # trajectory (in whole steps): measurable only while that time is still recorded
    thw = [
        math.ceil((25.5 - 2.0 * t) / 12.0 / 0.1 - 1e-9) * 0.1
        for t in np.arange(41) * 0.1
        if t + (25.5 - 2.0 * t) / 12.0 <= 4.0 + 1e-9
    ]
    assert fv["thw"] == pytest.approx(min(thw), abs=1e-6)  # 1.8 s, at t = 2.2 s
    same = criticality_of(*_two_car_episode(10.0, 10.0, 25.5))["fv"]
    assert same["ttc"] == math.inf and same["thw"] == pytest.approx(2.55, abs=0.1)


@pytest.mark.skipif(not HAS_COMMONROAD, reason="needs muacp[commonroad]")
def test_result_json_criticality_agrees_with_shapely(lane_change_run):
    result = json.loads((lane_change_run / "result.json").read_text())
    folder = RunFolder(lane_change_run)
    frames = folder.frames()
    ids = list(map(str, frames.ids))
    assert set(result["criticality"]) == {"fv1", "fv2"}
    for vid, values in result["criticality"].items():
        k = ids.index(vid)

        def body(j, t):
            x, y, phi, _ = frames.states[t, j]
            return polygon(x, y, phi, *frames.sizes[j])

        least = min(
            body(k, t).distance(body(j, t))
            for t in range(frames.states.shape[0])
            for j in range(len(ids))
            if j != k
        )
        assert values["dce"] == pytest.approx(least, abs=0.01)
        assert values["thw"] is None or values["thw"] > 0
        assert values["ttc"] is None or values["ttc"] > 0
    assert main(["report", str(lane_change_run)]) == 0  # the report still reads the result


def test_criticality_without_the_extra_is_refused_before_the_run(tmp_path, capsys, monkeypatch):
    import muacp.adapters.criticality as criticality
    import muacp.experiments.running.run as run

    def never(*_, **__):
        raise AssertionError("simulated although --criticality cannot be computed")

    monkeypatch.setattr(criticality, "available", lambda: False)
    monkeypatch.setattr(run, "run_episode", never)
    out = tmp_path / "asked"
    assert main(["run", "lane_change_3", "--criticality", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "--criticality: needs commonroad-crime" in err and "muacp[commonroad]" in err
    assert err.count("\n") == 1 and not out.exists()


def test_criticality_is_off_unless_asked(tmp_path, capsys, monkeypatch):
    """Off by default, installed or not (CriMe is never imported), and ``--no-criticality``
    is the default spelt out; ``result.json`` and the summary say it was not computed."""
    import muacp.adapters.criticality as criticality

    def refuse(*_):
        raise AssertionError("criticality computed without --criticality")

    monkeypatch.setattr(criticality, "criticality_of", refuse)
    args = ["run", "lane_change_3", "--steps", "4", "--quiet", "--no-figures"]
    for k, flags in enumerate(([], ["--no-criticality"])):
        out = tmp_path / f"run{k}"
        capsys.readouterr()
        assert main([*args, *flags, "--out", str(out)]) == 0
        result = RunFolder(out).result()
        assert "criticality" not in result and result["criticality_computed"] is False
        assert "criticality not computed (--criticality" in capsys.readouterr().out


@pytest.mark.slow
def test_two_way_export_is_valid_too(tmp_path):
    """The paper's two-way road: oncoming fleet, lanelets the other way round."""
    if not HAS_COMMONROAD:
        pytest.skip("needs muacp[commonroad]")
    from commonroad.common.file_reader import CommonRoadFileReader
    from commonroad.common.solution import CommonRoadSolutionReader
    from commonroad_dc.feasibility import solution_checker as check

    from muacp.adapters.commonroad import export_run
    from muacp.experiments.running.outputs import write_run
    from muacp.experiments.running.run import run_episode

    sc = replace(load_scenario("two_way_6lane"), steps=90)
    episode, metrics = run_episode(sc)
    write_run(episode, metrics, tmp_path / "run", figures=False)
    files = export_run(tmp_path / "run")
    cr, problems = CommonRoadFileReader(str(files.scenario)).open()
    solution = CommonRoadSolutionReader.open(str(files.solution))
    assert len(problems.planning_problem_dict) == 4 and len(cr.dynamic_obstacles) == 2
    assert check.goal_reached(cr, problems, solution)
    assert check.obstacle_collision(cr, problems, solution) is False
    assert check.ego_collision(cr, problems, solution) is False
    feasible = check.solution_feasible(solution, cr.dt, problems)
    assert all(result[0] for result in feasible.values())


@pytest.mark.skipif(not HAS_COMMONROAD, reason="needs muacp[commonroad]")
def test_a_failing_measure_costs_only_its_values(monkeypatch, caplog):
    import commonroad_crime.measure as measures

    from muacp.adapters.criticality import criticality_of

    class Broken(measures.TTC):
        def compute(self, *args, **kwargs):
            raise RuntimeError("projection out of domain")

    monkeypatch.setattr(measures, "TTC", Broken)
    caplog.set_level(logging.WARNING, logger="muacp")  # a CLI test may have left it at ERROR
    sc, frames = _two_car_episode(12.0, 10.0, 25.5, steps=5)
    assert criticality_of(sc, frames)["fv"] == {"ttc": None, "thw": None, "dce": None}
    assert "CommonRoad-CriMe failed" in caplog.text


def _with_obstacle(path, lanelets, **state):
    """A CommonRoad file of ``lanelets`` and one car (obstacle 7) at time step 0, its
    initial state's values replaced by ``state`` in the XML text (as a hostile file)."""
    from commonroad.common.file_writer import CommonRoadFileWriter, OverwriteExistingFile
    from commonroad.geometry.shape import Rectangle
    from commonroad.planning.planning_problem import PlanningProblemSet
    from commonroad.scenario.lanelet import LaneletNetwork
    from commonroad.scenario.obstacle import DynamicObstacle, ObstacleType
    from commonroad.scenario.scenario import Location
    from commonroad.scenario.scenario import Scenario as CRScenario
    from commonroad.scenario.state import InitialState

    cr = CRScenario(0.1)
    cr.add_objects(LaneletNetwork.create_from_lanelet_list(lanelets))
    start = InitialState(
        position=np.array([10.0, 1.75]), orientation=0.0, velocity=12.5, time_step=0,
        yaw_rate=0.0, slip_angle=0.0, acceleration=0.0,
    )  # fmt: skip
    cr.add_objects(DynamicObstacle(7, ObstacleType.CAR, Rectangle(4.5, 1.8), start))
    writer = CommonRoadFileWriter(cr, PlanningProblemSet(), "t", "t", "t", set(), Location())
    writer.write_to_file(str(path), OverwriteExistingFile.ALWAYS)
    text = path.read_text()
    for old, new in state.items():
        assert old in text, old
        text = text.replace(old, new, 1)
    path.write_text(text)


@pytest.mark.parametrize(
    ("lanes", "state", "says"),
    [
        ([(0.0, 0.0)], {}, "lanelet 1: 0 m wide, a lane is wider than 0.5 m"),
        ([(0.0, 3.5)], {"<exact>12.5</exact>": "<exact>1e400</exact>"}, "obs7: velocity inf"),
        ([(0.0, 3.5)], {"<exact>12.5</exact>": "<exact>nan</exact>"}, "obs7: velocity nan"),
        ([(0.0, 3.5)], {"<x>10.0</x>": "<x>200000.0</x>"}, "obs7: x: "),
    ],
)
def test_import_refuses_a_broken_file_naming_it_and_the_part(tmp_path, capsys, lanes, state, says):
    pytest.importorskip("commonroad")
    path = tmp_path / "broken.xml"
    _with_obstacle(
        path, [_lanelet(k + 1, y, w, [0, 100]) for k, (y, w) in enumerate(lanes)], **state
    )
    capsys.readouterr()  # the writer's own warnings about the broken file it was told to write
    assert main(["import", "commonroad", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"muacp: error: {path}: ") and "\n" not in err, err
    assert says in err, err
