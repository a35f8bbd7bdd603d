"""The fleet on a user's SUMO network: placed at ``to_world`` of its curvilinear state, among
SUMO's own demand (perceived, never heard), and a short episode on the bundled on-ramp."""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("libsumo")
pytest.importorskip("sumolib")

from muacp.adapters.sumo import sumo_bin  # noqa: E402
from muacp.adapters.sumo_network import PARK_D, SumoNetworkPlant  # noqa: E402
from muacp.adapters.sumo_scenario import scenario_on_network  # noqa: E402
from muacp.cli import main  # noqa: E402
from muacp.experiments.running.run import check_simulator, make_plant, run_episode  # noqa: E402
from muacp.models.vehicle import frenet_step  # noqa: E402
from muacp.scenario import load_scenario  # noqa: E402
from muacp.simulation.simulator import start_states  # noqa: E402

BUNDLED = Path(str(resources.files("muacp").joinpath("scenarios")))
NET = BUNDLED / "sumo" / "on_ramp.net.xml"
ROUTES = BUNDLED / "sumo" / "on_ramp.rou.xml"
LEFTHAND = Path(__file__).resolve().parents[1] / "data" / "sumo" / "on_ramp_lefthand.net.xml"

if not (sumo_bin() / "sumo").is_file():
    pytest.skip("the sumo binary is not installed", allow_module_level=True)


def _scenario(**overrides):
    sc = load_scenario("sumo_on_ramp", {"steps": 40, **overrides})
    return scenario_on_network(sc, BUNDLED)


@pytest.mark.parametrize("net", [NET, LEFTHAND], ids=["right-hand", "left-hand"])
def test_sumo_holds_the_fleet_at_to_world_of_its_curvilinear_state(net):
    sc = _scenario(**{"sumo.net": str(net)})
    plant = SumoNetworkPlant(sc)
    try:
        z = plant.reset(start_states(sc, np.random.default_rng(0)), np.random.default_rng(1))
        commands = {v.id: np.array([0.3, 0.02]) for v in sc.vehicles}
        for t in range(10):
            expected = {
                i: frenet_step(
                    s, commands[i], sc.vehicles[0].geometry, sc.dt, float(sc.road.curvature(s[0]))
                )
                for i, s in z.items()
            }
            z = plant.step(commands, t * sc.dt, np.random.default_rng(t))
            for vid, state in z.items():
                np.testing.assert_allclose(state, expected[vid], atol=1e-12)
        api = plant._api
        for vid, state in z.items():
            world = sc.road.to_world(state)
            length = sc.vehicles[0].geometry.length
            xf, yf = api.vehicle.getPosition(vid)
            front = world[:2] + 0.5 * length * np.array([np.cos(world[2]), np.sin(world[2])])
            assert np.hypot(xf - front[0], yf - front[1]) < 1e-6
        assert plant.events()["fleet_pose_error_m"] < 1e-6
    finally:
        plant.close()


def test_sumos_demand_fills_slots_in_the_road_frame():
    sc = _scenario()
    plant = SumoNetworkPlant(sc)
    try:
        plant.reset(start_states(sc, np.random.default_rng(0)), np.random.default_rng(3))
        for t in range(20):
            plant.step({v.id: np.zeros(2) for v in sc.vehicles}, t * sc.dt, np.random.default_rng())
        cars = plant.traffic()
        assert len(cars) == plant.events()["sumo_slots"] == 3 * sc.sumo.tracked  # 3 sizes
        used = {k: c for k, c in cars.items() if c.state[1] > PARK_D + 1.0}
        assert used, "the warm-up put SUMO's cars around the fleet"
        api = plant._api
        for tid, car in used.items():
            sumo_id = plant._slots[plant._traffic_ids.index(tid)]
            world = sc.road.to_world(car.state)
            xf, yf = api.vehicle.getPosition(sumo_id)
            front = world[:2] + 0.5 * car.geometry.length * np.array(
                [np.cos(world[2]), np.sin(world[2])]
            )
            assert np.hypot(xf - front[0], yf - front[1]) < 1e-6
            assert car.geometry.length == pytest.approx(api.vehicle.getLength(sumo_id))
        assert plant.events()["sumo_cleared"] >= 0
    finally:
        plant.close()


def test_a_scenario_without_the_networks_road_is_refused():
    sc = load_scenario("lane_change_3", {"sumo": {"net": str(NET), "edge": "merge"}})
    with pytest.raises(ValueError, match="road: not the road of sumo.net"):
        make_plant(sc, "sumo")
    with pytest.raises(ValueError, match="traffic.vehicles: on a SUMO network"):
        check_simulator(_scenario(**{"traffic.vehicles": 3}), "sumo")
    unresolved = load_scenario("sumo_on_ramp")  # relative files, as a sweep would load it
    with pytest.raises(ValueError, match="sumo.net: no file 'sumo/on_ramp.net.xml' from the"):
        check_simulator(unresolved, "sumo")
    check_simulator(unresolved, "2d")  # the 2D simulator needs only the road it carries


@pytest.mark.slow
def test_an_episode_on_the_bundled_on_ramp_has_no_collision(tmp_path):
    out = tmp_path / "run"
    code = main(["run", "sumo_on_ramp", "--sim", "sumo", "--no-figures", "-q", "--out", str(out)])
    assert code == 0
    result = json.loads((out / "result.json").read_text())
    m = result.get("metrics", result)
    assert m["collision"] is False and m["road_departures"] == 0
    assert m["plant_events"]["sumo_edges"] == ["merge", "main_out"]
    assert m["plant_events"]["traffic_spawned"] > 0  # SUMO's cars were around
    assert m["plant_events"]["fleet_pose_error_m"] < 1e-6
    written = load_scenario(out / "scenario.yaml")
    assert written.road.curved and written.sumo.net == str(NET.resolve())


@pytest.mark.slow
def test_a_sumocfg_brings_the_network_and_its_demand(tmp_path):
    cfg = tmp_path / "on_ramp.sumocfg"
    cfg.write_text(
        f'<configuration><input><net-file value="{NET}"/>'
        f'<route-files value="{ROUTES}"/></input></configuration>'
    )
    out = tmp_path / "run"
    args = ["run", "sumo_on_ramp", "--sim", "sumo", "--sumocfg", str(cfg), "--steps", "20"]
    assert main([*args, "--no-figures", "-q", "--out", str(out)]) == 0
    written = load_scenario(out / "scenario.yaml")
    assert written.sumo.sumocfg == str(cfg) and written.sumo.routes == ()
    assert written.sumo.net == str(NET.resolve())


def test_traffic_is_perceived_but_never_heard():
    sc = _scenario(steps=10)
    episode, metrics = run_episode(sc, plant=SumoNetworkPlant(sc))
    assert metrics.sim == "sumo"
    heard = {s for v in episode.records[-1].vehicles for s in v.received}
    assert heard <= set(episode.ids)


def test_runs_on_a_network_are_reproducible_from_the_seed():
    # no deadline: a call cut short by the machine's load would differ run to run
    sc = _scenario(steps=10, **{"solver.deadline": None})
    runs = [run_episode(sc, plant=SumoNetworkPlant(sc), seed=5)[0] for _ in range(2)]
    np.testing.assert_array_equal(runs[0].traffic_states(), runs[1].traffic_states())
    np.testing.assert_array_equal(runs[0].states(), runs[1].states())
    other = run_episode(sc, plant=SumoNetworkPlant(sc), seed=6)[0]
    assert not np.array_equal(other.traffic_states(), runs[0].traffic_states())


def _sweep_beside_its_network(tmp_path):
    """A sweep file, its scenario and the network in the user's own folder, named
    relative to the scenario file (not to the working directory)."""
    import shutil

    folder = tmp_path / "study"
    (folder / "nets").mkdir(parents=True)
    shutil.copy(NET, folder / "nets" / "ramp.net.xml")
    shutil.copy(ROUTES, folder / "nets" / "ramp.rou.xml")
    text = resources.files("muacp").joinpath("scenarios/sumo_on_ramp.yaml").read_text()
    text = text.replace("sumo/on_ramp.net.xml", "nets/ramp.net.xml")
    text = text.replace("sumo/on_ramp.rou.xml", "nets/ramp.rou.xml")
    (folder / "ramp.yaml").write_text(text.replace("name: sumo_on_ramp", "name: my_ramp"))
    (folder / "sweep.yaml").write_text(
        "name: my_ramp_sweep\nscenarios: [ramp.yaml]\nmethods: [muacp]\nruns: 1\n"
        "steps: 4\nsim: sumo\ngrid: {sumo.warmup: [2.0]}\n"
    )
    return folder


def test_a_sweep_takes_a_network_scenarios_files_from_its_folder(tmp_path, monkeypatch):
    folder = _sweep_beside_its_network(tmp_path)
    monkeypatch.chdir(tmp_path)  # the working directory holds none of the files
    out = tmp_path / "out"
    assert main(["experiment", str(folder / "sweep.yaml"), "-q", "--out", str(out)]) == 0
    row = json.loads((out / "runs.jsonl").read_text().splitlines()[0])["row"]
    assert row["error"] is None and row["sim"] == "sumo" and row["scenario"] == "my_ramp"
    ran = load_scenario(out / "scenarios" / "my_ramp.yaml")
    assert ran.sumo.net == str((folder / "nets" / "ramp.net.xml").resolve())
    assert ran.sumo.routes == (str((folder / "nets" / "ramp.rou.xml").resolve()),)


def test_a_sweep_naming_a_missing_network_file_is_refused_before_it_runs(tmp_path, capsys):
    folder = _sweep_beside_its_network(tmp_path)
    (folder / "nets" / "ramp.net.xml").unlink()
    out = tmp_path / "out"
    assert main(["experiment", str(folder / "sweep.yaml"), "-q", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "sumo.net: no file 'nets/ramp.net.xml'" in err[0]
    assert not out.exists()
