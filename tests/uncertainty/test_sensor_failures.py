"""Sensor failures: a hidden or out-of-range car is never reported, misses follow p_d,
ghost boxes and size errors; the idealised models are unchanged without failures."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from tests.helpers import make_scenario

from muacp.models.road import Road
from muacp.models.vehicle import VehicleGeometry
from muacp.sensing import PerfectPerception
from muacp.simulation.setup import make_perception
from muacp.uncertainty.perception import LidarPerception, NoisePerception
from muacp.uncertainty.sensor_failures import FailingPerception, detection_probability
from muacp.uncertainty.settings import PerceptionSettings, SensorFailures

CAR = VehicleGeometry()
TRUCK = VehicleGeometry(length=12.0, width=2.5, lf=3.5, lr=3.5)
ROAD = Road(lanes=3, lane_width=3.7)


def _sensor(**failures):
    return FailingPerception(PerfectPerception(), SensorFailures(**failures), 60.0, ROAD)


def test_detection_probability_by_hand():
    # r = 30 of 60: 0.99 * (1 - 0.25) * (1 - 0.25) = 0.556875
    assert detection_probability(30.0, 0.25, 60.0, 0.99) == pytest.approx(0.556875)
    assert detection_probability(61.0, 0.0, 60.0, 0.99) == 0.0
    assert detection_probability(1.0, 1.0, 60.0, 0.99) == 0.0


def test_a_fully_hidden_car_is_never_detected():
    # ego, then a truck 10 m ahead in the same lane, then a car right behind the truck
    truth = {
        "ego": np.array([0.0, 1.85, 0.0, 20.0]),
        "truck": np.array([12.0, 1.85, 0.0, 20.0]),
        "car": np.array([24.0, 1.85, 0.0, 20.0]),
    }
    geometry = {"ego": CAR, "truck": TRUCK, "car": CAR}
    sensor = _sensor(detection="range_occlusion", detect_max=1.0)
    rng = np.random.default_rng(0)
    seen = [{d.id for d in sensor.detect("ego", truth, geometry, rng)} for _ in range(200)]
    assert all("car" not in s for s in seen)
    assert 170 < sum("truck" in s for s in seen) < 200  # 12 m of 60, fully visible: p_d 0.96
    # the idealised model reports the hidden car
    assert "car" in {d.id for d in PerfectPerception().detect("ego", truth, geometry, rng)}


def test_misses_follow_the_detection_probability_and_range():
    truth = {"ego": np.array([0.0, 1.85, 0.0, 20.0]), "far": np.array([30.0, 5.55, 0.0, 20.0])}
    truth["gone"] = np.array([70.0, 5.55, 0.0, 20.0])
    geometry = {k: CAR for k in truth}
    sensor = _sensor(detection="range_occlusion")
    rng = np.random.default_rng(1)
    n = 4000
    runs = [{d.id for d in sensor.detect("ego", truth, geometry, rng)} for _ in range(n)]
    r = float(np.hypot(30.0, 3.7))
    p = 0.99 * (1 - (r / 60.0) ** 2)
    rate = sum("far" in s for s in runs) / n
    assert abs(rate - p) < 4 * np.sqrt(p * (1 - p) / n)
    assert not any("gone" in s for s in runs)  # 70 m is beyond the 60 m range


def test_false_positives_and_size_errors():
    truth = {"ego": np.array([0.0, 5.55, 0.0, 20.0]), "car": np.array([20.0, 5.55, 0.0, 15.0])}
    geometry = {k: CAR for k in truth}
    sensor = _sensor(false_positives=2.0, size_error=0.2)
    rng = np.random.default_rng(2)
    ghosts, ids = [], set()
    for _ in range(500):
        dets = sensor.detect("ego", truth, geometry, rng)
        car = [d for d in dets if d.id == "car"]
        assert len(car) == 1
        assert 0.8 * 4.5 <= car[0].length <= 1.2 * 4.5 and 0.8 * 1.8 <= car[0].width <= 1.2 * 1.8
        fakes = [d for d in dets if d.id.startswith("ghost")]
        ghosts.append(len(fakes))
        for d in fakes:
            assert d.id not in ids  # never reused
            ids.add(d.id)
            assert 0.0 <= d.state[1] <= ROAD.width and 0.1 <= d.confidence <= 0.5
            assert 5.0 - 1e-9 <= np.hypot(d.state[0], d.state[1] - 5.55) <= 60.0 + 1e-9 or (
                d.state[1] in (0.0, ROAD.width)
            )
    assert np.mean(ghosts) == pytest.approx(2.0, abs=0.2)


def test_make_perception_wraps_only_when_failures_are_on():
    sc = make_scenario()
    assert isinstance(make_perception(sc), PerfectPerception)
    noisy = replace(sc, perception=PerceptionSettings(model="noise"))
    assert isinstance(make_perception(noisy), NoisePerception)
    failing = replace(
        sc, perception=PerceptionSettings(model="lidar", failures=SensorFailures(size_error=0.1))
    )
    wrapped = make_perception(failing)
    assert isinstance(wrapped, FailingPerception) and isinstance(wrapped.inner, LidarPerception)


def test_bad_failure_fields_are_named():
    with pytest.raises(ValueError, match="detection: must be one of always, range_occlusion"):
        SensorFailures(detection="sometimes")
    with pytest.raises(ValueError, match="false_positives"):
        SensorFailures(false_positives=-1.0)


def _crowd(rng: np.random.Generator, n: int) -> tuple[dict, dict]:
    """``n`` vehicles over 300 m of a three-lane road, some overlapping, a few trucks and
    one 30 m x 30 m body (the largest allowed), the observer ``v0`` among them."""
    truth, geometry = {}, {}
    for k in range(n):
        truth[f"v{k}"] = np.array(
            [rng.uniform(-150.0, 150.0), rng.uniform(0.0, 11.1), rng.normal(0.0, 0.2), 15.0]
        )
        geometry[f"v{k}"] = TRUCK if rng.random() < 0.15 else CAR
    geometry[f"v{n - 1}"] = VehicleGeometry(length=30.0, width=30.0, lf=10.0, lr=10.0)
    return truth, geometry


def test_hidden_in_range_is_the_all_pairs_occlusion_of_every_target_in_range():
    """Leaving out the vehicles too far to hide a target in range changes no number of a
    target in range, bit for bit (and the others' coupled confidence is 0 anyway)."""
    from muacp.models.footprint import corners_of
    from muacp.uncertainty.perception import hidden_fractions, hidden_in_range

    rng = np.random.default_rng(4)
    checked = hidden = 0
    for _ in range(30):
        truth, geometry = _crowd(rng, int(rng.integers(3, 60)))
        others = [v for v in truth if v != "v0"]
        boxes = corners_of(
            np.array([truth[v][:3] for v in others]),
            np.array([geometry[v].length for v in others]),
            np.array([geometry[v].width for v in others]),
        )
        full = dict(zip(others, hidden_fractions(truth["v0"][:2], boxes).tolist(), strict=True))
        fast = hidden_in_range("v0", truth, geometry, 60.0)
        assert fast.keys() == full.keys()
        for v in others:
            if np.hypot(*(truth[v][:2] - truth["v0"][:2])) < 60.0:
                assert fast[v] == full[v]
                checked += 1
                hidden += full[v] > 0
            else:
                assert fast[v] == 0.0 or np.hypot(*(truth[v][:2] - truth["v0"][:2])) < 61.0
    assert checked > 150 and hidden > 25


def test_failing_coupled_perception_computes_the_occlusion_once_with_the_same_boxes(monkeypatch):
    """Around the coupled model the wrapper hands it the occlusion it needs itself: the same
    detections as the model and the wrapper each computing it, one computation a call."""
    from muacp.uncertainty import perception, sensor_failures

    settings = PerceptionSettings(model="noise", confidence_model="coupled", correlation_time=1.0)
    failures = SensorFailures(detection="range_occlusion", size_error=0.1, anonymous=True)
    rng = np.random.default_rng(8)
    scenes = [_crowd(rng, 40) for _ in range(10)]

    def run():
        sensor = FailingPerception(NoisePerception(settings), failures, settings.range, ROAD)
        draws = np.random.default_rng(3)
        return [sensor.detect("v0", t, g, draws) for t, g in scenes for _ in range(2)]

    calls = []
    counted = perception.hidden_in_range

    def counting(*args):
        calls.append(args[0])
        return counted(*args)

    monkeypatch.setattr(perception, "hidden_in_range", counting)
    monkeypatch.setattr(sensor_failures, "hidden_in_range", counting)
    shared = run()
    assert len(calls) == 20  # once a call
    monkeypatch.setattr(sensor_failures, "NoisePerception", type("Other", (), {}))
    separate = run()  # the model computes its own, the wrapper its own
    assert len(calls) == 60
    for a, b in zip(shared, separate, strict=True):
        assert [(d.id, d.length, d.width, d.confidence) for d in a] == [
            (d.id, d.length, d.width, d.confidence) for d in b
        ]
        assert all(np.array_equal(d.state, e.state) for d, e in zip(a, b, strict=True))
