"""The constant-velocity Kalman filter per target (:mod:`muacp.uncertainty.tracking`)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("filterpy")  # the extra muacp[tracking]; the test extra installs it

from muacp.sensing import Detection  # noqa: E402
from muacp.uncertainty.settings import TrackingSettings  # noqa: E402
from muacp.uncertainty.tracking import (  # noqa: E402
    Tracker,
    measurement,
    predict,
    process_noise,
    start,
    transition,
    update,
)

DT = 0.05
SETTINGS = TrackingSettings()
TABLE1 = np.array([1.0, 1.0, 0.5, 1.0])
"""Half ranges of the Table I deviations [m, m, rad, m/s]."""


def _truth(k: int) -> np.ndarray:
    return np.array([10.0 + 15.0 * DT * k, 3.7, 0.0, 15.0])


def _box(state: np.ndarray, rho: float = 0.7) -> Detection:
    return Detection("a", state, 4.5, 1.8, rho, "e")


def test_model_matrices_by_hand():
    f = transition(DT)
    assert f @ np.array([1.0, 2.0, 3.0, 4.0]) == pytest.approx([1.15, 2.2, 3.0, 4.0])
    q = process_noise(DT, 2.0)
    block = 4.0 * np.array([[DT**4 / 4, DT**3 / 2], [DT**3 / 2, DT**2]])
    assert q[np.ix_([0, 2], [0, 2])] == pytest.approx(block)
    assert q[np.ix_([1, 3], [1, 3])] == pytest.approx(block)
    assert q[0, 1] == q[0, 3] == q[2, 3] == 0.0


def test_measurement_noise_grows_with_one_minus_rho():
    z, r = measurement(_box(np.array([1.0, 2.0, 0.0, 10.0]), 0.7), SETTINGS)
    assert z == pytest.approx([1.0, 2.0, 10.0, 0.0])
    sp, sphi, sv = SETTINGS.stds(0.7)
    assert sp == pytest.approx(SETTINGS.position_std * (1.0 + SETTINGS.floor))
    assert r[0, 0] == r[1, 1] == pytest.approx(sp**2)
    assert r[2, 2] == pytest.approx(sv**2) and r[3, 3] == pytest.approx((10.0 * sphi) ** 2)
    stds = [SETTINGS.stds(rho)[0] for rho in (0.0, 0.4, 0.7, 0.9, 1.0)]
    assert np.all(np.diff(stds) < 0)
    assert stds[-1] == pytest.approx(SETTINGS.floor * SETTINGS.position_std)


def test_covariance_shrinks_with_consistent_measurements_and_grows_when_lost():
    tracker = Tracker(SETTINGS, DT)
    rng = np.random.default_rng(0)
    variance = []
    for k in range(40):
        boxes = {"a": _box(_truth(k) + rng.uniform(-TABLE1, TABLE1))} if k < 25 else {}
        track = tracker.step(k, boxes)["a"]
        variance.append(np.trace(track.position_cov))
    seen, lost = np.array(variance[:25]), np.array(variance[24:])
    first_r = measurement(_box(_truth(0)), SETTINGS)[1]
    assert seen[0] == pytest.approx(np.trace(first_r[:2, :2]))  # started from the box
    assert np.all(np.diff(seen) < 0)  # every update shrinks it
    assert seen[-1] < 0.15 * seen[0]
    assert np.all(np.diff(lost) > 0)  # every prediction without a box grows it
    assert track.missed == 15
    for k in range(40, 40 + SETTINGS.max_coast - 15):
        assert "a" in tracker.step(k, {})
    assert "a" not in tracker.step(40 + SETTINGS.max_coast - 15, {})  # coasted too long


def test_filter_is_consistent_with_table1_noise():
    """Over 200 seeded runs the filter's own standard deviations match the spread of its
    errors (within 25 %), and it is about 3x more accurate than one box."""
    errors, stds = [], []
    for seed in range(200):
        tracker, rng = Tracker(SETTINGS, DT), np.random.default_rng(seed)
        for k in range(30):
            track = tracker.step(k, {"a": _box(_truth(k) + rng.uniform(-TABLE1, TABLE1))})["a"]
        errors.append(track.x - np.array([*_truth(29)[:2], 15.0, 0.0]))
        stds.append(np.sqrt(np.diag(track.cov)))
    spread, claimed = np.std(errors, axis=0), np.mean(stds, axis=0)
    assert spread == pytest.approx(claimed, rel=0.25)
    assert spread[:2].max() < 0.6 * (1.0 / np.sqrt(3.0))


def test_predict_and_update_are_pure():
    track = start(_box(_truth(0)), SETTINGS)
    x, cov = track.x.copy(), track.cov.copy()
    ahead = predict(track, transition(DT), process_noise(DT, 2.0))
    after = update(ahead, _box(_truth(1) + 0.3), SETTINGS)
    assert np.array_equal(track.x, x) and np.array_equal(track.cov, cov)
    assert ahead.missed == 1 and after.missed == 0
    assert np.trace(after.cov) < np.trace(ahead.cov)


def test_filtered_box_takes_the_heading_of_its_velocity():
    tracker, rng = Tracker(SETTINGS, DT), np.random.default_rng(1)
    for k in range(40):  # driving at 0.5 rad, boxes with headings off by up to 0.5 rad
        state = np.array([k * 0.75 * np.cos(0.5), k * 0.75 * np.sin(0.5), 0.5, 15.0])
        state[2] += rng.uniform(-0.5, 0.5)
        track = tracker.step(k, {"a": _box(state, 0.7)})["a"]
    det = track.detection()
    assert det.state[2] == pytest.approx(0.5, abs=0.1)
    assert det.state[3] == pytest.approx(15.0, rel=0.1)
    assert det.length == 4.5 and det.id == "a"
    slow = Tracker(SETTINGS, DT)
    first = slow.step(0, {"a": _box(np.array([0.0, 0.0, 0.2, 0.0]), 0.99)})["a"]
    assert first.detection().state[2] == pytest.approx(0.2)  # at rest: the box's heading
