"""The drivers' scene searches, computed for every pair at once, against the per-vehicle
searches they replace, on random scenes (bit for bit); the contact prefilter against the
exact footprints."""

from __future__ import annotations

import math

import numpy as np
import pytest
from tests.helpers import make_scenario

from muacp.models.driver import DriverParams, idm
from muacp.models.footprint import polygon
from muacp.models.road import Road
from muacp.models.vehicle import VehicleGeometry
from muacp.simulation.humans import (
    INTENT_SPEED,
    LOOKAHEAD_TIME,
    MIN_LOOKAHEAD,
    HumanStart,
    HumanTraffic,
    Scene,
    _Body,
    pure_pursuit,
    quintic,
    separated,
)


def _neighbour_by_search(scene: Scene, i: int, lane: int, ahead: bool):
    """One vehicle's search over every body (the reference)."""
    ds = scene.along[:, lane] - scene.along[i, lane]
    if not ahead:
        ds = -ds
    mask = scene.occupied[:, lane] & (ds > 0.0)
    mask[i] = False
    if not mask.any():
        return None
    gap = np.where(mask, ds - 0.5 * (scene.length[i] + scene.length), np.inf)
    j = int(np.argmin(gap))
    return float(gap[j]), float(scene.speed[j, lane]), j


def _yield_by_search(road: Road, p: DriverParams, me: _Body, lane: int, scene: Scene) -> float:
    """One driver's search for the merging vehicles it yields to (the reference)."""
    i = scene.index[me.id]
    offset = scene.y - road.lane_centre(lane)
    towards = -np.sign(offset) * scene.lateral[:, lane]
    ds = scene.along[:, lane] - scene.along[i, lane]
    merging = (
        ~scene.occupied[:, lane]
        & (np.abs(offset) <= 1.5 * road.lane_width)
        & (towards > INTENT_SPEED)
        & (ds > 0.0)
    )
    merging[i] = False
    out = math.inf
    for j in np.flatnonzero(merging):
        gap = float(ds[j] - 0.5 * (me.length + scene.length[j]))
        a = idm(float(me.state[3]), gap, float(scene.speed[j, lane]), p)
        if a >= -p.politeness * p.decel:
            out = min(out, a)
    return out


def _random_scene(rng: np.random.Generator, road: Road) -> list[_Body]:
    """Bodies anywhere on ``road``, some side by side or bumper to bumper, some changing
    lanes (heading up to 0.3 rad off, either direction), trucks among them, equal
    positions too (ties)."""
    n = int(rng.integers(1, 40))
    x = rng.uniform(-60.0, 60.0, n)
    x[rng.random(n) < 0.1] = 0.0  # ties
    y = rng.uniform(0.0, road.width, n)
    phi = rng.normal(0.0, 0.12, n) + np.where(rng.random(n) < 0.2, math.pi, 0.0)
    v = rng.uniform(0.0, 25.0, n)
    truck = rng.random(n) < 0.15
    return [
        _Body(
            f"b{k}",
            np.array([x[k], y[k], phi[k], v[k]]),
            12.0 if truck[k] else 4.5,
            2.5 if truck[k] else 1.8,
        )
        for k in range(n)
    ]


@pytest.mark.parametrize("oncoming", [0, 1])
def test_scene_neighbours_and_yielding_match_the_per_vehicle_searches(oncoming):
    rng = np.random.default_rng(11 + oncoming)
    road = Road(lanes=4, lane_width=3.5, oncoming_lanes=oncoming)
    sc = make_scenario(
        [
            {"id": "lv", "role": "LV", "lane": 0, "x": 0.0, "v": 15.0},
            {"id": "fv", "role": "FV", "lane": 1, "x": -10.0, "v": 15.0},
        ],
        road=road,
    )
    traffic = HumanTraffic(sc, [])
    found = merging = 0
    for _ in range(150):
        bodies = _random_scene(rng, road)
        scene = Scene(road, bodies)
        for i, body in enumerate(bodies):
            p = DriverParams(
                desired_speed=float(rng.uniform(5.0, 30.0)),
                politeness=float(rng.choice([0.0, 0.3, 1.0])),
            )
            for lane in range(road.lanes):
                for ahead in (True, False):
                    want = _neighbour_by_search(scene, i, lane, ahead)
                    assert scene.neighbour(i, lane, ahead) == want
                    found += want is not None
                want = _yield_by_search(road, p, body, lane, scene)
                got = traffic._yield(p, body, lane, scene)
                assert got == want or (math.isinf(got) and math.isinf(want))
                merging += len(scene.merging_ahead(i, lane))
    assert found > 1000 and merging > 50  # both searches were exercised


def test_separated_never_hides_a_contact():
    """Pairs the separating axes call apart never touch (exact footprints); nearly every
    pair that does not touch is called apart (a near miss within 1e-6 m need not be)."""
    rng = np.random.default_rng(3)
    k = 8000
    z1 = np.column_stack([np.zeros(k), np.zeros(k), rng.uniform(-math.pi, math.pi, k)])
    z2 = np.column_stack(
        [rng.uniform(-8.0, 8.0, k), rng.uniform(-4.0, 4.0, k), rng.uniform(-math.pi, math.pi, k)]
    )
    size1 = np.column_stack([rng.uniform(3.0, 12.0, k), rng.uniform(1.5, 2.6, k)])
    size2 = np.column_stack([rng.uniform(3.0, 12.0, k), rng.uniform(1.5, 2.6, k)])
    apart = separated(z1, size1, z2, size2)
    touch = np.array(
        [polygon(*z1[m], *size1[m]).intersects(polygon(*z2[m], *size2[m])) for m in range(k)]
    )
    assert not np.any(apart & touch)
    assert touch.sum() > 800 and np.sum(~touch & ~apart) < 0.01 * k
    # touching exactly (bumper to bumper) is not called apart
    tip = separated(
        np.array([[0.0, 0.0, 0.0]]), np.array([[4.5, 1.8]]),
        np.array([[4.5, 0.0, 0.0]]), np.array([[4.5, 1.8]]),
    )  # fmt: skip
    assert not tip[0]


def _steer_by_arrays(traffic: HumanTraffic, d, time: float) -> float:
    """The pure-pursuit steering on the state array and the road's methods (the
    reference)."""
    z, g, road = d.state, d.start.geometry, traffic.road
    if (
        d.target != d.lane
        and time - d.change_start >= d.change_duration
        and abs(z[1] - road.lane_centre(d.target)) < 0.3
    ):
        d.lane = d.target
    lookahead = max(z[3] * LOOKAHEAD_TIME, MIN_LOOKAHEAD)
    ahead = lookahead / max(float(z[3]), 1.0)
    end = road.lane_centre(d.target)
    if d.target == d.lane:
        y_ref = end
    else:
        s = (time + ahead - d.change_start) / d.change_duration
        y_ref = d.change_from_y + (end - d.change_from_y) * quintic(s)
    target = np.array([z[0] + road.direction(d.target) * lookahead, y_ref])
    delta = pure_pursuit(z, target, lookahead, g.wheelbase)
    limit = traffic.scenario.limits.delta_max
    return min(max(delta, -limit), limit)


def _starts(rng: np.random.Generator, road: Road, n: int) -> list[HumanStart]:
    out = []
    for k in range(n):
        lane = int(rng.integers(0, road.lanes))
        g = VehicleGeometry(length=12.0, width=2.5) if rng.random() < 0.2 else VehicleGeometry()
        state = np.array(
            [
                rng.uniform(-40.0, 40.0),
                road.lane_centre(lane) + rng.normal(0.0, 1.0),
                road.heading(lane) + rng.normal(0.0, 0.1),
                rng.uniform(0.0, 25.0),
            ]
        )
        out.append(HumanStart(f"h{k}", state, g, DriverParams(desired_speed=20.0), lane))
    return out


def test_steering_matches_the_array_steering():
    rng = np.random.default_rng(5)
    road = Road(lanes=4, lane_width=3.5, oncoming_lanes=1)
    sc = make_scenario([{"id": "lv", "role": "LV", "lane": 0, "x": 0.0, "v": 15.0}], road=road)
    for _ in range(40):
        traffic = HumanTraffic(sc, _starts(rng, road, 20))
        for d in traffic.drivers.values():
            d.target = int(rng.integers(0, road.lanes)) if rng.random() < 0.5 else d.lane
            d.change_start = float(rng.uniform(0.0, 3.0))
            d.change_from_y = float(d.state[1])
            d.change_duration = float(rng.uniform(0.5, 5.0))
            time = float(rng.uniform(0.0, 6.0))
            lanes = (d.lane, d.target)
            want = _steer_by_arrays(traffic, d, time)
            want_lanes = (d.lane, d.target)
            d.lane, d.target = lanes
            assert traffic._steer(d, time) == want and (d.lane, d.target) == want_lanes


def test_contacts_match_the_footprint_test_of_every_near_pair():
    """Crowded random traffic (many bodies overlapping or within a few cm): the contacts
    found are those of the exact footprint test over every pair whose circles meet."""
    rng = np.random.default_rng(9)
    road = Road(lanes=3, lane_width=3.7)
    sc = make_scenario([{"id": "lv", "role": "LV", "lane": 0, "x": 0.0, "v": 15.0}], road=road)
    seen = 0
    for step in range(25):
        traffic = HumanTraffic(sc, _starts(rng, road, 30))
        ids = list(traffic.drivers)
        want = set()
        for a in range(len(ids)):
            for b in range(a + 1, len(ids)):
                da, db = traffic.drivers[ids[a]], traffic.drivers[ids[b]]
                pa = polygon(*da.state[:3], da.start.geometry.length, da.start.geometry.width)
                pb = polygon(*db.state[:3], db.start.geometry.length, db.start.geometry.width)
                if pa.intersects(pb):
                    want.add((ids[a], ids[b]))
        traffic._record_contacts(step * 0.05)
        assert traffic._touching == want
        seen += len(want)
    assert seen > 40
