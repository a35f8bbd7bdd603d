"""highway-env adapter: steering and action mapping against highway-env's own vehicle, the
rebuilt road network, and short closed loops inside highway-env."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

pytest.importorskip("highway_env")

from highway_env import utils  # noqa: E402
from highway_env.vehicle.kinematics import Vehicle  # noqa: E402
from PIL import Image  # noqa: E402

from muacp.adapters.highway import (  # noqa: E402
    HighwayPlant,
    HighwaySettings,
    highway_lane_index,
    matched_steering,
    normalized_action,
    road_network,
)
from muacp.cli import main  # noqa: E402
from muacp.experiments.run import make_plant, run_episode  # noqa: E402
from muacp.models.road import Road  # noqa: E402
from muacp.models.vehicle import VehicleGeometry, exact_step  # noqa: E402
from muacp.scenario import load_scenario  # noqa: E402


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


def test_2d_simulator_refuses_traffic(tmp_path, capsys):
    sc = load_scenario("highway_traffic_3")
    with pytest.raises(ValueError, match="traffic.vehicles"):
        make_plant(sc, "2d")
    assert main(["run", "highway_traffic_3", "--out", str(tmp_path / "x"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("muacp: error: traffic.vehicles") and "\n" not in err
    assert not (tmp_path / "x").exists()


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
    # identical consecutive frames (the camera follows the fleet) but keeps their time
    total = 0
    for i in range(gif.n_frames):
        gif.seek(i)
        total += gif.info["duration"]
    assert total == 600


@pytest.mark.slow
@pytest.mark.parametrize("name", ["lane_change_3", "lane_change_6", "highway_traffic_3"])
def test_bundled_scenarios_succeed_in_highway_env(name):
    sc = load_scenario(name)
    _, metrics = run_episode(sc, plant=HighwayPlant(sc))
    assert metrics.success, metrics
    assert metrics.plant_events["crashed"] == []
