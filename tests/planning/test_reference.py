"""Lane-change and formation references."""

from __future__ import annotations

import numpy as np
import pytest

from muacp.models.limits import Limits
from muacp.models.vehicle import VehicleGeometry
from muacp.planning.reference import (
    ReferenceSettings,
    following_time_constant,
    in_lane_ahead,
    lane_change_duration,
    nearer_slot,
    quintic,
    reference,
)

G, L = VehicleGeometry(), Limits()


def _settings(factor=1.6, heading=0.25, accel=3.0, tau=2.0):
    return ReferenceSettings(0.05, G, L, factor, tau, heading, accel)


def test_quintic_meets_boundary_conditions():
    t = np.array([0.0, 3.0, 4.0])
    pos, vel, acc = quintic(5.55, 0.5, -0.2, 1.85, 3.0, t)
    assert pos == pytest.approx([5.55, 1.85, 1.85])
    assert vel == pytest.approx([0.5, 0.0, 0.0], abs=1e-9)
    assert acc[0] == pytest.approx(-0.2) and acc[1:] == pytest.approx([0, 0], abs=1e-9)


def test_duration_respects_lateral_limits():
    T = lane_change_duration((9.25, 0.0, 0.0), 1.85, 15.0, _settings())
    t = np.linspace(0, T, 400)
    pos, vel, acc = quintic(9.25, 0.0, 0.0, 1.85, T, t)
    assert np.abs(vel).max() <= 15.0 * np.tan(0.25) + 1e-6
    assert np.abs(acc).max() <= 3.0 + 1e-6
    shorter = lane_change_duration((5.55, 0.0, 0.0), 1.85, 15.0, _settings())
    assert shorter < T


def test_reference_is_consistent_and_ends_in_target_lane():
    z0 = np.array([0.0, 5.55, 0.0, 15.0])
    slot_x = 5.0 + 15.0 * 0.05 * np.arange(101)
    zref, nxt = reference(z0, (5.55, 0.0, 0.0), 1.85, slot_x, np.full(101, 15.0), _settings())
    assert zref.shape == (101, 4)
    assert zref[0, :2] == pytest.approx(z0[:2])
    assert zref[-1, 1] == pytest.approx(1.85)
    assert np.all(np.abs(zref[:, 2]) <= L.phi_max)
    # x integrates v; the slot error (5 m ahead) makes the reference faster than the slot
    assert np.diff(zref[:, 0]) == pytest.approx(zref[:-1, 3] * 0.05)
    assert zref[0, 3] > 15.0
    assert nxt == pytest.approx((zref[1, 1], nxt[1], nxt[2]))


def _peaks(y0, vy0, ay0, duration):
    """Peak lateral speed, acceleration and jerk of the quintic, densely sampled."""
    t = np.linspace(0.0, duration, 2001)[:-1]
    _, vel, acc = quintic(y0, vy0, ay0, 1.85, duration, t)
    return np.abs(vel).max(), np.abs(acc).max(), np.abs(np.gradient(acc, t)).max()


def test_duration_is_the_shortest_within_the_limits_by_dense_sampling():
    """The polynomial shortcut agrees with sampling the quintic itself: the chosen
    duration keeps the lateral speed, acceleration and jerk within their limits, and the
    candidate just below it does not."""
    from muacp.planning.reference import CANDIDATE_DURATIONS

    factor, heading, accel = 1.6, 0.25, 3.0
    for y0, vy0, ay0, v in ((9.25, 0.0, 0.0, 15.0), (5.0, -0.6, 0.3, 12.0), (2.2, 0.2, -0.4, 20.0)):
        T = lane_change_duration((y0, vy0, ay0), 1.85, v, _settings(factor, heading, accel))

        limits = (
            max(v * np.tan(heading), abs(vy0)),
            max(min(v**2 * L.delta_max / G.wheelbase / factor, accel), abs(ay0)),
            v**2 * L.ddelta_max / G.wheelbase / factor,
        )
        # dense samples may find a peak between the 25 the search uses: 2 % allowed
        assert all(p <= 1.02 * lim for p, lim in zip(_peaks(y0, vy0, ay0, T), limits, strict=True))
        below = CANDIDATE_DURATIONS[np.searchsorted(CANDIDATE_DURATIONS, T) - 1]
        if below >= 1.0 - 1e-9:
            peaks = _peaks(y0, vy0, ay0, below)
            assert max(p / lim for p, lim in zip(peaks, limits, strict=True)) > 0.99
    # already there: the shortest allowed duration (MIN_LANE_CHANGE_TIME, on the 0.1 s grid)
    at_rest = lane_change_duration((1.85, 0.0, 0.0), 1.85, 15.0, _settings(factor, heading, accel))
    assert 1.0 - 1e-9 <= at_rest <= 1.1 + 1e-9


def test_nearer_slot_takes_the_slot_behind_the_predecessor_where_it_is_nearer():
    """Step by step: x from whichever slot is behind, v from the same one."""
    slot = (np.array([10.0, 11.0, 12.0]), np.array([20.0, 20.0, 20.0]))
    behind = (np.array([12.0, 11.0, 10.0]), np.array([15.0, 15.0, 15.0]))
    x, v = nearer_slot(slot, behind)
    assert x.tolist() == [10.0, 11.0, 10.0] and v.tolist() == [20.0, 20.0, 15.0]


def test_in_lane_ahead_needs_a_lateral_overlap_and_a_lead():
    ego = np.array([0.0, 1.85, 0.0, 15.0])
    assert in_lane_ahead(ego, 1.8, np.array([15.0, 2.5, 0.0, 15.0]), 1.8)  # 0.65 m < 1.8 m
    assert not in_lane_ahead(ego, 1.8, np.array([15.0, 3.7, 0.0, 15.0]), 1.8)  # 1.85 m apart
    assert not in_lane_ahead(ego, 1.8, np.array([-15.0, 1.85, 0.0, 15.0]), 1.8)  # behind


def _closing_rows_hold(tau, v0, e, brake, horizon, dt=0.05):
    """Roll the slot-error law ``v_ref = v_j + (e / tau) exp(-t / tau)`` (ego at ``v0 = v_j +
    e / tau`` now, the vehicle ahead at ``v_j``) and check the rows that the closing term adds
    at every step: what the gap has shrunk by leaves the braking distance
    ``(v0^2 - v_j^2) / (2 b)`` of the ``e`` the ego is behind its slot."""
    dv = e / tau
    vj = v0 - dv
    t = np.arange(1, round(horizon / dt) + 1) * dt
    shrunk = np.cumsum(dv * np.exp(-(t - dt) / tau) * dt)
    return bool(np.all(e - shrunk >= (v0**2 - vj**2) / (2 * brake) - 1e-9))


@pytest.mark.parametrize("v0", [5.0, 15.0, 17.0, 30.0])
@pytest.mark.parametrize("e", [0.5, 3.0, 10.0, 40.0])
@pytest.mark.parametrize("brake,horizon", [(4.0, 1.0), (4.0, 1.5), (8.0, 3.0)])
def test_the_following_time_constant_keeps_the_closing_rows_feasible(v0, e, brake, horizon):
    """The claim of :func:`following_time_constant`, rolled out step by step: closing any
    slot error with its time constant never asks for more than the braking-distance rows
    allow, where the free slot error's 1 s does at highway speed."""
    tau = following_time_constant(1.0, v0, brake, horizon)
    assert tau == pytest.approx(max(1.0, v0 / brake + horizon))
    if e / tau < v0:  # the vehicle ahead drives forwards
        assert _closing_rows_hold(tau, v0, e, brake, horizon)
    if v0 >= 15.0 and 3.0 <= e < v0:
        assert not _closing_rows_hold(1.0, v0, e, brake, horizon)
