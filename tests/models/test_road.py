"""Road geometry: lanes, directions, carriageways and the centre line."""

from __future__ import annotations

import math

import pytest

from muacp.models.road import Road


def test_one_way_road():
    road = Road(lanes=3, lane_width=3.7)
    assert road.lane_centres() == pytest.approx([1.85, 5.55, 9.25])
    assert road.centre_line is None
    assert all(road.direction(i) == 1 for i in range(3))
    assert road.carriageway(1) == pytest.approx((0.0, 11.1))
    assert road.lane_of(5.0) == 1 and road.lane_of(-3.0) == 0 and road.lane_of(99.0) == 2


def test_two_way_road():
    road = Road(lanes=6, lane_width=3.7, oncoming_lanes=3)
    assert road.centre_line == pytest.approx(11.1)
    assert [road.direction(i) for i in range(6)] == [1, 1, 1, -1, -1, -1]
    assert road.heading(4) == pytest.approx(math.pi)
    assert road.carriageway(1) == pytest.approx((0.0, 11.1))
    assert road.carriageway(-1) == pytest.approx((11.1, 22.2))


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"lanes": 0}, "^lanes: "),
        ({"lanes": 17}, r"^lanes: must be an integer in \[1, 16\]"),
        ({"lane_width": -1.0}, "^lane_width: "),
        ({"lane_width": math.inf}, "^lane_width: "),
        ({"lanes": 2, "oncoming_lanes": 2}, "^oncoming_lanes: "),
    ],
)
def test_bad_roads(kwargs, field):
    with pytest.raises(ValueError, match=field):
        Road(**kwargs)


def test_bad_lane_index():
    with pytest.raises(ValueError, match="lane"):
        Road(lanes=3).lane_centre(3)
