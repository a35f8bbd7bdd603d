"""Rain: the simulator's grip model and the planner's mismatch estimate."""

from __future__ import annotations

import numpy as np
import pytest

from muacp.models.limits import Limits
from muacp.models.vehicle import VehicleGeometry, exact_step
from muacp.uncertainty.motion import MismatchEstimator, actuate
from muacp.uncertainty.settings import Schedule, WeatherSettings

G = VehicleGeometry()


def test_dry_road_transmits_commands_exactly(rng):
    u = np.array([1.0, 0.1])
    assert actuate(u, 0.0, WeatherSettings(), Limits(), rng) == pytest.approx(u)


def test_rain_scales_commands_by_grip(rng):
    weather = WeatherSettings(
        rain=Schedule.constant(25.0), rain_ref=50.0, grip_loss=0.4, accel_noise=0.0, steer_noise=0.0
    )
    out = actuate(np.array([2.0, 0.1]), 0.0, weather, Limits(), rng)
    assert out == pytest.approx([2.0 * 0.8, 0.1 * 0.8])


def test_estimator_recovers_the_grip_ratio():
    dt, g = 0.05, 0.7
    est = MismatchEstimator(G, dt, window=40)
    z = np.array([0.0, 0.0, 0.0, 15.0])
    rng = np.random.default_rng(1)
    u_prev = np.zeros(2)
    for t in range(80):
        ratios = est.update(z, u_prev)
        u = np.array([1.5 * np.sin(t / 5), 0.05 * np.cos(t / 7)])
        z = exact_step(z, g * u + rng.normal(0, [0.02, 0.0005]), G, dt)
        u_prev = u
    assert ratios == pytest.approx([g, g], abs=0.08)


def test_estimator_stays_at_one_without_excitation():
    est = MismatchEstimator(G, 0.05)
    z = np.array([0.0, 0.0, 0.0, 15.0])
    rng = np.random.default_rng(2)
    for _ in range(30):
        ratios = est.update(z, np.zeros(2))
        z = exact_step(z, rng.normal(0, [0.2, 0.005]), G, 0.05)
    assert ratios == pytest.approx([1.0, 1.0], abs=0.05)
