"""Human-driven vehicles in the 2D simulator: placement, IDM following, MOBIL lane changes,
yielding, no V2V, the split collision metrics and the refusals of other simulators."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from tests.helpers import make_scenario

from muacp.cli import main
from muacp.config import TrafficSettings, VehicleSpec
from muacp.experiments.measures.ground_truth import closing_speeds, min_time_to_collision
from muacp.experiments.measures.metrics import episode_metrics
from muacp.experiments.running.run import check_simulator
from muacp.models.driver import DriverSettings
from muacp.models.footprint import polygon
from muacp.models.road import Road
from muacp.planning.interface import Planner, PlannerOutput
from muacp.scenario import ScenarioError, scenario_from_dict, scenario_to_dict
from muacp.simulation.humans import HumanTraffic, Scene, _Body, place_humans
from muacp.simulation.plant import KinematicPlant
from muacp.simulation.simulator import Simulator

ROAD3 = Road(lanes=3, lane_width=3.7)


class Cruise(Planner):
    """Keeps the lane at constant speed; remembers what it was given."""

    method = "cruise"

    def __init__(self):
        self.inputs = []

    def _plan(self, inp):
        self.inputs.append(inp)
        u = np.zeros(2)
        return PlannerOutput(u, np.repeat(inp.ego[None], 2, axis=0), u[None])


def _scenario(humans: list[dict], **overrides):
    fleet = [
        {"id": "lv", "role": "LV", "lane": 0, "x": 200.0, "v": 15.0},
        {"id": "fv", "role": "FV", "lane": 1, "x": 190.0, "v": 15.0},
    ]
    return make_scenario(fleet + humans, **overrides)


def _run_humans(sc, steps):
    """The humans' trajectories with the fleet cruising: ``{id: (steps+1, 4)}``."""
    planners = {v.id: Cruise() for v in sc.vehicles}
    ep = Simulator(sc).run(planners, "cruise", steps=steps)
    states = ep.traffic_states()
    return ep, {tid: states[:, m] for m, tid in enumerate(ep.traffic_ids)}


def test_hv_is_moved_out_of_the_fleet_and_round_trips_yaml():
    sc = _scenario([{"id": "h1", "role": "HV", "lane": 2, "x": 0.0, "v": 20.0}])
    assert [v.id for v in sc.vehicles] == ["lv", "fv"] and [h.id for h in sc.humans] == ["h1"]
    assert sc.vehicle("h1").role == "HV"
    data = scenario_to_dict(sc)
    assert [v["id"] for v in data["vehicles"]] == ["lv", "fv", "h1"]
    assert scenario_from_dict(data) == sc


def test_scenario_without_humans_writes_the_same_yaml_keys():
    data = scenario_to_dict(make_scenario())
    assert "driver" not in data["vehicles"][0]
    assert set(data["traffic"]) == {"vehicles", "speed", "spacing", "lanes"}


@pytest.mark.parametrize(
    ("vehicle", "message"),
    [
        ({"id": "h", "role": "HV", "lane": 2, "x": 0.0, "v": 9.0, "slot": 1}, "slot: a human"),
        ({"id": "h", "role": "HV", "lane": 2, "x": 0.0, "v": 9.0, "target_lane": 0}, "target_lane"),
        ({"id": "h", "role": "FV", "lane": 2, "x": 0.0, "v": 9.0, "driver": {}}, "driver: only"),
        (
            {"id": "h", "role": "HV", "lane": 2, "x": 0.0, "v": 9.0, "driver": {"style": "x"}},
            "vehicles[2].driver.style",
        ),
        ({"id": "lv", "role": "HV", "lane": 2, "x": 0.0, "v": 9.0}, "vehicles[2].id: duplicate"),
        ({"id": "h", "role": "HV", "lane": 7, "x": 0.0, "v": 9.0}, "vehicles[2].lane"),
    ],
)
def test_bad_human_fields_are_named(vehicle, message):
    data = scenario_to_dict(make_scenario())
    data["vehicles"].append(vehicle)
    with pytest.raises(ScenarioError) as err:
        scenario_from_dict(data)
    assert message in str(err.value) and "\n" not in str(err.value)


def test_humans_key_and_both_counts_are_refused():
    data = scenario_to_dict(make_scenario())
    data["humans"] = []
    with pytest.raises(ScenarioError, match="humans: unknown key"):
        scenario_from_dict(data)
    with pytest.raises(ValueError, match="density: give density or vehicles"):
        TrafficSettings(vehicles=3, density=10.0)


def test_outside_simulators_refuse_humans_with_one_line():
    sc = _scenario([{"id": "h1", "role": "HV", "lane": 2, "x": 0.0, "v": 20.0}])
    check_simulator(sc, "2d")
    with pytest.raises(ValueError, match=r"^vehicles: human-driven vehicles .*'h1'"):
        check_simulator(sc, "sumo")
    dense = make_scenario(traffic=TrafficSettings(density=10.0))
    with pytest.raises(ValueError, match="^traffic.density: runs only in the 2D simulator"):
        check_simulator(dense, "highway")


def test_density_placement_counts_gaps_and_seeds():
    traffic = TrafficSettings(density=20.0, extent=(100.0, 150.0), trucks=0.3)
    sc = make_scenario(traffic=traffic, road=Road(lanes=3, lane_width=3.7))
    fleet = {"lv": np.array([20.0, 1.85, 0.0, 15.0]), "fv": np.array([10.0, 5.55, 0.0, 15.0])}
    starts, unplaced = place_humans(sc, fleet, np.random.default_rng(1))
    # every lane spans 10 m of fleet + 250 m: round(20 * 0.26) = 5 cars per lane
    assert len(starts) + unplaced == 15 and unplaced <= 2
    again, _ = place_humans(sc, fleet, np.random.default_rng(1))
    assert [s.id for s in again] == [s.id for s in starts]
    assert all(np.array_equal(a.state, b.state) for a, b in zip(again, starts, strict=True))
    other, _ = place_humans(sc, fleet, np.random.default_rng(2))
    assert any(not np.array_equal(a.state, b.state) for a, b in zip(other, starts, strict=False))
    assert not {s.id for s in starts} & set(fleet)
    assert any(s.geometry.length == 12.0 for s in starts)  # trucks among them
    bodies = [(i, z, 4.5, 1.8) for i, z in fleet.items()] + [
        (s.id, s.state, s.geometry.length, s.geometry.width) for s in starts
    ]
    polys = [polygon(*z[:3], length, width) for _i, z, length, width in bodies]
    for a in range(len(bodies)):
        x = bodies[a][1][0]
        assert 10.0 - 100.0 <= x <= 20.0 + 150.0 or a < 2
        for b in range(a + 1, len(bodies)):
            assert shapely.distance(polys[a], polys[b]) >= 1.0 - 1e-9
            za, zb = bodies[a][1], bodies[b][1]
            if abs(za[1] - zb[1]) < 0.1:  # one lane: bumper gap >= 3 m + 0.5 s * v behind
                behind = za if za[0] < zb[0] else zb
                gap = abs(za[0] - zb[0]) - 0.5 * (bodies[a][2] + bodies[b][2])
                assert gap >= 3.0 + 0.5 * behind[3] - 1e-9


def test_idm_follower_settles_behind_a_slow_car_without_contact():
    keep = DriverSettings(threshold=10.0)  # MOBIL never finds a change worth 10 m/s^2
    humans = [
        {
            "id": "slow",
            "role": "HV",
            "lane": 2,
            "x": 60.0,
            "v": 10.0,
            "speed": 10.0,
            "driver": keep,
        },
        {"id": "fast", "role": "HV", "lane": 2, "x": 0.0, "v": 20.0, "speed": 25.0, "driver": keep},
    ]
    sc = _scenario([{**h, "driver": keep} for h in humans], road=Road(lanes=3, lane_width=3.7))
    _ep, traj = _run_humans(sc, 600)
    gap = traj["slow"][:, 0] - traj["fast"][:, 0] - 4.5
    assert gap.min() > 0.0
    p = DriverSettings().params(25.0)
    assert traj["fast"][-1, 3] == pytest.approx(10.0, abs=0.3)
    # IDM's equilibrium gap at v = 10: (s0 + vT) / sqrt(1 - (v/v0)^4) = 17 / 0.987 = 17.2 m
    expected = (p.min_gap + 10.0 * p.time_gap) / np.sqrt(1 - (10.0 / 25.0) ** 4)
    assert gap[-1] == pytest.approx(expected, abs=1.0)
    assert np.allclose(traj["fast"][:, 1], 3.7 * 2.5, atol=1e-6)  # kept its lane


def test_mobil_overtakes_a_slow_car_when_the_next_lane_is_free():
    humans = [
        {"id": "slow", "role": "HV", "lane": 2, "x": 40.0, "v": 10.0, "speed": 10.0},
        {"id": "fast", "role": "HV", "lane": 2, "x": 0.0, "v": 20.0, "speed": 25.0},
    ]
    road = Road(lanes=4, lane_width=3.7)
    fleet = [
        {"id": "lv", "role": "LV", "lane": 0, "x": 400.0, "v": 15.0},
        {"id": "fv", "role": "FV", "lane": 0, "x": 380.0, "v": 15.0},
    ]
    sc = make_scenario(fleet + humans, road=road)
    _ep, traj = _run_humans(sc, 200)
    y = traj["fast"][:, 1]
    assert abs(y[-1] - road.lane_centre(3)) < 0.3 or abs(y[-1] - road.lane_centre(1)) < 0.3
    assert np.all(y > 0.9) and np.all(y < road.width - 0.9)  # on the road throughout
    assert traj["fast"][-1, 0] > traj["slow"][-1, 0]  # and past the slow car


def test_politeness_governs_yielding_to_a_merging_car():
    sc = _scenario([], road=Road(lanes=3, lane_width=3.7))
    traffic = HumanTraffic(sc, [])
    me = _Body("h", np.array([0.0, 1.85, 0.0, 20.0]), 4.5, 1.8)
    # a car ahead in lane 1, moving down into lane 0 at 1 m/s lateral speed
    merging = _Body("m", np.array([40.0, 5.3, -0.05, 20.0]), 4.5, 1.8)
    assert not Scene(ROAD3, [me, merging]).occupied[1, 0]  # not yet in the ego's lane
    polite = DriverSettings(politeness=1.0).params(20.0)
    rude = DriverSettings(politeness=0.0).params(20.0)
    # IDM towards it: gap 35.5 m, at v0 = 20 behind a car doing 20 cos(0.05) along the
    # lane: s* = 32 + 20 (20 - 19.975) / (2 sqrt 3) = 32.144, a = -1.5 (32.144 / 35.5)^2
    # = -1.23 m/s^2, within politeness * decel = 2 of the polite driver, not within 0 of
    # the rude one
    s_star = 32.0 + 20.0 * (20.0 - 20.0 * np.cos(0.05)) / (2 * np.sqrt(3.0))
    expected = -1.5 * (s_star / 35.5) ** 2
    assert traffic._yield(polite, me, 0, Scene(ROAD3, [me, merging])) == pytest.approx(expected)
    near = _Body("m", np.array([25.0, 5.3, -0.05, 20.0]), 4.5, 1.8)  # -3.65: too costly
    assert traffic._yield(polite, me, 0, Scene(ROAD3, [me, near])) == np.inf
    assert traffic._yield(rude, me, 0, Scene(ROAD3, [me, merging])) == np.inf  # never yields
    away = _Body("m", np.array([40.0, 5.3, 0.05, 20.0]), 4.5, 1.8)  # moving away
    assert traffic._yield(polite, me, 0, Scene(ROAD3, [me, away])) == np.inf


def test_humans_never_send_or_hear_v2v_and_are_perceived():
    sc = _scenario(
        [{"id": "h1", "role": "HV", "lane": 2, "x": 195.0, "v": 15.0}],
        traffic=TrafficSettings(density=10.0, extent=(40.0, 40.0)),
    )
    planners = {v.id: Cruise() for v in sc.vehicles}
    ep = Simulator(sc).run(planners, "cruise", steps=5)
    humans = set(ep.traffic_ids)
    assert "h1" in humans and len(humans) > 1 and not humans & set(planners)
    for planner in planners.values():
        for inp in planner.inputs:
            assert {m.sender for m in inp.messages} <= set(planners)
            for m in inp.messages:  # relayed detections carry ids, but no human sends
                assert m.sender not in humans
        assert "h1" in {d.id for d in planner.inputs[-1].detections}
    assert all(set(v.received) <= set(planners) for r in ep.records for v in r.vehicles)


def test_no_humans_draws_nothing_and_reports_nothing():
    sc = make_scenario()
    plant = KinematicPlant(sc)
    rng = np.random.default_rng(0)
    before = rng.bit_generator.state
    plant.reset({"lv": np.zeros(4), "fv": np.ones(4)}, rng)
    assert rng.bit_generator.state == before and plant.traffic() == {} and plant.events() == {}
    ep = Simulator(sc).run({v.id: Cruise() for v in sc.vehicles}, "cruise", steps=3)
    assert "humans" not in episode_metrics(ep).as_dict()


def test_time_to_collision_and_striker_by_hand():
    fleet = np.array([[[0.0, 0.0, 0.0, 20.0]]])
    other = np.array([[[30.0, 0.5, 0.0, 10.0]]])
    sizes = np.array([[4.0, 2.0]])
    # bumper gap 30 - 4 = 26 m, closing at 10 m/s: 2.6 s
    assert min_time_to_collision(fleet, sizes, other, sizes) == pytest.approx(2.6)
    beside = np.array([[[30.0, 3.0, 0.0, 10.0]]])  # no lateral overlap: no TTC
    assert min_time_to_collision(fleet, sizes, beside, sizes) is None
    # fleet at 20 m/s towards a car ahead at 10 m/s: the fleet car closes at 20, the other
    # moves away at 10 (closes at -10)
    a, b = closing_speeds(fleet[0, 0], other[0, 0])
    assert a == pytest.approx(20.0 * 30 / np.hypot(30, 0.5)) and b < 0


def test_a_human_cutting_in_is_counted_as_human_into_fleet():
    # a driver 0.7 m beside the LV, heading into it at 0.5 rad: contact, and the human struck
    humans = [
        {
            "id": "h1",
            "role": "HV",
            "lane": 1,
            "x": 200.0,
            "v": 15.0,
            "heading": -0.5,
            "y_offset": -1.2,
        }
    ]
    sc = _scenario(humans, road=Road(lanes=3, lane_width=3.7))
    sc = type(sc)(
        **{
            **sc.__dict__,
            "vehicles": sc.vehicles[:1]
            + (VehicleSpec(id="fv", role="FV", lane=2, x=150.0, v=15.0),),
        }
    )
    ep = Simulator(sc).run({v.id: Cruise() for v in sc.vehicles}, "cruise", steps=20)
    m = episode_metrics(ep)
    assert m.collision and m.humans["human_into_fleet"] == 1
    assert m.humans["fleet_into_human"] == 0 and m.humans["fleet_fleet"] == 0
    row = m.row()
    assert row["human_human_into_fleet"] == 1 and row["human_vehicles"] == 1


def test_cli_runs_a_scenario_with_humans(tmp_path):
    path = tmp_path / "mixed.yaml"
    path.write_text(
        "name: mixed\nsteps: 10\nroad: {lanes: 3, lane_width: 3.7}\n"
        "vehicles:\n"
        "  - {id: lv, role: LV, lane: 0, x: 20.0, v: 15.0}\n"
        "  - {id: fv, role: FV, lane: 1, x: 5.0, v: 15.0}\n"
        "  - {id: h1, role: HV, lane: 0, x: -5.0, v: 16.0, driver: {style: aggressive}}\n"
        "traffic: {density: 10, speed_offset: [-2, 2]}\n"
    )
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    import json

    result = json.loads((tmp_path / "out" / "result.json").read_text())
    assert result["humans"]["vehicles"] >= 1 and result["traffic_vehicles"] >= 1
    assert main(["run", str(path), "--sim", "sumo", "--out", str(tmp_path / "s"), "-q"]) == 2
    assert not (tmp_path / "s").exists()


def test_human_human_contacts_are_reported_once_and_are_not_the_fleets():
    humans = [
        {"id": "h1", "role": "HV", "lane": 2, "x": 0.0, "v": 10.0},
        {"id": "h2", "role": "HV", "lane": 2, "x": 3.0, "v": 10.0},  # bodies overlap 1.5 m
    ]
    sc = _scenario(humans, road=Road(lanes=3, lane_width=3.7))
    ep, _traj = _run_humans(sc, 5)
    contacts = ep.plant_events["human_collisions"]
    assert [c[:2] for c in contacts] == [["h1", "h2"]] and contacts[0][2] == pytest.approx(0.05)
    m = episode_metrics(ep)
    assert m.humans["human_human"] == 1 and not m.collision
