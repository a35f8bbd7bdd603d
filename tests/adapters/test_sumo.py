"""SUMO plant: the fleet moves exactly as in the 2D simulator while SUMO carries it, SUMO's
traffic is reported in muacp's frame and perceived, runs are reproducible, the CLI and
sweeps take ``sim: sumo``, and TraCI reaches a running SUMO."""

from __future__ import annotations

import json
import math
import subprocess
from dataclasses import replace

import numpy as np
import pytest

pytest.importorskip("libsumo")
pytest.importorskip("sumolib")

import sumolib  # noqa: E402

from muacp.adapters.sumo import SumoPlant, SumoSettings, sumo_bin  # noqa: E402
from muacp.adapters.sumo_net import write_network  # noqa: E402
from muacp.cli import main  # noqa: E402
from muacp.experiments.running.run import make_plant, run_episode  # noqa: E402
from muacp.experiments.studies.experiment import sweep_from_file  # noqa: E402
from muacp.models.vehicle import exact_step  # noqa: E402
from muacp.scenario import load_scenario  # noqa: E402
from muacp.simulation.plant import KinematicPlant  # noqa: E402
from muacp.simulation.simulator import start_states  # noqa: E402


def _scenario(name: str = "lane_change_3", vehicles: int = 6, steps: int = 40):
    return load_scenario(name, {"traffic.vehicles": vehicles, "steps": steps})


def test_fleet_moves_by_the_exact_bicycle_and_sumo_carries_it():
    sc = _scenario()
    start = start_states(sc, np.random.default_rng(0))
    sumo, kinematic = SumoPlant(sc), KinematicPlant(sc)
    try:
        a = sumo.reset(start, np.random.default_rng(1))
        b = kinematic.reset(start, np.random.default_rng(1))
        commands = {v.id: np.array([0.5, 0.04 * (k - 1)]) for k, v in enumerate(sc.vehicles)}
        for t in range(15):
            expected = {
                i: exact_step(z, commands[i], sc.vehicles[0].geometry, sc.dt) for i, z in a.items()
            }
            a = sumo.step(commands, t * sc.dt, np.random.default_rng(t))
            b = kinematic.step(commands, t * sc.dt, np.random.default_rng(t))
            for vid in a:
                np.testing.assert_allclose(a[vid], b[vid], atol=1e-12)
                np.testing.assert_allclose(a[vid], expected[vid], atol=1e-12)
        assert sumo.events()["fleet_pose_error_m"] < 1e-6  # SUMO holds the poses it was given
        api = sumo._api
        for vid, z in a.items():
            assert api.vehicle.getSpeed(vid) == pytest.approx(z[3])
    finally:
        sumo.close()


def test_traffic_starts_on_muacp_lanes_and_moves_along_them():
    sc = _scenario()
    plant = SumoPlant(sc)
    try:
        start = start_states(sc, np.random.default_rng(0))
        plant.reset(start, np.random.default_rng(4))
        first = plant.traffic()
        assert len(first) == 6
        fleet_x = [float(z[0]) for z in start.values()]
        behind = [t for t in first.values() if t.state[0] < min(fleet_x)]
        assert len(behind) == round(0.25 * 6)  # SumoSettings.behind
        for car in first.values():
            lane = sc.road.lane_of(car.state[1])
            assert car.state[1] == pytest.approx(sc.road.lane_centre(lane), abs=1e-9)
            assert car.state[2] == pytest.approx(0.0, abs=1e-9)
            assert sc.traffic.speed[0] <= car.state[3] <= sc.traffic.speed[1]
            assert car.geometry.length == 5.0
        for t in range(10):
            plant.step({v.id: np.zeros(2) for v in sc.vehicles}, t * sc.dt, np.random.default_rng())
        for tid, car in plant.traffic().items():
            assert car.state[0] > first[tid].state[0]  # driven by SUMO towards +x
    finally:
        plant.close()


def test_oncoming_traffic_heads_towards_minus_x():
    sc = load_scenario("two_way_6lane", {"traffic.vehicles": 6, "traffic.lanes": [3, 4, 5]})
    plant = SumoPlant(sc, SumoSettings(behind=0.0))
    try:
        plant.reset(start_states(sc, np.random.default_rng(0)), np.random.default_rng(2))
        first = plant.traffic()
        for _ in range(5):
            plant.step({v.id: np.zeros(2) for v in sc.vehicles}, 0.0, np.random.default_rng())
        for tid, car in plant.traffic().items():
            assert sc.road.direction(sc.road.lane_of(car.state[1])) == -1
            assert car.state[2] == pytest.approx(math.pi, abs=0.05)  # near pi, not -pi
            assert car.state[0] < first[tid].state[0]
        assert plant.events()["fleet_pose_error_m"] < 1e-6  # both directions placed exactly
    finally:
        plant.close()


def test_runs_are_reproducible_from_the_seed():
    # no deadline: a call cut short by the machine's load would differ run to run
    sc = replace(_scenario(steps=15), solver=replace(_scenario().solver, deadline=None))
    runs = [run_episode(sc, plant=SumoPlant(sc), seed=5)[0].traffic_states() for _ in range(2)]
    np.testing.assert_array_equal(runs[0], runs[1])
    other = run_episode(sc, plant=SumoPlant(sc), seed=6)[0].traffic_states()
    assert other.shape != runs[0].shape or not np.array_equal(other, runs[0])


def test_traffic_is_perceived_but_never_heard():
    sc = _scenario(steps=8)
    episode, metrics = run_episode(sc, plant=SumoPlant(sc))
    assert metrics.sim == "sumo" and metrics.traffic_vehicles == 6
    seen = {d.id for v in episode.records[-1].vehicles for d in v.detections}
    assert seen & set(episode.traffic_ids)
    heard = {s for v in episode.records[-1].vehicles for s in v.received}
    assert heard <= set(episode.ids)


def test_cli_lane_change_3_with_sumo_traffic(tmp_path):
    out = tmp_path / "run"
    args = ["run", "lane_change_3", "--sim", "sumo", "--set", "traffic.vehicles=6"]
    assert main([*args, "--quiet", "--no-figures", "--out", str(out)]) == 0
    result = json.loads((out / "result.json").read_text())
    metrics = result.get("metrics", result)
    assert metrics["sim"] == "sumo" and metrics["traffic_vehicles"] == 6
    assert metrics["collision"] is False and metrics["min_gap_traffic"] > 0
    with np.load(out / "episode.npz") as npz:
        assert npz["traffic_states"].shape == (_steps(out) + 1, 6, 4)
        assert np.all(np.isfinite(npz["traffic_states"]))


def _steps(run_dir) -> int:
    return load_scenario(run_dir / "scenario.yaml").steps


def test_make_plant_and_sweeps_take_sumo(tmp_path):
    sc = _scenario()
    assert isinstance(make_plant(sc, "sumo"), SumoPlant)
    with pytest.raises(ValueError, match="port"):
        SumoSettings(port=0)
    sweep = tmp_path / "s.yaml"
    sweep.write_text(
        "name: s\nscenarios: [lane_change_3]\nsim: sumo\nruns: 1\n"
        "grid: {traffic.vehicles: [2, 4], traffic.spacing: [1.0, 2.0]}\n"
    )
    config = sweep_from_file(sweep)
    assert config.sim == "sumo" and len(config.points()) == 4


def test_traci_reaches_a_running_sumo(tmp_path):
    sc = _scenario(steps=5)
    net = write_network(sc.road, 0.0, 100.0, 30.0, tmp_path, sumo_bin())  # any network
    port = sumolib.miscutils.getFreeSocketPort()
    server = subprocess.Popen(
        [str(sumo_bin() / "sumo"), "--remote-port", str(port), "-n", str(net)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:  # SumoPlant retries the connection while the server starts
        episode, metrics = run_episode(sc, plant=SumoPlant(sc, SumoSettings(port=port)))
        local, _ = run_episode(sc, plant=SumoPlant(sc))
        assert metrics.sim == "sumo" and metrics.traffic_vehicles == 6
        np.testing.assert_allclose(episode.traffic_states(), local.traffic_states(), atol=1e-9)
    finally:
        try:
            server.wait(timeout=20)  # closing the connection ends that SUMO
        except subprocess.TimeoutExpired:
            server.kill()
