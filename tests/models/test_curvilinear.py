"""The curvilinear frame of a curved road, against hand-computed points on an arc."""

from __future__ import annotations

import math

import numpy as np
import pytest

from muacp.models.curvilinear import ReferencePath, RoadPath, Segment
from muacp.models.road import Road
from muacp.models.vehicle import VehicleGeometry, exact_step, frenet_step

R = 400.0  # radius of the test arc [m]
ARC = RoadPath(segments=(Segment(100.0), Segment(300.0, 1.0 / R), Segment(100.0)))


def arc_point(s: float, d: float) -> tuple[float, float, float]:
    """By hand: the arc starts at (100, 0) heading 0 and turns left about (100, R); a point
    at offset d lies at radius R - d from that centre."""
    th = (s - 100.0) / R
    return 100.0 + (R - d) * math.sin(th), R - (R - d) * math.cos(th), th


@pytest.mark.parametrize("s", [110.0, 175.5, 250.0, 399.0])
@pytest.mark.parametrize("d", [0.0, 1.85, -3.0, 9.25])
def test_points_on_an_arc_match_the_hand_computed_ones(s, d):
    line = ARC.line
    x, y, th = arc_point(s, d)
    world = line.to_world(np.array([s, d, 0.2, 20.0]))
    assert world[:3] == pytest.approx([x, y, th + 0.2], abs=1e-6)
    assert world[3] == 20.0
    back = line.to_frenet(np.array([x, y, th + 0.2, 20.0]))
    assert abs(back[0] - s) < 1e-3 and abs(back[1] - d) < 1e-3  # round trip < 1 mm
    assert back[2] == pytest.approx(0.2, abs=1e-9)
    assert line.curvature(s) == pytest.approx(1.0 / R, rel=1e-3)


def test_round_trip_is_below_a_millimetre_everywhere(rng):
    line = ARC.line
    z = np.column_stack(
        [rng.uniform(-50.0, 550.0, 2000), rng.uniform(-8.0, 12.0, 2000), rng.uniform(-1, 1, 2000)]
    )
    back = line.to_frenet(line.to_world(z))
    assert np.max(np.abs(back - z)) < 1e-3


def test_a_straight_line_is_the_identity():
    line = RoadPath(segments=(Segment(500.0),)).line
    z = np.array([[12.0, 3.0, 0.1], [480.0, -2.0, -0.3]])
    assert line.to_world(z) == pytest.approx(z, abs=1e-12)
    assert line.to_frenet(z) == pytest.approx(z, abs=1e-12)
    assert np.all(line.curvature(np.linspace(0, 500, 11)) == 0.0)


def test_a_polyline_is_resampled_by_arc_length():
    exact = ARC.line
    pts = exact.to_world(np.column_stack([np.linspace(0, 500, 80), np.zeros(80), np.zeros(80)]))
    line = RoadPath(points=tuple(map(tuple, pts[:, :2]))).line
    assert line.length == pytest.approx(500.0, abs=1e-3)
    inner = np.linspace(140.0, 360.0, 12)
    assert line.curvature(inner) == pytest.approx(np.full(12, 1.0 / R), rel=1e-2)
    x, y, _ = arc_point(250.0, 2.0)
    assert line.to_world(np.array([250.0, 2.0, 0.0]))[:2] == pytest.approx([x, y], abs=1e-2)


def test_past_the_ends_the_line_runs_straight():
    line = ARC.line
    end = line.to_world(np.array([500.0, 0.0, 0.0]))
    further = line.to_world(np.array([600.0, 0.0, 0.0]))
    heading = 300.0 / R
    assert further[:2] - end[:2] == pytest.approx(
        100.0 * np.array([np.cos(heading), np.sin(heading)])
    )


@pytest.mark.parametrize(
    ("path", "message"),
    [
        ({}, "give either segments or points"),
        ({"segments": (Segment(10.0),), "points": ((0, 0), (1, 0))}, "exactly one"),
        ({"points": ((0.0, 0.0),)}, "needs 2 to"),
        ({"points": ((0.0, 0.0), (0.0, 0.0))}, "coincide"),
        ({"points": ((0.0, 0.0), (math.nan, 1.0))}, "finite"),
    ],
)
def test_bad_paths_are_refused_with_one_line(path, message):
    with pytest.raises(ValueError, match=message):
        RoadPath(**path)


def test_bad_segments_are_refused():
    with pytest.raises(ValueError, match="^curvature: "):
        Segment(10.0, 0.5)
    with pytest.raises(ValueError, match="^length: "):
        Segment(-1.0)


def test_a_road_wider_than_its_tightest_bend_is_refused():
    tight = RoadPath(segments=(Segment(50.0), Segment(30.0, 1.0 / 12.0)))
    with pytest.raises(ValueError, match="^path: .*folds the frame"):
        Road(lanes=4, lane_width=3.5, path=tight)
    assert Road(lanes=2, lane_width=3.5, path=tight).curved


def test_the_curvilinear_bicycle_is_the_straight_one_without_curvature(rng):
    geo = VehicleGeometry()
    for _ in range(20):
        z = rng.uniform([-5, -5, -0.3, 0], [5, 5, 0.3, 30])
        u = rng.uniform([-3, -0.3], [3, 0.3])
        assert np.array_equal(frenet_step(z, u, geo, 0.05, 0.0), exact_step(z, u, geo, 0.05))


def test_the_curvilinear_bicycle_moves_as_the_world_one_on_an_arc():
    """Its velocity, mapped to the world, is the world bicycle's: ``v (cos, sin)(psi + beta)``
    and ``psi' = v cos(beta) tan(delta) / L`` (a small step, so the Euler error vanishes)."""
    line, geo, dt = ARC.line, VehicleGeometry(), 1e-5
    z = np.array([250.0, 3.0, 0.05, 20.0])
    u = np.array([0.5, 0.02])
    kappa = float(line.curvature(z[0]))
    nxt = frenet_step(z, u, geo, dt, kappa)
    w0, w1 = line.to_world(z), line.to_world(nxt)
    beta = math.atan(math.tan(u[1]) * geo.lr / geo.wheelbase)
    velocity = (w1[:2] - w0[:2]) / dt
    assert velocity == pytest.approx(
        20.0 * np.array([math.cos(w0[2] + beta), math.sin(w0[2] + beta)]), abs=1e-3
    )
    yaw_rate = 20.0 * math.cos(beta) * math.tan(u[1]) / geo.wheelbase
    assert (w1[2] - w0[2]) / dt == pytest.approx(yaw_rate, abs=1e-4)


def test_reference_path_samples_start_at_the_extension():
    line = ReferencePath.from_segments((5.0, -2.0), 0.5, (Segment(10.0),))
    assert line.s[0] < 0.0 < line.length < line.s[-1]
    assert line.point(0.0) == pytest.approx([5.0, -2.0])
    assert line.heading(5.0) == pytest.approx(0.5)


@pytest.mark.parametrize(
    ("block", "field"),
    [
        ({"road": {"path": {}}}, r"^road\.path\.segments: give either"),
        ({"road": {"path": {"points": [[0, 0]]}}}, r"^road\.path\.points: needs 2"),
        (
            {"road": {"path": {"segments": [{"length": 50}, {"length": 30, "curvature": 0.09}]}}},
            r"^road\.path: the road reaches 11\.1 m",
        ),
        ({"road": {"lane_ends": [{"lane": 9, "at": 5}]}}, r"^road\.lane_ends\[0\]\.lane: "),
        ({"recorded": [{"id": "r", "states": []}]}, r"^recorded\[0\]\.states: needs 1"),
        ({"replay": {"mode": "fast"}}, r"^replay\.mode: must be one of replay, reactive"),
    ],
)
def test_a_bad_road_or_record_is_one_line_naming_its_field(block, field):
    from muacp.scenario import ScenarioError, scenario_from_dict

    data = {
        "name": "bad",
        "vehicles": [
            {"id": "lv", "role": "LV", "lane": 0, "x": 20, "v": 15},
            {"id": "fv", "role": "FV", "lane": 1, "x": 5, "v": 15},
        ],
        **block,
    }
    with pytest.raises(ScenarioError, match=field) as caught:
        scenario_from_dict(data)
    assert "\n" not in str(caught.value)
