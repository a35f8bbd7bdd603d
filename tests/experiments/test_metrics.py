"""Episode metrics on ground truth: exact-footprint collisions, road departures, the typed
result and its flat row."""

from __future__ import annotations

import dataclasses
import json
from dataclasses import replace

import numpy as np
import pytest
from tests.helpers import make_scenario

from muacp.experiments.metrics import EpisodeMetrics, VehicleMetrics, episode_metrics
from muacp.models.footprint import polygon
from muacp.models.vehicle import VehicleGeometry
from muacp.planning.interface import Planner, PlannerOutput
from muacp.simulation.simulator import Simulator

RESULT_ORDER = [
    "scenario",
    "method",
    "seed",
    "success",
    "collision",
    "line_crossings",
    "road_departures",
    "navigation_time",
    "avg_velocity",
    "avg_heading",
    "rms_heading_rate",
    "rms_jerk",
    "rms_steer_rate",
    "rms_measured_jerk",
    "min_gap",
    "min_gap_traffic",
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
"""The keys of ``result.json`` in the order the dict that ``EpisodeMetrics`` replaced had."""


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


@pytest.fixture(scope="module")
def metrics() -> EpisodeMetrics:
    _, ep = _two_vehicles({"lane": 1, "x": 30.0, "v": 10.0}, {"lane": 0, "x": 0.0, "v": 10.0}, 8)
    return episode_metrics(ep)


def test_result_json_keeps_its_keys_and_order(metrics):
    data = json.loads(metrics.to_json())
    assert list(data) == RESULT_ORDER
    assert list(data["solve_time_ms"]) == ["median", "p95", "max"]
    assert list(data["vehicles"][0]) == [f.name for f in dataclasses.fields(VehicleMetrics)]
    assert data == json.loads(json.dumps(metrics.as_dict()))
    assert metrics.to_json() == json.dumps(metrics.as_dict(), indent=2) + "\n"


def test_metrics_are_frozen(metrics):
    with pytest.raises(dataclasses.FrozenInstanceError):
        metrics.success = True  # type: ignore[misc]


def test_row_is_the_dict_it_replaced(metrics):
    """``row(run)`` is exactly the row the jobs module used to copy key by key."""
    m = metrics.as_dict()
    old = dict(
        scenario=m["scenario"],
        method=m["method"],
        sim=m["sim"],
        run=4,
        seed=m["seed"],
        success=m["success"],
        collision=m["collision"],
        line_crossings=m["line_crossings"],
        road_departures=m["road_departures"],
        navigation_time=m["navigation_time"],
        avg_velocity=m["avg_velocity"],
        avg_heading=m["avg_heading"],
        min_gap=m["min_gap"],
        rms_heading_rate=m["rms_heading_rate"],
        rms_jerk=m["rms_jerk"],
        rms_steer_rate=m["rms_steer_rate"],
        solve_ms_median=m["solve_time_ms"]["median"],
        solve_ms_p95=m["solve_time_ms"]["p95"],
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
