"""Shared factories: small scenarios and a solved MPC problem."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from muacp.config import Limits, PlannerSettings, Scenario, VehicleSpec, Weights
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


@pytest.fixture
def scenario() -> Scenario:
    return make_scenario()


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


@pytest.fixture
def settings() -> PlannerSettings:
    return PlannerSettings()
