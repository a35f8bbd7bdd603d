"""Perception models: noisy boxes and the ray-cast lidar."""

from __future__ import annotations

import numpy as np
import pytest

from muacp.models.footprint import polygon
from muacp.models.vehicle import VehicleGeometry
from muacp.uncertainty.perception import LidarPerception, NoisePerception, fit_box, ray_cast
from muacp.uncertainty.settings import PerceptionSettings

G = VehicleGeometry()
GEOM = {"e": G, "a": G, "b": G}


def test_noise_within_ranges_and_seeded():
    settings = PerceptionSettings(model="noise", dx=1.0, dy=0.5, dphi=0.2, dv=1.0, confidence=0.7)
    truth = {"e": np.zeros(4), "a": np.array([10.0, 3.7, 0.0, 15.0])}
    p = NoisePerception(settings)
    dets = [p.detect("e", truth, GEOM, np.random.default_rng(s))[0] for s in range(200)]
    dev = np.array([d.state - truth["a"] for d in dets])
    assert np.all(np.abs(dev) <= [1.0, 0.5, 0.2, 1.0])
    assert np.all(np.abs(dev).max(axis=0) > [0.9, 0.45, 0.18, 0.9])  # ranges really used
    assert all(d.confidence == 0.7 and d.source == "e" for d in dets)
    again = p.detect("e", truth, GEOM, np.random.default_rng(3))[0]
    assert again.state == pytest.approx(dets[3].state)


def test_ray_cast_by_hand():
    seg = np.array([[[5.0, -1.0], [5.0, 1.0]]])
    ranges, index = ray_cast(np.zeros(2), np.array([0.0, np.pi / 4, np.pi]), seg, 50.0)
    assert ranges[0] == pytest.approx(5.0) and index[0] == 0
    assert np.isinf(ranges[1]) and np.isinf(ranges[2]) and index[2] == -1


def test_fully_visible_box_is_fitted_near_the_truth():
    p = LidarPerception(PerceptionSettings(model="lidar", range_noise=0.02), 0.05, {"e": 0.0})
    for pose in ((10.0, 3.7, 0.0), (-12.0, -3.7, 0.0), (14.0, 3.0, -0.25)):
        truth = {"e": np.array([0.0, 0.0, 0.0, 15.0]), "a": np.array([*pose, 15.0])}
        (det,) = p.detect("e", truth, {"e": G, "a": G}, np.random.default_rng(0))
        assert det.state[:2] == pytest.approx(pose[:2], abs=0.15)
        assert abs((det.state[2] - pose[2] + np.pi) % (2 * np.pi) - np.pi) < 0.05
        assert det.confidence > 0.9


def test_vehicle_in_between_occludes():
    p = LidarPerception(PerceptionSettings(model="lidar"), 0.05, {"e": 0.0})
    truth = {
        "e": np.array([0.0, 0.0, 0.0, 15.0]),
        "a": np.array([8.0, 0.0, 0.0, 15.0]),
        "b": np.array([20.0, 0.0, 0.0, 15.0]),
    }
    dets = {d.id: d for d in p.detect("e", truth, GEOM, np.random.default_rng(0))}
    assert "a" in dets and "b" not in dets  # b is right behind a, in its shadow
    truth["b"] = np.array([20.0, 2.5, 0.0, 15.0])  # peeking out over a: seen, partly
    dets = {d.id: d for d in p.detect("e", truth, GEOM, np.random.default_rng(0))}
    assert "b" in dets and dets["b"].confidence < dets["a"].confidence


def test_partial_view_deviates_from_truth():
    """Only the front part of a side seen: the fitted box is shifted, no ground truth leaks."""
    points = np.column_stack([np.linspace(11.0, 12.2, 8), np.full(8, 2.8)])  # near side
    centre, heading, length, width, both = fit_box(points, np.zeros(2), 0.0)
    truth = polygon(10.0, 3.7, 0.0, 4.5, 1.8)
    fitted = polygon(centre[0], centre[1], heading, length, width)
    assert not both
    assert fitted.symmetric_difference(truth).area > 1.0


def _deviations(tau, steps, seed=0, dt=0.05):
    settings = PerceptionSettings(
        model="noise", dx=1.0, dy=0.5, dphi=0.2, dv=1.0, correlation_time=tau
    )
    p = NoisePerception(settings, dt)
    rng = np.random.default_rng(seed)
    truth = {"e": np.zeros(4), "a": np.array([10.0, 3.7, 0.0, 15.0])}
    return p, np.array(
        [p.detect("e", truth, GEOM, rng)[0].state - truth["a"] for _ in range(steps)]
    )


def test_correlated_noise_keeps_the_uniform_ranges_and_persists():
    from scipy import stats

    tau, dt = 0.5, 0.05
    _, dev = _deviations(tau, 20000)
    half = np.array([1.0, 0.5, 0.2, 1.0])
    assert np.all(np.abs(dev) <= half)
    apart = dev[::50]  # 2.5 s apart: nearly independent draws, so the KS test is valid
    for i in range(4):  # the marginal is still U[-h, h] (Kolmogorov-Smirnov)
        assert stats.kstest(apart[:, i], stats.uniform(-half[i], 2 * half[i]).cdf).pvalue > 1e-3
    # lag-one correlation of a Gaussian copula with latent correlation a: (6/pi) asin(a/2)
    a = np.exp(-dt / tau)
    lag = np.corrcoef(dev[:-1, 0], dev[1:, 0])[0, 1]
    assert lag == pytest.approx(6 / np.pi * np.arcsin(a / 2), abs=0.03)
    _, fresh = _deviations(0.0, 6000)
    assert abs(np.corrcoef(fresh[:-1, 0], fresh[1:, 0])[0, 1]) < 0.05


def test_long_correlation_holds_one_deviation_per_run_and_reset_forgets_it():
    p, dev = _deviations(1.0e6, 100)
    assert np.abs(np.diff(dev, axis=0)).max() < 0.01  # one deviation for the whole run
    truth = {"e": np.zeros(4), "a": np.array([10.0, 3.7, 0.0, 15.0])}
    p.reset()
    other = p.detect("e", truth, GEOM, np.random.default_rng(1))[0].state - truth["a"]
    assert np.abs(other - dev[-1]).max() > 0.05  # a new run draws a new deviation
    _, again = _deviations(1.0e6, 100)
    np.testing.assert_array_equal(dev, again)  # same seed, same deviations
