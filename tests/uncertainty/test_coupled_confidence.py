"""The noise model with ``confidence_model: coupled``: rho from range and occlusion, and an
error that scales with ``1 - rho``."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from muacp.models.footprint import corners
from muacp.models.vehicle import VehicleGeometry
from muacp.uncertainty.occlusion import _inside
from muacp.uncertainty.perception import (
    NoisePerception,
    coupled_confidence,
    hidden_fraction,
    hidden_fraction_shapely,
    hidden_fractions,
    ray_cast,
)
from muacp.uncertainty.settings import PerceptionSettings

G = VehicleGeometry()
COUPLED = PerceptionSettings(model="noise", confidence_model="coupled", range=60.0)


def _box(x: float, y: float, phi: float = 0.0) -> np.ndarray:
    return corners(x, y, phi, G.length, G.width)


def _hidden_by_rays(origin: np.ndarray, target: np.ndarray, blockers: list[np.ndarray]) -> float:
    """Independent reference: the share of 20000 rays across the target's bearings whose
    first hit (the project's ray caster) is not the target."""
    centre = target.mean(axis=0) - origin
    base = np.arctan2(centre[1], centre[0])
    d = target - origin
    rel = (np.arctan2(d[:, 1], d[:, 0]) - base + np.pi) % (2 * np.pi) - np.pi
    angles = base + np.linspace(rel.min(), rel.max(), 20000)[1:-1]
    boxes = [target, *blockers]
    segments = np.array([(b[i], b[(i + 1) % 4]) for b in boxes for i in range(4)])
    _, index = ray_cast(origin, angles, segments, 1e4)
    return float(np.mean(index >= 4))


def test_hidden_fraction_matches_a_ray_cast_reference():
    rng = np.random.default_rng(7)
    origin = np.zeros(2)
    checked = 0
    for _ in range(40):
        target = _box(*rng.uniform([8, -8, -0.3], [40, 8, 0.3]))
        blockers = [_box(*rng.uniform([3, -8, -0.3], [40, 8, 0.3])) for _ in range(3)]
        hidden = hidden_fraction(origin, target, blockers)
        assert hidden == pytest.approx(_hidden_by_rays(origin, target, blockers), abs=2e-3)
        checked += 0.0 < hidden < 1.0
    assert checked >= 3  # partial occlusions were among the cases, not only 0 and 1


def test_bearing_computation_matches_polygon_clipping():
    """The bearing-interval computation equals the Shapely one (target less the union of the
    blockers' shadow polygons) on 3000 random scenes of mixed sizes and headings, overlapping
    boxes (the clipping fallback) and observers inside a box included; every box of a scene
    is the target once, the others its blockers."""
    rng = np.random.default_rng(11)
    kinds = {"partial": 0, "fallback": 0}
    for _ in range(3000):
        n = int(rng.integers(1, 7))
        states = rng.uniform([-30, -8, -np.pi], [40, 8, np.pi], (n, 3))
        sizes = rng.uniform([4.0, 1.8], [12.0, 2.6], (n, 2))
        boxes = np.array([corners(*z, *g) for z, g in zip(states, sizes, strict=True)])
        origin = rng.uniform(-5, 5, 2)
        fast = hidden_fractions(origin, boxes)
        for i in range(n):
            others = [boxes[j] for j in range(n) if j != i]
            expected = hidden_fraction_shapely(origin, boxes[i], others)
            assert fast[i] == pytest.approx(expected, abs=1e-12)
            assert hidden_fraction(origin, boxes[i], others) == fast[i]
            kinds["partial"] += 0.0 < expected < 1.0
            kinds["fallback"] += any(
                shapely.polygons(boxes[i]).intersects(shapely.polygons(b)) for b in others
            )
    assert kinds["partial"] >= 100 and kinds["fallback"] >= 100  # both paths exercised


def test_inside_agrees_with_shapely_contains():
    """The cheap point-in-box test the occlusion prefilter uses is Shapely's ``contains``
    (strict interior) on boxes of either orientation, a corner not inside."""
    rng = np.random.default_rng(3)
    for _ in range(300):
        box = _box(*rng.uniform([-3, -3, -np.pi], [3, 3, np.pi]))
        box = box if rng.random() < 0.5 else box[::-1]
        for point in (*rng.uniform(-5, 5, (4, 2)), box[2]):
            expected = shapely.polygons(box).contains(shapely.Point(point))
            assert _inside(np.asarray(point), box) == expected


def test_blockers_off_the_line_of_sight_change_nothing():
    """Boxes behind the observer, beside it or beyond the target are dropped by the bearing
    prefilter and leave the hidden fraction exactly as without them."""
    origin = np.zeros(2)
    target = _box(20.0, 2.0)
    front = _box(10.0, 0.0)
    others = [_box(-10.0, 0.0), _box(0.0, 6.0), _box(35.0, 0.0), _box(20.0, -7.4)]
    alone = hidden_fraction(origin, target, [front])
    assert 0.0 < alone < 1.0
    assert hidden_fraction(origin, target, [front, *others]) == alone
    assert hidden_fraction(origin, target, others) == 0.0


def test_occlusion_lowers_the_confidence():
    """A target right behind another box is fully hidden (rho 0); the same target in the open
    at the same distance has rho = 1 - r / range; peeking out, in between."""
    settings = COUPLED
    perception = NoisePerception(settings)
    ego = np.array([0.0, 0.0, 0.0, 15.0])
    geometry = {"e": G, "a": G, "b": G}

    def rho_of(target_y: float, blocker_y: float) -> float:
        truth = {
            "e": ego,
            "a": np.array([10.0, blocker_y, 0.0, 15.0]),
            "b": np.array([30.0, target_y, 0.0, 15.0]),
        }
        dets = perception.detect("e", truth, geometry, np.random.default_rng(0))
        return next(d.confidence for d in dets if d.id == "b")

    behind = rho_of(0.0, 0.0)
    in_open = rho_of(0.0, 7.4)  # the other box two lanes away: nothing in between
    peeking = rho_of(0.0, 1.2)
    assert behind == pytest.approx(0.0, abs=1e-9)
    assert in_open == pytest.approx(1.0 - 30.0 / settings.range)
    assert behind < peeking < in_open
    assert coupled_confidence(30.0, 0.5, 60.0) == pytest.approx(0.25)
    assert coupled_confidence(90.0, 0.0, 60.0) == 0.0  # out of range


def test_coupled_error_scales_with_one_minus_rho():
    """One target in the open at 6 distances: its mean |deviation| per component is
    ``(1 - rho) / (1 - confidence)`` times the uniform mean ``h / 2`` (4000 seeded draws
    each, 3 % tolerance), so the error grows with ``1 - rho``."""
    settings = COUPLED
    perception = NoisePerception(settings)
    half = np.array([settings.dx, settings.dy, settings.dphi, settings.dv])
    geometry = {"e": G, "t": G}
    rng = np.random.default_rng(3)
    scales = []
    for r in (5.0, 12.0, 20.0, 30.0, 42.0, 55.0):
        truth = {"e": np.array([0.0, 0.0, 0.0, 15.0]), "t": np.array([r, 3.7, 0.0, 15.0])}
        dets = [perception.detect("e", truth, geometry, rng)[0] for _ in range(4000)]
        rho = dets[0].confidence
        assert all(d.confidence == rho for d in dets)
        assert rho == pytest.approx(1.0 - np.hypot(r, 3.7) / settings.range)
        dev = np.array([d.state - truth["t"] for d in dets])
        scale = (1.0 - rho) / (1.0 - settings.confidence)
        assert np.abs(dev).mean(axis=0) == pytest.approx(scale * half / 2, rel=0.03)
        assert np.all(np.abs(dev) <= scale * half + 1e-12)
        scales.append(scale)
    assert np.all(np.diff(scales) > 0)  # farther: lower rho, larger errors


def test_constant_model_is_unchanged_by_the_option():
    """The default (``constant``) draws exactly what it drew before: the deviation, then the
    confidence, from the same stream."""
    truth = {"e": np.zeros(4), "a": np.array([10.0, 3.7, 0.0, 15.0])}
    geometry = {"e": G, "a": G}
    settings = PerceptionSettings(model="noise", confidence=0.4, confidence_high=0.9)
    (det,) = NoisePerception(settings).detect("e", truth, geometry, np.random.default_rng(5))
    rng = np.random.default_rng(5)
    dev = rng.uniform(-np.array([1.0, 1.0, 0.5, 1.0]), [1.0, 1.0, 0.5, 1.0])
    assert det.state == pytest.approx(truth["a"] + dev)
    assert det.confidence == pytest.approx(rng.uniform(0.4, 0.9))


def test_coupled_settings_are_validated():
    with pytest.raises(ValueError, match="^confidence_model:"):
        PerceptionSettings(model="noise", confidence_model="linked")
    with pytest.raises(ValueError, match="^confidence:"):
        PerceptionSettings(model="noise", confidence_model="coupled", confidence=1.0)
    with pytest.raises(ValueError, match="^confidence_high:"):
        PerceptionSettings(model="noise", confidence_model="coupled", confidence_high=0.9)
