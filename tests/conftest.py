"""Shared factories: small scenarios and a solved MPC problem."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from muacp.config import PlannerSettings, Scenario, VehicleSpec, Weights
from muacp.models.limits import Limits
from muacp.models.road import Road
from muacp.models.vehicle import VehicleGeometry
from muacp.planning.mpc import MPCSpec


def make_scenario(vehicles: list[dict] | None = None, **overrides) -> Scenario:
    """A three-lane scenario: LV in lane 0, one FV in lane 1, unless told otherwise."""
    if vehicles is None:
        vehicles = [
            {"id": "lv", "role": "LV", "lane": 0, "x": 20.0, "v": 15.0},
            {"id": "fv", "role": "FV", "lane": 1, "x": 10.0, "v": 15.0},
        ]
    specs = tuple(VehicleSpec(**v) for v in vehicles)
    road = overrides.pop("road", Road(lanes=3, lane_width=3.7))
    base = Scenario(name="test", vehicles=specs, road=road)
    return replace(base, **overrides)


def make_mpc_spec(horizon: int = 15, slots: int = 2, model: str = "exact") -> MPCSpec:
    return MPCSpec(
        horizon=horizon,
        slots=slots,
        dt=0.05,
        geometry=VehicleGeometry(),
        limits=Limits(),
        weights=Weights(),
        model=model,
    )


def lane_change_problem(spec: MPCSpec, nb_states: list[np.ndarray], margin: float) -> dict:
    """The arguments of an MPC solve: the ego at 15 m/s in the middle lane heading for lane 0,
    with the given neighbour predictions ``(N+1, 4)`` in the first slots (margin ``margin``)."""
    from muacp.planning.reference import reference

    n, m = spec.horizon, spec.slots
    z0 = np.array([0.0, 5.55, 0.0, 15.0])
    zref, _ = reference(
        z0, (5.55, 0.0, 0.0), 1.85, 15.0 * 0.05 * np.arange(n + 1), np.full(n + 1, 15.0),
        spec.dt, spec.geometry, spec.limits, 1.0, 2.0, 0.3, 5.0,
    )  # fmt: skip
    nb_poses = np.zeros((m, n, 3))
    active = np.zeros(m, dtype=bool)
    for j, st in enumerate(nb_states):
        nb_poses[j], active[j] = st[1:, :3], True
    nb_poses[~active, :, 0] = -1e3
    return {
        "z0": z0,
        "u_prev": np.zeros(2),
        "zref": zref,
        "nb_poses": nb_poses,
        "nb_half": np.full((m, 2), [2.25, 0.9]),
        "margins": np.full((m, n), margin),
        "active": active,
        "y_bounds": (0.9, 10.2),
    }


@pytest.fixture
def scenario() -> Scenario:
    return make_scenario()


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


@pytest.fixture
def settings() -> PlannerSettings:
    return PlannerSettings()


def random_scenario(seed: int, steps: int = 120) -> Scenario:
    """A random one-way scenario: 2-5 lanes, 3-7 vehicles, 8-28 m/s, starts >= 9 m apart."""
    from muacp.scenario import scenario_from_dict

    rng = np.random.default_rng(seed)
    lanes = int(rng.integers(2, 6))
    n = int(rng.integers(3, 8))
    v0 = float(rng.uniform(8, 28))
    lv_lane = int(rng.integers(0, lanes))
    vehicles = [{"id": "lv", "role": "LV", "lane": lv_lane, "x": 12.0 * n, "v": round(v0, 2)}]
    occupied = {lv_lane: [12.0 * n]}
    for k in range(1, n):
        for _ in range(100):
            lane, x = int(rng.integers(0, lanes)), float(rng.uniform(0, 12.0 * n))
            if all(abs(x - o) > 9.0 for o in occupied.get(lane, [])):
                break
        occupied.setdefault(lane, []).append(x)
        vehicles.append(
            {
                "id": f"f{k}",
                "role": "FV",
                "lane": lane,
                "x": round(x, 2),
                "v": round(v0 + float(rng.uniform(-2, 2)), 2),
            }
        )
    return scenario_from_dict(
        {"name": f"random{seed}", "steps": steps, "road": {"lanes": lanes}, "vehicles": vehicles}
    )
