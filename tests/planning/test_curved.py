"""The MPC on a curved road: stage frames keep OBCA distances exact, the curvature under the
horizon, and a whole episode on a bend checked on world-frame footprints (Shapely)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import shapely

from muacp.models.curvilinear import RoadPath, Segment
from muacp.models.footprint import corners
from muacp.models.road import Road
from muacp.planning.curved import anchors, horizon_curvature, stage_poses
from muacp.planning.obca import separating_planes

BEND = Road(
    lanes=3,
    lane_width=3.7,
    path=RoadPath(segments=(Segment(50.0), Segment(400.0, 1.0 / 300.0), Segment(50.0))),
)
EGO_HALF = np.array([2.25, 0.9])


def world_distance(road: Road, a: np.ndarray, b: np.ndarray, half_b: np.ndarray) -> float:
    """Shapely's distance between the two boxes placed in the world."""
    wa, wb = road.to_world(a), road.to_world(b)
    pa = shapely.Polygon(corners(*wa[:3], *(2 * EGO_HALF)))
    pb = shapely.Polygon(corners(*wb[:3], *(2 * half_b)))
    return float(pa.distance(pb))


def plane_distance(ego: np.ndarray, nb: np.ndarray, half_b: np.ndarray) -> float:
    """OBCA's distance: the separating plane's ``min_p n . p - support`` over the ego's box."""
    normal, support = separating_planes(ego[None, :3], EGO_HALF, nb[None, None, :3], half_b[None])
    box = corners(*ego[:3], *(2 * EGO_HALF))
    return float(np.min(box @ normal[0, 0]) - support[0, 0])


@pytest.mark.parametrize(
    ("ego", "other"),
    [
        ([150.0, 1.85, 0.0], [162.0, 1.85, 0.0]),  # same lane, ahead
        ([150.0, 1.85, 0.05], [156.0, 5.55, -0.1]),  # beside, both turned
        ([200.0, 9.25, 0.0], [188.0, 5.55, 0.2]),  # outer lane, behind
        ([300.0, 5.55, 0.0], [330.0, 1.85, 0.0]),  # 30 m on, across the bend
    ],
)
def test_obca_distance_on_a_curved_road_equals_shapelys(ego, other):
    ego, other = np.array(ego), np.array(other)
    half = np.array([2.4, 0.95])
    exact = world_distance(BEND, ego, other, half)
    staged = stage_poses(
        BEND, 1, other[None, None, :], np.array([ego[0], ego[0]]), np.ones(1, bool)
    )
    assert plane_distance(ego, staged[0, 0], half) == pytest.approx(exact, abs=1e-6)
    # in the road's frame the bend would distort it
    if ego[0] != other[0]:
        assert abs(plane_distance(ego, other, half) - exact) > 1e-4


def test_oncoming_lanes_use_the_same_world_geometry():
    road = dataclasses.replace(BEND, lanes=4, oncoming_lanes=2)
    ego = np.array([200.0, 11.1, np.pi])  # global road frame, driving towards -s
    other = np.array([190.0, 12.5, np.pi])
    half = np.array([2.4, 0.95])
    exact = world_distance(road, ego, other, half)
    local_ego = np.array([-200.0, -11.1, 0.0])
    local_other = np.array([-190.0, -12.5, 0.0])
    staged = stage_poses(
        road, -1, local_other[None, None], np.array([-200.0, -200.0]), np.ones(1, bool)
    )
    assert plane_distance(local_ego, staged[0, 0], half) == pytest.approx(exact, abs=1e-6)
    assert horizon_curvature(road, -1, np.array([-200.0, -199.0])) == pytest.approx([-1 / 300.0])
    assert horizon_curvature(road, 1, np.array([200.0, 201.0])) == pytest.approx([1 / 300.0])


def test_inactive_slots_stay_where_they_are():
    poses = np.zeros((2, 3, 3))
    poses[1] = [[-1e4, 0.0, 0.0]] * 3
    out = stage_poses(
        BEND, 1, poses, np.array([100.0, 101.0, 102.0, 103.0]), np.array([True, False])
    )
    assert np.array_equal(out[1], poses[1])
    assert not np.array_equal(out[0], poses[0])


def test_anchors_follow_the_last_plan_or_roll_out():
    z0 = np.array([10.0, 1.85, 0.0, 20.0])
    rolled = anchors(z0, None, 3, 0.1)
    assert rolled == pytest.approx([10.0, 12.0, 14.0, 16.0])
    plan = np.array(
        [[9.0, 1.85, 0, 20.0], [10.1, 1.85, 0, 20.0], [11.5, 1.85, 0, 18.0], [13.0, 1.85, 0, 15.0]]
    )
    assert anchors(z0, plan, 3, 0.1) == pytest.approx([10.0, 11.4, 12.9, 14.4])
    far = plan + np.array([5.0, 0, 0, 0])
    assert anchors(z0, far, 3, 0.1) == pytest.approx(rolled)


def test_a_straight_path_gives_the_straight_roads_episode():
    from muacp.experiments.running.run import run_episode
    from muacp.scenario import load_scenario

    sc = load_scenario("lane_change_3", {"steps": 40, "solver.deadline": None})  # load-free
    line = RoadPath(start=(-300.0, 0.0), segments=(Segment(2000.0),))
    straight = dataclasses.replace(sc, road=dataclasses.replace(sc.road, path=line))
    a, _ = run_episode(sc, "muacp")
    b, _ = run_episode(straight, "muacp")
    assert np.max(np.abs(a.states() - b.states())) < 1e-6


def test_a_formation_on_a_bend_keeps_to_its_lanes_in_the_world():
    from muacp.experiments.measures.ground_truth import footprint_polygons, pair_distances
    from muacp.experiments.running.run import run_episode
    from muacp.scenario import load_scenario

    sc = load_scenario("curve_3", {"solver.deadline": None})
    episode, metrics = run_episode(sc, "muacp")
    assert metrics.success and not metrics.collision and metrics.road_departures == 0
    states = episode.states()
    assert sc.road.line.max_curvature() >= 1 / 300.0 - 1e-6
    lv = states[:, 0]
    assert np.max(np.abs(lv[:, 1] - sc.road.lane_centre(0))) < 0.05  # the LV holds its lane
    lengths = np.array([v.geometry.length for v in sc.vehicles])
    widths = np.array([v.geometry.width for v in sc.vehicles])
    world = pair_distances(footprint_polygons(states, lengths, widths, sc.road))
    assert metrics.min_gap == pytest.approx(float(world.min()))
    # the world footprints turn with the road: the LV's last heading is the bend's
    end = sc.road.to_world(lv[-1])
    assert end[2] == pytest.approx(float(sc.road.line.heading(lv[-1, 0])), abs=0.02)


def test_the_pre_collision_check_measures_a_bend_in_the_world():
    from muacp.models.limits import Limits
    from muacp.models.vehicle import VehicleGeometry
    from muacp.planning.neighbours import Neighbours
    from muacp.planning.safety import BackupSettings, SafetyLayer
    from muacp.sensing import Detection

    geo = VehicleGeometry()
    layer = SafetyLayer(BackupSettings(geo, Limits(), 0.05, 4, 3.0), BEND, 1, 4, 0.0)
    plan = np.array([[150.0 + 1.0 * k, 9.25, 0.0, 20.0] for k in range(5)])  # outer lane
    other = np.array([[158.0 + 1.0 * k, 9.25, 0.0, 20.0] for k in range(5)])
    det = Detection("o", other[0], 4.5, 1.8)
    nbrs = Neighbours((det,), other[None], np.full((1, 4), 5.0), None, (False,))
    exact = world_distance(BEND, plan[1], other[1], np.array([2.25, 0.9]))
    assert layer.shortfall(plan, nbrs) == pytest.approx(5.0 - exact, abs=1e-9)
    assert abs(exact - (8.0 - 4.5)) > 1e-3  # the road frame's distance would differ
