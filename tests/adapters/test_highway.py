"""highway-env adapter: steering and action mapping against highway-env's own vehicle, the
rebuilt road network, and short closed loops inside highway-env."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

pytest.importorskip("highway_env")

from highway_env import utils  # noqa: E402
from highway_env.vehicle.behavior import IDMVehicle  # noqa: E402
from highway_env.vehicle.kinematics import Vehicle  # noqa: E402
from PIL import Image  # noqa: E402

from muacp.adapters.highway import (  # noqa: E402
    ENV_ID,
    HighwayPlant,
    HighwaySettings,
    MuacpHighwayEnv,
    highway_lane_index,
    idm_desired_gap,
    matched_steering,
    normalized_action,
    render_frame,
    road_network,
    traffic_starts,
)
from muacp.cli import main  # noqa: E402
from muacp.experiments.running.run import make_plant, run_episode  # noqa: E402
from muacp.models.road import Road  # noqa: E402
from muacp.models.vehicle import VehicleGeometry, exact_step  # noqa: E402
from muacp.scenario import load_scenario  # noqa: E402
from muacp.simulation.simulator import initial_state  # noqa: E402


def _highway_step(z, accel, steering, length, dt):
    v = Vehicle(None, [z[0], z[1]], z[2], z[3])
    v.LENGTH = length
    v.act({"acceleration": accel, "steering": steering})
    v.step(dt)
    return np.array([*v.position, v.heading, v.speed])


@pytest.mark.parametrize("delta", [-0.3, -0.05, 0.02, 0.2])
def test_matched_steering_gives_muacp_yaw_rate_in_highway_env(delta):
    geometry = VehicleGeometry()
    z = np.array([0.0, 1.0, 0.05, 14.0])
    ours = exact_step(z, np.array([0.5, delta]), geometry, 0.05)
    theirs = _highway_step(z, 0.5, matched_steering(delta, geometry, geometry.length), 4.5, 0.05)
    assert theirs[2] == pytest.approx(ours[2], abs=1e-9)  # same heading change
    assert theirs[3] == pytest.approx(ours[3])
    raw = _highway_step(z, 0.5, delta, 4.5, 0.05)
    # the raw angle turns highway-env's car less: L/2 = 2.25 m against lr = 1.42 m
    assert abs(raw[2] - z[2]) < 0.75 * abs(ours[2] - z[2])


def test_normalized_action_inverts_highway_env_lmap():
    for value in (-4.0, -1.3, 0.0, 2.5, 4.0):
        a = normalized_action(value, -4.0, 4.0)
        assert utils.lmap(a, [-1, 1], [-4.0, 4.0]) == pytest.approx(value)
    assert normalized_action(9.0, -4.0, 4.0) == 1.0


def test_road_network_matches_muacp_lanes_both_directions():
    road = Road(lanes=5, lane_width=3.5, oncoming_lanes=2)
    net = road_network(road, -100.0, 500.0, 30.0)
    for lane in range(road.lanes):
        hw = net.get_lane(highway_lane_index(road, lane))
        assert hw.position(50.0, 0.0)[1] == pytest.approx(road.lane_centre(lane))
        assert math.cos(hw.heading_at(0.0) - road.heading(lane)) == pytest.approx(1.0)
        assert hw.width == pytest.approx(3.5)


def test_road_network_carries_each_lanes_own_width():
    road = Road(lanes=4, lane_widths=(3.0, 3.5, 4.0, 3.25), oncoming_lanes=1)
    net = road_network(road, -100.0, 500.0, 30.0)
    for lane, (low, high) in enumerate([(0.0, 3.0), (3.0, 6.5), (6.5, 10.5), (10.5, 13.75)]):
        hw = net.get_lane(highway_lane_index(road, lane))
        assert hw.width == pytest.approx(high - low)
        assert hw.position(50.0, 0.0)[1] == pytest.approx((low + high) / 2)
        for y in (low + 0.05, high - 0.05):  # highway-env finds the lane by its own width
            assert hw.on_lane(np.array([50.0, y]))


def test_short_highway_episode_is_moved_by_highway_env():
    sc = replace(load_scenario("lane_change_3"), steps=30)
    plant = HighwayPlant(sc)
    episode, metrics = run_episode(sc, plant=plant)
    assert metrics.sim == "highway" and not metrics.collision
    assert metrics.plant_events["crashed"] == []
    states, controls = episode.states(), episode.controls()
    env_range = math.pi / 4  # steering range of the action (wide enough for delta_max)
    for t in (0, 10, 29):
        for k, spec in enumerate(sc.vehicles):
            a, delta = controls[t, k]
            steer = matched_steering(delta, spec.geometry, spec.geometry.length)
            assert abs(steer) < env_range
            expected = _highway_step(states[t, k], a, steer, spec.geometry.length, sc.dt)
            np.testing.assert_allclose(states[t + 1, k], expected, atol=1e-6)


def test_traffic_is_perceived_but_never_heard():
    sc = replace(load_scenario("highway_traffic_3"), steps=8)
    episode, metrics = run_episode(sc, plant=HighwayPlant(sc))
    assert metrics.traffic_vehicles == 8 and metrics.min_gap_traffic > 0
    record = episode.records[-1]
    seen = {d.id for v in record.vehicles for d in v.detections}
    assert {"hw0", "hw1"} <= seen
    heard = {s for v in record.vehicles for s in v.received}
    assert heard <= set(episode.ids)
    assert episode.traffic_states().shape == (9, 8, 4)


def test_2d_simulator_drives_the_traffic_as_humans():
    sc = load_scenario("highway_traffic_3")
    plant = make_plant(sc, "2d")
    fleet = {v.id: initial_state(sc, v.id) for v in sc.vehicles}
    plant.reset(fleet, np.random.default_rng(0))
    placed = len(plant.traffic())
    assert placed + plant.events()["traffic_unplaced"] == sc.traffic.vehicles
    assert placed > 0 and not set(plant.traffic()) & set(fleet)


def test_cli_highway_gif(tmp_path):
    out = tmp_path / "hw"
    code = main(
        [
            "run",
            "lane_change_3",
            "--sim",
            "highway",
            "--gif",
            "--steps",
            "10",
            "--quiet",
            "--no-figures",
            "--out",
            str(out),
        ]
    )
    assert code == 0
    gif = Image.open(out / "highway.gif")
    assert gif.size == HighwaySettings().screen
    # 11 rendered frames (start + 10 steps), every second one, 0.1 s each; Pillow merges
    # identical consecutive frames but keeps their time
    total, frames = 0, []
    for i in range(gif.n_frames):
        gif.seek(i)
        total += gif.info["duration"]
        frames.append(np.asarray(gif.convert("RGB"), dtype=float))
    assert total == 600
    assert len(frames) == 6  # the fleet moves on the road: no two frames alike
    for frame in frames:
        assert frame.mean() > 40.0  # highway-env's grey road, not an all-black frame
        green = (frame[..., 1] > 150) & (frame[..., 0] < 100) & (frame[..., 2] < 60)
        assert green.sum() > 50  # the fleet's colour, FLEET_COLOURS[0]
    assert all(np.abs(a - b).mean() > 0.01 for a, b in zip(frames, frames[1:], strict=False))


def test_frames_are_drawn_even_with_sdl_dummy(monkeypatch):
    """highway-env's viewer stops drawing when SDL_VIDEODRIVER is 'dummy' (the old
    adapter's setting, which gave one black frame): render_frame keeps it drawing."""
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    env = MuacpHighwayEnv({"scenario": "lane_change_3"}, render_mode="rgb_array")
    try:
        assert env.render().max() == 0  # highway-env's own behaviour under dummy
        frame = render_frame(env)
        assert frame.shape == (220, 900, 3) and frame.mean() > 40.0
    finally:
        env.close()


def test_gym_make_wraps_and_rewards_progress_and_safety():
    gym = pytest.importorskip("gymnasium")
    env = gym.make(ENV_ID, config={"scenario": "lane_change_3"}, render_mode="rgb_array")
    env = gym.wrappers.RecordEpisodeStatistics(gym.wrappers.RenderCollection(env))
    obs, _ = env.reset(seed=3)
    base = env.unwrapped
    assert isinstance(base, MuacpHighwayEnv) and len(obs) == 3  # one observation per vehicle
    sc = base.scenario
    cruise = {v.id: (0.0, 0.0) for v in sc.vehicles}
    _, reward, terminated, truncated, info = env.step(base.muacp_action(cruise))
    terms = info["rewards"]
    # 15 m/s of 30 along the lanes; only the LV starts in its target lane
    assert terms["progress"] == pytest.approx(0.5, abs=0.01)
    assert terms["lane"] == pytest.approx(1 / 3)
    assert terms["collision"] == terms["off_road"] == 0.0
    assert reward == pytest.approx(0.5 * terms["progress"] + 0.5 * terms["lane"])
    assert not terminated and not truncated
    faster = {v.id: (4.0, 0.0) for v in sc.vehicles}
    for _ in range(10):
        _, reward_fast, *_ = env.step(base.muacp_action(faster))
    assert reward_fast > reward  # progress pays
    frames = env.render()  # RenderCollection: every frame since the reset
    assert len(frames) == 12 and frames[-1].mean() > 40.0
    # a crash ends the episode, and costs
    base.controlled_vehicles[1].position = base.controlled_vehicles[0].position.copy()
    _, crashed_reward, terminated, _, info = env.step(base.muacp_action(cruise))
    assert terminated and info["rewards"]["collision"] > 0 and crashed_reward < 0
    env.close()


def test_episode_is_truncated_after_the_scenarios_steps():
    gym = pytest.importorskip("gymnasium")
    sc = replace(load_scenario("lane_change_3"), steps=3)
    env = gym.make("muacp.adapters.platoon_env:muacp-platoon-v0", config={"scenario": sc})
    env.reset(seed=0)
    cruise = {v.id: (0.0, 0.0) for v in sc.vehicles}
    flags = [env.step(env.unwrapped.muacp_action(cruise))[3] for _ in range(3)]
    assert flags == [False, False, True]
    env.close()


def test_traffic_starts_outside_the_idm_gap_of_the_car_behind():
    assert idm_desired_gap(12.0, 12.0) == pytest.approx(
        IDMVehicle.DISTANCE_WANTED - Vehicle.LENGTH + 12.0 * IDMVehicle.TIME_WANTED
    )
    assert -IDMVehicle.COMFORT_ACC_MAX * IDMVehicle.COMFORT_ACC_MIN == 15.0
    sc = load_scenario("highway_traffic_3")
    start = {v.id: initial_state(sc, v.id) for v in sc.vehicles}
    for seed in range(20):
        starts = traffic_starts(sc, start, np.random.default_rng(seed))
        assert len(starts) == sc.traffic.vehicles
        cars = [(v.lane, start[v.id][0], start[v.id][3], v.geometry.length) for v in sc.vehicles]
        cars += [(s.lane, s.x, s.v, 5.0) for s in starts]
        for lane in range(sc.road.lanes):
            queue = sorted((c for c in cars if c[0] == lane), key=lambda c: c[1])
            for (_, xb, vb, lb), (_, xa, va, la) in zip(queue, queue[1:], strict=False):
                gap = xa - xb - 0.5 * (la + lb)
                assert gap >= idm_desired_gap(vb, va) - 1e-9
        assert all(sc.traffic.speed[0] <= s.v <= sc.traffic.speed[1] for s in starts)
    # the first car of highway_traffic_3 used to start 13.6 m ahead of the LV: now further
    first = traffic_starts(sc, start, np.random.default_rng(0))
    lv = start["lv"]
    ahead = [s.x - lv[0] - 0.5 * (4.5 + 5.0) for s in first if s.lane == 0]
    assert min(ahead) >= idm_desired_gap(15.0, 12.0)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["lane_change_3", "lane_change_6", "highway_traffic_3"])
def test_bundled_scenarios_succeed_in_highway_env(name):
    sc = load_scenario(name)
    _, metrics = run_episode(sc, plant=HighwayPlant(sc))
    assert metrics.success, metrics
    assert metrics.plant_events["crashed"] == []
