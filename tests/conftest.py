"""Shared fixtures; the factories they use live in :mod:`tests.helpers`."""

from __future__ import annotations

import numpy as np
import pytest

from muacp.config import PlannerSettings, Scenario, SolverSettings
from tests.helpers import make_scenario


@pytest.fixture
def scenario() -> Scenario:
    return make_scenario()


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


@pytest.fixture
def settings() -> PlannerSettings:
    return PlannerSettings()


@pytest.fixture
def solver_settings() -> SolverSettings:
    return SolverSettings()
