"""Episode metrics on ground truth: exact-footprint collisions, road departures, the typed
result and its flat row."""

from __future__ import annotations

import dataclasses
import json
from dataclasses import replace

import numpy as np
import pytest
from tests.experiments.scripted import LANE_1, platoon, scripted, straight
from tests.helpers import make_scenario

from muacp.experiments.measures.formation_check import AT_REST, FleetEnd, final_min_headway
from muacp.experiments.measures.metrics import EpisodeMetrics, VehicleMetrics, episode_metrics
from muacp.models.footprint import polygon
from muacp.models.vehicle import VehicleGeometry
from muacp.planning.interface import Planner, PlannerOutput
from muacp.simulation.simulator import Simulator

RESULT_ORDER = [
    "scenario",
    "method",
    "seed",
    "success",
    "failure_reasons",
    "deadlock",
    "collision",
    "line_crossings",
    "road_departures",
    "navigation_time",
    "navigation_covered",
    "formation_time",
    "formation_bound",
    "avg_velocity",
    "avg_heading",
    "rms_heading_rate",
    "rms_jerk",
    "rms_steer_rate",
    "rms_measured_jerk",
    "min_gap",
    "min_gap_traffic",
    "final_min_headway",
    "footprint_collision",
    "sim",
    "traffic_vehicles",
    "plant_events",
    "solve_time_ms",
    "optimizer_time_ms",
    "solver_fallbacks",
    "solver_failures",
    "backup_activations",
    "steps",
    "dt",
    "vehicles",
]
"""The keys of ``result.json`` in the order the dict that ``EpisodeMetrics`` replaced had,
with the platoon success fields (``failure_reasons``, ``navigation_covered``,
``formation_time``, ``final_min_headway``) in their places."""


class Constant(Planner):
    """A planner that always commands the same input."""

    method = "constant"

    def __init__(self, u):
        self.u = np.asarray(u, dtype=float)

    def _plan(self, inp):
        return PlannerOutput(self.u, np.repeat(inp.ego[None], 2, axis=0), self.u[None])


def _two_vehicles(lv: dict, fv: dict, steps: int, u_fv=(0.0, 0.0)):
    sc = make_scenario(
        vehicles=[{"id": "lv", "role": "LV", **lv}, {"id": "fv", "role": "FV", **fv}]
    )
    ep = Simulator(sc).run({"lv": Constant([0, 0]), "fv": Constant(u_fv)}, "c", steps=steps)
    return sc, ep


def test_collision_detected_by_exact_footprints():
    _, ep = _two_vehicles({"lane": 0, "x": 10.0, "v": 0.0}, {"lane": 0, "x": 0.0, "v": 10.0}, 20)
    m = episode_metrics(ep)
    assert m.collision and m.min_gap == 0.0 and not m.success
    assert "collision" in m.failure_reasons


def test_road_departure_counts_steps_off_the_road_and_fails_the_run():
    sc, ep = _two_vehicles(
        {"lane": 2, "x": 30.0, "v": 10.0}, {"lane": 0, "x": 0.0, "v": 10.0}, 30, (0.0, -0.1)
    )  # fv steers off
    width = sc.road.width
    bounds = [polygon(*z[:3], 4.5, 1.8).bounds for z in ep.states().reshape(-1, 4)]
    expected = sum(b[1] < -0.05 or b[3] > width + 0.05 for b in bounds)  # Shapely, independently
    assert episode_metrics(ep).road_departures == expected > 0


def test_a_run_that_leaves_the_road_fails():
    """A 3 m wide FV in its target lane, 0.45 m off the centre: in the lane for the metric,
    but its right side is 0.1 m beyond the road edge (more than the 5 cm tolerated) at
    every step."""
    wide = VehicleGeometry(width=3.0)
    sc = make_scenario(
        vehicles=[
            {"id": "lv", "role": "LV", "lane": 0, "x": 30.0, "v": 10.0},
            {"id": "fv", "role": "FV", "lane": 0, "x": 0.0, "v": 10.0, "y_offset": -0.45},
        ]
    )
    sc = replace(sc, vehicles=(sc.vehicles[0], replace(sc.vehicles[1], geometry=wide)))
    ep = Simulator(sc).run({"lv": Constant([0, 0]), "fv": Constant([0, 0])}, "c", steps=5)
    m = episode_metrics(ep)
    assert m.navigation_time == 0.0 and not m.collision and m.line_crossings == 0
    assert m.road_departures == 6 and not m.success
    assert m.failure_reasons == ("departure",)


@pytest.fixture(scope="module")
def metrics() -> EpisodeMetrics:
    _, ep = _two_vehicles({"lane": 1, "x": 30.0, "v": 10.0}, {"lane": 0, "x": 0.0, "v": 10.0}, 8)
    return episode_metrics(ep)


def test_result_json_keeps_its_keys_and_order(metrics):
    data = json.loads(metrics.to_json())
    assert list(data) == RESULT_ORDER
    assert list(data["solve_time_ms"]) == ["median", "p95", "p99", "max"]
    assert list(data["vehicles"][0]) == [f.name for f in dataclasses.fields(VehicleMetrics)]
    assert data == json.loads(json.dumps(metrics.as_dict()))
    assert metrics.to_json() == json.dumps(metrics.as_dict(), indent=2) + "\n"


def test_metrics_are_frozen(metrics):
    with pytest.raises(dataclasses.FrozenInstanceError):
        metrics.success = True  # type: ignore[misc]


def test_row_is_the_dict_it_replaced(metrics):
    """``row(run)`` is exactly the row the jobs module used to copy key by key, plus the
    platoon success columns (``failure_reasons`` joined by ``+``)."""
    m = metrics.as_dict()
    old = dict(
        scenario=m["scenario"],
        method=m["method"],
        sim=m["sim"],
        run=4,
        seed=m["seed"],
        success=m["success"],
        failure_reasons="+".join(m["failure_reasons"]),
        deadlock="",
        collision=m["collision"],
        line_crossings=m["line_crossings"],
        road_departures=m["road_departures"],
        navigation_time=m["navigation_time"],
        navigation_covered=m["navigation_covered"],
        formation_time=m["formation_time"],
        formation_bound=m["formation_bound"],
        avg_velocity=m["avg_velocity"],
        avg_heading=m["avg_heading"],
        min_gap=m["min_gap"],
        final_min_headway=m["final_min_headway"],
        rms_heading_rate=m["rms_heading_rate"],
        rms_jerk=m["rms_jerk"],
        rms_steer_rate=m["rms_steer_rate"],
        solve_ms_median=m["solve_time_ms"]["median"],
        solve_ms_p95=m["solve_time_ms"]["p95"],
        solve_ms_p99=m["solve_time_ms"]["p99"],
        solve_ms_max=m["solve_time_ms"]["max"],
        optimizer_ms_median=m["optimizer_time_ms"]["median"],
        solver_fallbacks=m["solver_fallbacks"],
        solver_failures=m["solver_failures"],
        backup_activations=m["backup_activations"],
        steps=m["steps"],
    )
    row = metrics.row(run=4)
    assert row == old and list(row) == list(old)
    assert list(metrics.row()) == [k for k in old if k != "run"]


# Success as a platoon means it, on scripted episodes (tests/experiments/scripted.py).


def test_a_clean_formation_succeeds():
    xs = (100.0, 84.5, 69.0)  # 11 m bumper gaps at 20 m/s: 0.55 s
    m = episode_metrics(scripted(platoon(xs), straight(xs, 20.0), ("f1", "f2")))
    assert m.success and m.failure_reasons == ()
    assert m.final_min_headway == pytest.approx(11.0 / 20.0)
    assert m.formation_time == 0.0 and m.navigation_time == 0.0 and m.navigation_covered == 2
    assert m.row()["failure_reasons"] == ""


def test_a_006_s_headway_at_the_end_fails_on_headway():
    """A four-lane 'success' as once judged: every car in its lane, 1.26 m bumper gaps at
    21 m/s (0.06 s) at the end."""
    xs = (100.0, 94.24, 88.48)
    m = episode_metrics(scripted(platoon(xs), straight(xs, 21.0), ("f1", "f2")))
    assert not m.collision and m.road_departures == 0 and m.line_crossings == 0
    assert m.formation_time == 0.0  # in lane from the start: the old definition's success
    assert m.success is False and "headway" in m.failure_reasons
    assert m.failure_reasons == ("headway",)
    assert m.final_min_headway == pytest.approx(0.06)
    row = m.row(run=0)
    assert row["failure_reasons"] == "headway" and row["final_min_headway"] == pytest.approx(0.06)
    assert row["success"] is False and row["formation_time"] == 0.0


def test_fvs_in_swapped_order_fail_on_order():
    """f1 holds slot 1 (nominal: ahead at the start) but ends behind f2."""
    sc = platoon((100.0, 84.5, 69.0))
    states = straight((100.0, 69.0, 84.5), 20.0)
    for formation in ((), ("f1", "f2"), ("f1",), ("f1", "f2", "lv")):
        m = episode_metrics(scripted(sc, states, formation))
        assert m.success is False and m.failure_reasons == ("order",), formation
    assert m.row()["failure_reasons"] == "order"


def test_the_lvs_last_broadcast_order_decides():
    """The formation manager reassigned the slots: f2 in slot 1, f1 in slot 2."""
    sc = platoon((100.0, 84.5, 69.0))
    m = episode_metrics(scripted(sc, straight((100.0, 69.0, 84.5), 20.0), ("f2", "f1")))
    assert m.success and m.final_min_headway == pytest.approx(11.0 / 20.0)
    swapped = episode_metrics(scripted(sc, straight((100.0, 84.5, 69.0), 20.0), ("f2", "f1")))
    assert swapped.failure_reasons == ("order",)


def test_every_reason_that_applies_is_listed_in_order():
    """An FV ahead of its LV, and all three outside their target lane (the scenario's lane
    0, while the scripted states drive in lane 1): not merged and out of order."""
    sc = platoon((100.0, 84.5, 69.0), lane=0)
    m = episode_metrics(scripted(sc, straight((100.0, 106.0, 69.0), 20.0)))
    assert m.failure_reasons == ("not_merged", "order")
    assert m.row()["failure_reasons"] == "not_merged+order"
    assert m.navigation_time is None and m.avg_velocity is None and m.avg_heading is None
    assert m.navigation_covered == 0 and m.formation_time is None


def test_leaving_the_lane_before_the_end_is_a_timeout():
    xs = (100.0, 84.5, 69.0)
    states = straight(xs, 20.0)
    states[-1, 2, 1] = LANE_1 - 3.7  # f2 back in lane 0 at the last step
    m = episode_metrics(scripted(platoon(xs), states, ("f1", "f2")))
    assert m.failure_reasons == ("timeout",) and m.formation_time == 0.0
    assert m.vehicles[2].reached_time == 0.0


def test_navigation_figures_are_the_tested_vehicles_windows():
    """f1 changes from lane 0 to lane 1 over 8 steps (heading 0.04 rad on the way, speeding
    up by 1 m/s per step) and is in its lane from step 7 (|dy| = 0.46 m); f2 and the LV are
    in it from the start. The LV (not tested) drives at 10 m/s."""
    xs = (100.0, 70.0, 40.0)
    states = straight(xs, 20.0, steps=10)
    steps = np.arange(11)
    states[:, 0, 3] = 10.0
    states[:, 1, 1] = LANE_1 - 3.7 + 3.7 * np.minimum(steps / 8, 1.0)
    states[1:7, 1, 2] = 0.04
    states[:, 1, 3] = 20.0 + steps
    m = episode_metrics(scripted(platoon(xs), states, ("f1", "f2")))
    assert [v.reached_time for v in m.vehicles] == [0.0, pytest.approx(0.35), 0.0]
    assert m.formation_time == pytest.approx(0.35)
    assert m.navigation_covered == 2
    assert m.navigation_time == pytest.approx((0.35 + 0.0) / 2)
    assert m.avg_velocity == pytest.approx((np.mean(20.0 + np.arange(8)) + 20.0) / 2)
    assert m.avg_heading == pytest.approx((6 * 0.04 / 8 + 0.0) / 2)
    assert m.success


def test_a_follower_at_rest_has_no_time_headway():
    """A follower at a numerically zero speed (a planner's 1e-18 m/s) beside the car it
    follows used to give a headway of -1e17 s; below AT_REST it has none (the standstill
    gap and the order check judge it), a follower just above it still counts."""
    final = np.array([[100.0, 0.0, 0.0, 10.0], [98.0, 3.7, 0.0, 1e-18], [80.0, 0.0, 0.0, 10.0]])
    lengths = np.full(3, 4.5)
    fleet = FleetEnd((0, 1, 2), 1)
    assert final_min_headway(final, lengths, [fleet]) == pytest.approx((98.0 - 80.0 - 4.5) / 10.0)
    final[1, 3] = AT_REST
    assert final_min_headway(final, lengths, [fleet]) == pytest.approx(
        (100.0 - 98.0 - 4.5) / AT_REST
    )
    final[[1, 2], 3] = 0.0
    assert final_min_headway(final, lengths, [fleet]) is None
