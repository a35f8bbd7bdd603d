"""CARLA bridge offline: frames both ways, waypoint lists to lanes, control mapping, weather,
the lane walk, the road's height and the plant itself on a fake map with CARLA's lane-id
rules (tests/adapters/fake_carla.py). The live test runs only when ``CARLA_HOST`` names a
server."""

from __future__ import annotations

import math
import os
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest
from tests.adapters.fake_carla import FakeRoad, fake_carla

from muacp.adapters.carla_bridge import (
    SPAWN_CLEARANCE,
    CarlaPlant,
    CarlaSettings,
    LaneMap,
    RoadFrame,
    SpeedController,
    WaypointRecord,
    carla_to_muacp,
    cross_section,
    delta_from_steer,
    ground_at,
    lane_tracks,
    muacp_to_carla,
    rain_weather,
    road_from_waypoints,
    spectator_pose,
    steer_from_delta,
    vehicle_control,
)
from muacp.models.limits import Limits
from muacp.models.road import Road
from muacp.scenario import load_scenario
from muacp.simulation.simulator import initial_state


def test_frame_by_hand():
    frame = RoadFrame((0.0, 0.0), 0.0)
    # CARLA y to the right, yaw clockwise: (10, -3) is 3 m to the LEFT, yaw -10 deg turns left
    z = carla_to_muacp(frame, 10.0, -3.0, -10.0, 12.0)
    np.testing.assert_allclose(z, [10.0, 3.0, math.radians(10.0), 12.0])
    turned = RoadFrame((0.0, 0.0), -math.pi / 2)  # road along CARLA's +y (yaw +90 deg)
    np.testing.assert_allclose(
        carla_to_muacp(turned, 0.0, 5.0, 90.0)[:3], [5.0, 0.0, 0.0], atol=1e-12
    )


def test_frames_round_trip():
    rng = np.random.default_rng(3)
    for _ in range(50):
        frame = RoadFrame(tuple(rng.uniform(-300, 300, 2)), float(rng.uniform(-np.pi, np.pi)))
        z = np.array([*rng.uniform(-100, 100, 2), rng.uniform(-3, 3), 0.0])
        x, y, yaw = muacp_to_carla(frame, z)
        back = carla_to_muacp(frame, x, y, yaw)
        np.testing.assert_allclose(back[:2], z[:2], atol=1e-9)
        assert math.remainder(back[2] - z[2], 2 * math.pi) == pytest.approx(0.0, abs=1e-9)


def _lanes(yaw_deg, base, width, forward, oncoming, length=120.0, curve=0.0):
    """Waypoint lists of a straight road in CARLA's frame, by hand: the right of driving
    direction yaw is (-sin, cos) in CARLA's left-handed axes."""
    psi = math.radians(yaw_deg)
    ahead = np.array([math.cos(psi), math.sin(psi)])
    right = np.array([-math.sin(psi), math.cos(psi)])
    lanes = []
    for k in range(forward):  # k = 0 is the rightmost forward lane
        offset = (forward - 1 - k) * width
        lanes.append(("fwd", k, -(k + 1), offset, yaw_deg))
    for k in range(oncoming):  # left of the forward lanes, driving the other way
        lanes.append(("onc", k, k + 1, -(k + 1) * width, yaw_deg + 180.0))
    out = {}
    for kind, k, lane_id, offset, yaw in lanes:
        pts = []
        for s in np.arange(0.0, length, 5.0):
            bend = curve * (s / length) ** 2
            p = np.asarray(base) + s * ahead + (offset + bend) * right
            pts.append(WaypointRecord(p[0], p[1], yaw, 7, lane_id, width))
        if kind == "onc":
            pts.reverse()
        out[(kind, k)] = pts
    return out


@pytest.mark.parametrize("yaw", [0.0, 90.0, -37.0, 180.0])
def test_waypoints_to_lanes_and_back(yaw):
    lanes = _lanes(yaw, (12.0, -250.0), 3.5, forward=3, oncoming=2)
    order = [("fwd", 1), ("onc", 0), ("fwd", 0), ("onc", 1), ("fwd", 2)]
    lane_map = road_from_waypoints([lanes[k] for k in order])
    road = lane_map.road
    assert (road.lanes, road.oncoming_lanes) == (5, 2)
    assert road.lane_width == pytest.approx(3.5)
    # muacp lane 0 is the rightmost forward lane (lane id -1), then -2, -3, then oncoming 1, 2
    assert lane_map.lanes == {(7, -1): 0, (7, -2): 1, (7, -3): 2, (7, 1): 3, (7, 2): 4}
    for pts in lanes.values():
        muacp_lane = lane_map.lanes[(7, pts[0].lane_id)]
        for w in pts[::6]:
            z = carla_to_muacp(lane_map.frame, w.x, w.y, w.yaw)
            assert z[1] == pytest.approx(road.lane_centre(muacp_lane), abs=1e-6)
            assert math.cos(z[2] - road.heading(muacp_lane)) == pytest.approx(1.0)
            x, y, yaw_back = muacp_to_carla(lane_map.frame, z)
            assert (x, y) == pytest.approx((w.x, w.y), abs=1e-6)


def test_waypoints_that_are_not_a_straight_road_are_refused():
    curved = _lanes(0.0, (0.0, 0.0), 3.5, forward=2, oncoming=0, curve=2.0)
    with pytest.raises(ValueError, match="not straight"):
        road_from_waypoints(list(curved.values()))
    lanes = _lanes(0.0, (0.0, 0.0), 3.5, forward=3, oncoming=0)
    gap = [lanes[("fwd", 0)], lanes[("fwd", 2)]]  # a lane missing in between
    with pytest.raises(ValueError, match="one lane width"):
        road_from_waypoints(gap)
    with pytest.raises(ValueError, match="at least two"):
        road_from_waypoints([lanes[("fwd", 0)][:1]])


def test_lanes_of_their_own_widths_keep_them():
    """Forward lanes 3.0, 3.5 and 4.0 m wide, by hand: centres 1.5, 4.75 and 8.5 m left of
    the road's right edge (CARLA's right of yaw 0 is +y)."""
    lanes = []
    for k, (centre, width) in enumerate([(1.5, 3.0), (4.75, 3.5), (8.5, 4.0)]):
        pts = [WaypointRecord(s, 20.0 - centre, 0.0, 7, -(k + 1), width) for s in range(0, 120, 5)]
        lanes.append(pts)
    lane_map = road_from_waypoints(lanes[::-1])
    road = lane_map.road
    assert road.lane_widths == pytest.approx((3.0, 3.5, 4.0))
    for k, pts in enumerate(lanes):
        z = carla_to_muacp(lane_map.frame, pts[3].x, pts[3].y, pts[3].yaw)
        assert z[1] == pytest.approx(road.lane_centre(k), abs=1e-9)
        assert road.lane_centre(k) == pytest.approx([1.5, 4.75, 8.5][k])
    squeezed = [lanes[0], [WaypointRecord(w.x, w.y - 0.5, 0.0, 7, -2, 3.5) for w in lanes[1]]]
    with pytest.raises(ValueError, match="not one lane width apart"):
        road_from_waypoints(squeezed)


def test_steering_maps_both_ways():
    max_steer = math.radians(70.0)
    assert steer_from_delta(0.1, max_steer) < 0  # muacp left = CARLA negative steer
    for delta in (-0.3, -0.01, 0.0, 0.2):
        assert delta_from_steer(steer_from_delta(delta, max_steer), max_steer) == pytest.approx(
            delta
        )
    assert steer_from_delta(5.0, max_steer) == -1.0


def test_speed_controller_tracks_acceleration_on_a_toy_car():
    """A car whose acceleration is a_max * throttle - |a_min| * brake, with a 30% weaker
    engine than the feed-forward assumes: the PI term closes the gap."""
    lim, dt = Limits(), 0.05
    ctl = SpeedController(lim, dt)
    v, target = 10.0, 10.0
    for k in range(200):
        a_cmd = 1.0 if k < 100 else -2.0
        cmd = ctl.command(a_cmd, 0.0, v, math.radians(70.0))
        assert 0.0 <= cmd.throttle <= 1.0 and 0.0 <= cmd.brake <= 1.0
        assert cmd.throttle == 0.0 or cmd.brake == 0.0
        v += (0.7 * lim.a_max * cmd.throttle - 0.7 * -lim.a_min * cmd.brake) * dt
        target += a_cmd * dt
    assert v == pytest.approx(target, abs=0.5)


def test_vehicle_control_and_weather():
    fake = SimpleNamespace(VehicleControl=lambda **kw: kw)
    ctl = SpeedController(Limits(), 0.05)
    cmd = ctl.command(2.0, -0.05, 10.0, math.radians(70.0))
    control = vehicle_control(cmd, fake)
    assert control == {"throttle": cmd.throttle, "steer": cmd.steer, "brake": 0.0}
    assert control["steer"] > 0  # steering right
    assert rain_weather(0.0)["precipitation"] == 0.0
    assert rain_weather(25.0)["precipitation"] == pytest.approx(50.0)
    assert rain_weather(400.0)["wetness"] == 100.0


def test_real_carla_vehicle_control_when_installed():
    carla = pytest.importorskip("carla")
    control = vehicle_control(SpeedController(Limits(), 0.05).command(-3, 0.1, 5.0, 1.2), carla)
    assert isinstance(control, carla.VehicleControl)
    assert control.brake > 0 and control.throttle == 0 and control.steer < 0


@pytest.mark.skipif(not os.environ.get("CARLA_HOST"), reason="needs a CARLA server (CARLA_HOST)")
def test_live_carla_episode():  # pragma: no cover - never run on these machines
    from muacp.adapters.carla_bridge import CarlaPlant
    from muacp.experiments.running.run import run_episode

    sc = replace(load_scenario("lane_change_3"), steps=40)
    _, metrics = run_episode(sc, plant=CarlaPlant(sc))
    assert metrics.sim == "carla" and not metrics.collision


# -- lanes of a fake map with CARLA's lane-id rules ----------------------------------------
def _driving(wp):
    return wp.lane_type == "Driving"


@pytest.mark.parametrize("start_lane", [-1, -2, -3, 1, 3])
def test_cross_section_visits_every_driving_lane_once(start_lane):
    road = FakeRoad(right=3, left=3)
    near, far = cross_section(road.waypoint(start_lane, 100.0), _driving)
    side = 1 if start_lane > 0 else -1
    assert [w.lane_id for w in near] == [3 * side, 2 * side, 1 * side]  # outer lane first
    assert [w.lane_id for w in far] == [-side, -2 * side, -3 * side]  # from the centre out
    # what the old walk (get_left_lane from the start, any lane) collected: -1 and 1 again
    wp, seen = road.waypoint(-3, 100.0), []
    while wp is not None and len(seen) < 6:
        seen.append(wp.lane_id)
        wp = wp.get_left_lane()
    assert seen == [-3, -2, -1, 1, -1, 1]


def test_two_way_tracks_make_the_scenarios_road():
    fake = FakeRoad(width=3.5, right=3, left=3, psi=-37.0)
    road = Road(lanes=5, lane_width=3.5, oncoming_lanes=2)
    tracks = lane_tracks(fake.waypoint(-2, 50.0), road, 200.0, _driving)
    assert [t[0].lane_id for t in tracks] == [-2, -3, -1, 1, 2]
    lane_map = road_from_waypoints(tracks)
    assert lane_map.road == road
    assert lane_map.lanes == {(7, -3): 0, (7, -2): 1, (7, -1): 2, (7, 1): 3, (7, 2): 4}
    # the oncoming lanes were sampled backwards: every lane covers the same stretch ahead
    xs = [[carla_to_muacp(lane_map.frame, w.x, w.y, w.yaw)[0] for w in t] for t in tracks]
    for x in xs:
        assert min(x) == pytest.approx(0.0, abs=1e-6) and max(x) == pytest.approx(200.0)
    # a one-way road: the start's lane and the lanes left of it, never across the centre
    one_way = lane_tracks(fake.waypoint(-3, 50.0), Road(lanes=3, lane_width=3.5), 100.0, _driving)
    assert [t[0].lane_id for t in one_way] == [-3, -2, -1]
    innermost = lane_tracks(fake.waypoint(-1, 50.0), Road(lanes=3, lane_width=3.5), 100, _driving)
    assert [t[0].lane_id for t in innermost] == [-1]  # too few lanes: the candidate fails


def test_ground_follows_the_road_height_and_slope():
    fake = FakeRoad(width=3.7, right=3, left=3, grade=0.05, base=(10.0, 20.0, 7.0))
    road = Road(lanes=4, lane_width=3.7, oncoming_lanes=1)
    lane_map = road_from_waypoints(lane_tracks(fake.waypoint(-1, 0.0), road, 300.0, _driving))
    slope = math.degrees(math.atan(0.05))
    for lane, x in ((0, 12.3), (2, 151.0), (3, 77.7)):
        z = np.array([x, road.lane_centre(lane), road.heading(lane), 0.0])
        cx, cy, yaw = muacp_to_carla(lane_map.frame, z)
        height, pitch = ground_at(lane_map, cx, cy, yaw)
        truth = fake.nearest(cx, cy)
        assert height == pytest.approx(truth.transform.location.z, abs=1e-6)
        assert pitch == pytest.approx(slope if road.direction(lane) > 0 else -slope, abs=1e-6)
    assert ground_at(LaneMap(road, lane_map.frame), 0.0, 0.0, 0.0) == (0.0, 0.0)


def test_spectator_sits_behind_the_fleet_looking_ahead():
    frame = RoadFrame((5.0, -3.0), 0.4)
    states = [np.array([10.0, 2.0, 0.0, 9.0]), np.array([30.0, 6.0, 0.0, 9.0])]
    x, y, z, pitch, yaw = spectator_pose(frame, states, ground=4.0, behind=30.0, height=20.0)
    back = carla_to_muacp(frame, x, y, yaw)
    assert back[:3] == pytest.approx([-10.0, 4.0, 0.0], abs=1e-9)  # 30 m behind the centre
    assert z == 24.0 and pitch == pytest.approx(-math.degrees(math.atan2(20.0, 30.0)))


# -- the live plant against a fake client ----------------------------------------------------
def _fake_plant(name, steps=6, **settings):
    sc = replace(load_scenario(name), steps=steps)
    fake = fake_carla(FakeRoad(width=sc.road.lane_width, right=3, left=3))
    fake.world.map.get_spawn_points = lambda: [
        fake.world.map.road.waypoint(lane, 150.0).transform for lane in (-1, -3)
    ]
    return sc, fake, CarlaPlant(sc, CarlaSettings(**settings), carla=fake)


def test_fake_carla_episode_spawns_on_the_road_with_its_traffic():
    from muacp.experiments.running.run import run_episode

    sc, fake, plant = _fake_plant("highway_traffic_3")
    episode, metrics = run_episode(sc, plant=plant)
    world = fake.world
    fleet = [a for a in world.actors if a.blueprint == "vehicle.tesla.model3"]
    traffic = [a for a in world.actors if a.blueprint == "vehicle.audi.a2"]
    assert len(fleet) == 3 and len(traffic) == sc.traffic.vehicles == 8
    assert metrics.traffic_vehicles == 8 and episode.traffic_states().shape == (7, 8, 4)
    tm = fake.managers[8000]
    assert tm.synchronous is False  # handed back at close
    for actor in traffic:  # autopilots at the drawn speed, in the scenario's speed range
        assert actor.autopilot == (True, 8000)
        assert sc.traffic.speed[0] <= tm.speeds[id(actor)] / 3.6 <= sc.traffic.speed[1]
    for actor in fleet:  # physics read once, whatever the number of steps
        assert actor.physics_reads == 1 and len(actor.controls) == sc.steps
        assert actor.destroyed
    # spawned on the road's surface: its height + clearance, its slope as pitch
    slope = math.degrees(math.atan(world.map.road.grade))
    for actor in fleet + traffic:
        first = actor.spawned_at
        truth = world.map.road.nearest(first.location.x, first.location.y).transform
        assert first.location.z == pytest.approx(truth.location.z + SPAWN_CLEARANCE, abs=0.01)
        assert first.rotation.pitch == pytest.approx(slope, abs=1e-6)
    assert len(world.spectator_moves) == sc.steps + 1  # at reset and after every step
    x0 = carla_to_muacp(plant.lane_map.frame, *_xy_yaw(world.spectator_moves[-1]))[0]
    assert x0 < episode.states()[-1, :, 0].mean() - 20.0


def _xy_yaw(transform):
    return transform.location.x, transform.location.y, transform.rotation.yaw


def test_fake_carla_two_way_road_maps_each_lane_once():
    sc, fake, plant = _fake_plant("interaction_two_way", steps=2, follow=False)
    plant.reset({v.id: initial_state(sc, v.id) for v in sc.vehicles}, np.random.default_rng(0))
    try:
        assert plant.lane_map.road == sc.road
        assert sorted(plant.lane_map.lanes.values()) == [0, 1, 2, 3]
        assert fake.world.spectator_moves == []
        states = plant._read()
        for v in sc.vehicles:  # each vehicle is where the scenario put it, on its lane
            assert states[v.id][1] == pytest.approx(sc.road.lane_centre(v.lane) + v.y_offset)
    finally:
        plant.close()
