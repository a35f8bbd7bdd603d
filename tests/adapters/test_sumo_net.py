"""SUMO frames (hand-computed, both ways, round trip) and the road netgenerate makes, read
back with sumolib. The frames need no SUMO; the network tests skip without it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from muacp.adapters.sumo_net import (
    FORWARD_EDGE,
    ONCOMING_EDGE,
    muacp_heading,
    muacp_lane,
    muacp_to_sumo,
    netgenerate_args,
    sumo_angle,
    sumo_lane,
    sumo_to_muacp,
)
from muacp.models.road import Road


@pytest.mark.parametrize(
    ("phi", "angle"),
    [
        (0.0, 90.0),  # +x is east
        (math.pi / 2, 0.0),  # +y is north
        (math.pi, 270.0),  # west
        (-math.pi / 2, 180.0),  # south
        (0.1, 90.0 - 5.729577951308232),  # 0.1 rad left of +x: 5.73 deg anticlockwise
        (-0.25, 90.0 + 14.32394487827058),
    ],
)
def test_angle_both_ways(phi, angle):
    assert sumo_angle(phi) == pytest.approx(angle)
    reference = math.pi if abs(phi) > 2 else 0.0
    assert muacp_heading(angle, reference) == pytest.approx(phi)


def test_heading_is_taken_near_its_reference():
    assert muacp_heading(270.0) == pytest.approx(-math.pi)  # [-pi, pi) about 0
    assert muacp_heading(270.0, math.pi) == pytest.approx(math.pi)  # the oncoming lanes
    assert muacp_heading(275.0, math.pi) == pytest.approx(math.pi - math.radians(5.0))
    assert muacp_heading(265.0, math.pi) == pytest.approx(math.pi + math.radians(5.0))


def test_front_bumper_hand_computed():
    assert muacp_to_sumo(10.0, 2.0, 0.0, 4.0) == pytest.approx((12.0, 2.0, 90.0))
    assert muacp_to_sumo(10.0, 2.0, math.pi / 2, 4.0) == pytest.approx((10.0, 4.0, 0.0))
    assert muacp_to_sumo(10.0, 2.0, math.pi, 4.0) == pytest.approx((8.0, 2.0, 270.0))
    phi = math.atan2(3.0, 4.0)  # a 3-4-5 triangle: half of a 10 m body is (4, 3)
    assert muacp_to_sumo(1.0, 1.0, phi, 10.0) == pytest.approx((5.0, 4.0, 53.13010235415598))
    assert sumo_to_muacp(12.0, 2.0, 90.0, 4.0) == pytest.approx((10.0, 2.0, 0.0))
    assert sumo_to_muacp(8.0, 2.0, 270.0, 4.0, math.pi) == pytest.approx((10.0, 2.0, math.pi))
    assert sumo_to_muacp(5.0, 4.0, 53.13010235415598, 10.0) == pytest.approx((1.0, 1.0, phi))


def test_round_trip():
    rng = np.random.default_rng(3)
    for _ in range(200):
        x, y = rng.uniform(-500, 500, 2)
        reference = float(rng.choice([0.0, math.pi]))
        phi = reference + rng.uniform(-0.6, 0.6)
        length = rng.uniform(3.0, 18.0)
        xf, yf, angle = muacp_to_sumo(x, y, phi, length)
        assert 0.0 <= angle < 360.0
        assert np.hypot(xf - x, yf - y) == pytest.approx(length / 2)
        assert sumo_to_muacp(xf, yf, angle, length, reference) == pytest.approx((x, y, phi))
        assert muacp_to_sumo(*sumo_to_muacp(xf, yf, angle, length), length) == pytest.approx(
            (xf, yf, angle)
        )


def test_lane_mapping_both_directions():
    road = Road(lanes=6, lane_width=3.7, oncoming_lanes=3)
    assert [sumo_lane(road, i) for i in range(6)] == [
        (FORWARD_EDGE, 0),
        (FORWARD_EDGE, 1),
        (FORWARD_EDGE, 2),
        (ONCOMING_EDGE, 2),  # the oncoming lane next to the centre line is SUMO's leftmost
        (ONCOMING_EDGE, 1),
        (ONCOMING_EDGE, 0),  # the top lane is their rightmost
    ]
    assert all(muacp_lane(road, *sumo_lane(road, i)) == i for i in range(6))
    with pytest.raises(ValueError, match="edge"):
        muacp_lane(road, "B0C0", 0)


def test_netgenerate_args_one_way_drops_the_reverse_edge():
    args = netgenerate_args(Road(3, 3.7), -100.0, 900.0, 30.0, "net.xml")
    assert args[args.index("--grid.x-length") + 1] == "1000.000"
    assert args[args.index("--offset.y") + 1] == str(3 * 3.7)
    assert args[args.index("--remove-edges.explicit") + 1] == ONCOMING_EDGE
    with pytest.raises(ValueError, match="x_end"):
        netgenerate_args(Road(3, 3.7), 10.0, 10.0, 30.0, "net.xml")


def test_lanes_of_their_own_widths_are_refused_on_a_generated_road():
    from muacp.experiments.running.run import check_simulator
    from muacp.scenario import load_scenario

    road = Road(3, lane_widths=(3.0, 3.5, 4.0))
    with pytest.raises(ValueError, match="^road.lane_widths: the generated SUMO road"):
        netgenerate_args(road, -100.0, 900.0, 30.0, "net.xml")
    sc = load_scenario("lane_change_3", {"road.lane_widths": [3.0, 3.5, 4.0]})
    with pytest.raises(ValueError, match="^road.lane_widths: the SUMO road generated"):
        check_simulator(sc, "sumo")
    check_simulator(sc, "2d")


# -- the generated network, read back with sumolib -----------------------------------------
@pytest.mark.parametrize(
    "road",
    [Road(3, 3.7), Road(6, 3.5, oncoming_lanes=3), Road(5, 3.25, oncoming_lanes=2)],
    ids=["one-way", "two-way", "unequal"],
)
def test_generated_road_has_muacp_lanes(road, tmp_path):
    sumolib = pytest.importorskip("sumolib")
    pytest.importorskip("sumo")
    from muacp.adapters.sumo import sumo_bin
    from muacp.adapters.sumo_net import write_network

    net_file = write_network(road, -250.0, 750.0, 33.0, tmp_path, sumo_bin())
    net = sumolib.net.readNet(str(net_file))
    edges = {e.getID(): e for e in net.getEdges()}
    assert set(edges) == ({FORWARD_EDGE, ONCOMING_EDGE} if road.two_way else {FORWARD_EDGE})
    forward = road.lanes - road.oncoming_lanes
    assert edges[FORWARD_EDGE].getLaneNumber() == forward
    if road.two_way:
        assert edges[ONCOMING_EDGE].getLaneNumber() == road.oncoming_lanes
    for lane in range(road.lanes):
        edge, index = sumo_lane(road, lane)
        sumo_lane_ = edges[edge].getLane(index)
        assert sumo_lane_.getWidth() == pytest.approx(road.lane_width)
        assert sumo_lane_.getSpeed() == pytest.approx(33.0)
        (x0, y0), (x1, y1) = sumo_lane_.getShape()
        assert y0 == pytest.approx(road.lane_centre(lane)) and y1 == pytest.approx(y0)
        expected = (-250.0, 750.0) if road.direction(lane) > 0 else (750.0, -250.0)
        assert (x0, x1) == pytest.approx(expected)
