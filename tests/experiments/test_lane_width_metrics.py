"""Line crossings and road departures on a road of 3.0, 3.5, 4.0 (and 3.25) m lanes, counted
against the true lane edges: Shapely polygons of the lanes and of each footprint (built here
from the pose, not from muacp's footprint code) are the reference."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
import shapely
from shapely import affinity
from tests.helpers import make_scenario

from muacp.experiments.measures.ground_truth import ROAD_TOLERANCE, line_crossings, road_departures
from muacp.models.road import LaneEnd, Road

LENGTH, WIDTH = 4.5, 1.8  # the default car


def _footprint(z: np.ndarray) -> shapely.Polygon:
    body = shapely.box(-LENGTH / 2, -WIDTH / 2, LENGTH / 2, WIDTH / 2)
    return affinity.translate(affinity.rotate(body, z[2], origin=(0, 0), use_radians=True), *z[:2])


def _episode(sc, states: np.ndarray) -> SimpleNamespace:
    return SimpleNamespace(scenario=sc, states=lambda: states)


def _sweep(base: np.ndarray, ys: list[float], phis: list[float]) -> np.ndarray:
    """States ``(T, V, 4)``: vehicle 0 at every ``(y, phi)`` in turn, the others at ``base``."""
    states = np.repeat(base[None], len(ys), axis=0)
    states[:, 0, 1] = ys
    states[:, 0, 2] = phis
    return states


def test_line_crossings_are_counted_against_the_true_centre_line():
    road = Road(lanes=4, lane_widths=(3.0, 3.5, 4.0, 3.25), oncoming_lanes=2)
    sc = make_scenario(
        vehicles=[
            {"id": "lv", "role": "LV", "lane": 1, "x": 40.0, "v": 20.0},
            {"id": "fv", "role": "FV", "lane": 0, "x": 20.0, "v": 20.0},
            {"id": "ob", "role": "LV", "lane": 2, "x": 200.0, "v": 20.0, "fleet": "B"},
        ],
        road=road,
    )
    base = np.array([[40.0, 4.75, 0.0, 20.0], [20.0, 1.5, 0.0, 20.0], [200.0, 8.5, np.pi, 20.0]])
    ys = [4.75, 5.5, 5.62, 5.68, 6.0, 7.2, 5.2, 5.2]
    phis = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.1, -0.1]
    states = _sweep(base, ys, phis)
    other_side = shapely.box(-1e3, 6.5, 1e3, road.width)  # the oncoming carriageway
    expected = sum(_footprint(z).intersection(other_side).area > 0.0 for z in states[:, 0])
    assert 0 < expected < len(ys)  # some cross, some do not
    # the old 3.7 m grid would put the line at 7.4 m: none but y = 7.2 would cross it
    assert line_crossings(_episode(sc, states)) == expected
    oncoming = states.copy()  # the oncoming car down onto the line from above
    oncoming[:, 0] = base[0]
    oncoming[:, 2, 1] = [8.5, 7.5, 7.38, 7.3, 7.0, 6.0, 7.8, 7.8]
    oncoming[:, 2, 2] = np.pi + np.array(phis)
    ours = shapely.box(-1e3, 0.0, 1e3, 6.5)
    expected = sum(_footprint(z).intersection(ours).area > 0.0 for z in oncoming[:, 2])
    assert 0 < expected < len(ys)
    assert line_crossings(_episode(sc, oncoming)) == expected


def test_departures_into_a_closed_lane_and_off_the_top_use_the_true_edges():
    road = Road(lanes=3, lane_widths=(3.0, 3.5, 4.0), lane_ends=(LaneEnd(lane=2, at=50.0),))
    sc = make_scenario(
        vehicles=[
            {"id": "fv", "role": "FV", "lane": 1, "x": 60.0, "v": 20.0},
            {"id": "lv", "role": "LV", "lane": 1, "x": 90.0, "v": 20.0},
        ],
        road=road,
    )
    base = np.array([[80.0, 4.75, 0.0, 20.0], [110.0, 4.75, 0.0, 20.0]])
    ys = [4.75, 5.5, 5.62, 5.7, 6.2, 3.0, 2.0, 1.0, 0.92, 0.85]
    phis = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    states = _sweep(base, ys, phis)
    # the reference: a corner inside the ended lane (past its end) by more than the
    # tolerance, or beyond the road's outer edges by more than it
    t = ROAD_TOLERANCE
    closed = shapely.box(50.0 + t, 6.5 + t, 1e3, 10.5 - t)
    paved = shapely.box(-1e3, -t, 1e3, 10.5 + t)
    expected = 0
    for z in states[:, 0]:
        pts = [shapely.Point(p) for p in _footprint(z).exterior.coords[:-1]]
        expected += any(closed.contains(p) or not paved.covers(p) for p in pts)
    assert 0 < expected < len(ys)
    assert road_departures(_episode(sc, states)) == expected


@pytest.mark.parametrize("y", [9.7, 9.62])
def test_the_road_is_as_wide_as_its_lanes(y):
    road = Road(lanes=3, lane_widths=(3.0, 3.5, 4.0))
    sc = make_scenario(
        vehicles=[
            {"id": "fv", "role": "FV", "lane": 2, "x": 60.0, "v": 20.0},
            {"id": "lv", "role": "LV", "lane": 1, "x": 90.0, "v": 20.0},
        ],
        road=road,
    )
    states = np.array([[[60.0, y, 0.0, 20.0], [90.0, 4.75, 0.0, 20.0]]])
    top = _footprint(states[0, 0]).bounds[3]
    assert road_departures(_episode(sc, states)) == int(top > 10.5 + ROAD_TOLERANCE)
