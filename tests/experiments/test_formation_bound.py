"""The lower bound on the formation time: shortest motions at the limits, checked against
closed forms, the exact model's minimum-time lane change (IPOPT) and hand sums."""

from __future__ import annotations

import math

import numpy as np
import pytest
from tests.experiments.scripted import scripted, straight
from tests.helpers import make_scenario

from muacp.experiments.measures.formation_bound import (
    fall_back_time,
    formation_bound,
    lane_change_time,
    opening_time,
    rest_to_rest_time,
)
from muacp.experiments.measures.lane_change_bound import min_lane_change_time
from muacp.experiments.measures.metrics import episode_metrics
from muacp.models.limits import Limits
from muacp.models.vehicle import VehicleGeometry


def _profile_distance(distance: float, jerk: float, accel: float, speed: float) -> float:
    """Distance covered in the bound's time by the bang-bang jerk profile (jerk ``+J``
    up to the peak acceleration, held, ``-J`` down to the peak speed, cruise, mirrored),
    its peak speed found by bisection and its acceleration integrated step by step: an
    independent check that the time suffices and that the limits hold."""
    total = rest_to_rest_time(distance, jerk, accel, speed)
    lo, hi = 0.0, min(speed, 1e4)
    for _ in range(200):  # the peak speed whose speed-up and slow-down cover <= distance
        mid = 0.5 * (lo + hi)
        ramp = min(accel / jerk, math.sqrt(mid / jerk))
        half = 2 * ramp + mid / (jerk * ramp) - ramp
        lo, hi = (mid, hi) if mid * half <= distance else (lo, mid)
    peak = lo
    ramp = min(accel / jerk, math.sqrt(peak / jerk))
    hold = peak / (jerk * ramp) - ramp
    up = [(ramp, jerk), (hold, 0.0), (ramp, -jerk)]
    cruise = total - 2 * (2 * ramp + hold)
    phases = [*up, (cruise, 0.0), *[(d, -j) for d, j in up]]
    x = v = a = 0.0
    dt = total / 100_000
    for duration, j in phases:
        for _ in range(int(round(duration / dt))):
            a += j * dt
            assert abs(a) <= accel * 1.001
            v += a * dt
            assert v <= speed * 1.001
            x += v * dt
    return x


def test_rest_to_rest_under_jerk_alone_is_the_closed_form():
    """Bang-bang jerk in four equal quarters: ``d = J T^3 / 32``."""
    assert rest_to_rest_time(3.2, 17.45, 100.0) == pytest.approx((32 * 3.2 / 17.45) ** (1 / 3))


def test_rest_to_rest_with_the_acceleration_and_speed_limits():
    # acceleration-limited, by hand: v_p^2 / A + v_p A / J = d
    b = 4.0 / 6.0
    peak = 2.0 * (-b + math.sqrt(b * b + 100.0))
    assert rest_to_rest_time(100.0, 6.0, 4.0) == pytest.approx(2 * (b + peak / 4.0))
    # speed-limited: the two halves to 5 m/s (1.917 s each, 9.58 m) and the rest cruised
    half = b + 5.0 / 4.0
    assert rest_to_rest_time(100.0, 6.0, 4.0, 5.0) == pytest.approx(
        2 * half + (100.0 - 5.0 * half) / 5.0
    )
    assert rest_to_rest_time(0.0, 6.0, 4.0) == 0.0 and rest_to_rest_time(-1.0, 6.0, 4.0) == 0.0


@pytest.mark.parametrize(
    ("distance", "speed"), [(3.2, math.inf), (10.0, math.inf), (100.0, math.inf), (100.0, 5.0)]
)
def test_the_bound_time_suffices(distance, speed):
    """Integrating the time-optimal profile over the bound's time covers the distance."""
    assert _profile_distance(distance, 6.0, 4.0, speed) == pytest.approx(distance, rel=2e-3)


@pytest.mark.parametrize("speed", [8.0, 15.0, 25.0])
def test_the_lane_change_bound_is_the_exact_models_minimum(speed):
    """The small-angle bound against minimum-time optimal control of the exact bicycle
    (IPOPT): below it, within 1 %."""
    bound = lane_change_time(3.7, speed, VehicleGeometry(), Limits())
    exact = min_lane_change_time(speed, 3.7)
    assert bound <= exact + 1e-6 and bound == pytest.approx(exact, rel=0.01)


def test_no_lane_change_at_rest():
    assert lane_change_time(3.7, 0.0, VehicleGeometry(), Limits()) == math.inf
    assert lane_change_time(0.0, 0.0, VehicleGeometry(), Limits()) == 0.0


def _scenario(fv_x: float):
    return make_scenario(
        vehicles=[
            {"id": "lv", "role": "LV", "lane": 1, "x": 100.0, "v": 20.0},
            {"id": "f1", "role": "FV", "lane": 0, "x": fv_x, "v": 20.0},
        ]
    )


def test_an_fv_with_room_needs_only_its_lane_change():
    """f1 30 m behind the LV: the room it needs is 4.5 + 0.5 + 2 + 0.3 * 20 = 13 m."""
    sc = _scenario(70.0)
    start = straight((100.0, 70.0), 20.0, steps=0)[0]
    start[1, 1] = 1.85
    lateral = 3.7 - 0.5
    expected = lane_change_time(lateral, 20.0, VehicleGeometry(), Limits())
    assert formation_bound(sc, start) == pytest.approx(expected)


def test_an_fv_level_with_its_lv_first_falls_back():
    sc = _scenario(100.0)
    start = straight((100.0, 100.0), 20.0, steps=0)[0]
    start[1, 1] = 1.85
    room = opening_time(13.0, Limits(), 0.05, 20.0)
    lc = lane_change_time(3.2, 20.0, VehicleGeometry(), Limits())
    assert room == pytest.approx(fall_back_time(13.0, 6.0, 4.0, 20.0))
    assert room < rest_to_rest_time(13.0, 6.0, 4.0, 20.0)  # it need not end at rest
    assert formation_bound(sc, start) == pytest.approx(room + lc)


def test_everyone_in_lane_has_no_bound_and_the_row_carries_it():
    sc = _scenario(70.0)
    states = straight((100.0, 70.0), 20.0, steps=4)
    m = episode_metrics(scripted(sc, states, ("f1",)))
    assert m.formation_bound is None and m.row()["formation_bound"] is None
    states[:, 1, 1] = 1.85
    m = episode_metrics(scripted(sc, states, ("f1",)))
    assert m.formation_bound == pytest.approx(formation_bound(sc, states[0]))
    assert np.isfinite(m.row()["formation_bound"])


def test_a_summary_gives_the_median_formation_time_over_the_bound():
    from muacp.experiments.measures.tables import summarize

    base = {"scenario": "s", "success": True, "collision": False, "navigation_time": None}
    base.update(avg_velocity=None, avg_heading=None, backup_activations=0, solve_ms_median=1.0)
    rows = [
        {**base, "formation_time": 12.0, "formation_bound": 8.0},
        {**base, "formation_time": 9.0, "formation_bound": 6.0},
        {**base, "formation_time": 10.0, "formation_bound": 4.0},
        {**base, "formation_time": None, "formation_bound": 5.0},  # never formed
        {**base, "formation_time": 3.0, "formation_bound": None},  # started formed
    ]
    (row,) = summarize(rows, ("scenario",))
    assert row["formation_over_bound"] == pytest.approx(1.5)  # of 1.5, 1.5, 2.5
    (old,) = summarize(
        [{k: v for k, v in r.items() if k != "formation_bound"} for r in rows], ("scenario",)
    )
    assert old["formation_over_bound"] is None


def _braking(duration: float, jerk: float, accel: float, speed: float, start: float):
    """The relative distance the largest braking covers in ``duration`` and its relative
    speed then, integrated step by step (relative acceleration rising at ``jerk`` to
    ``accel``, relative speed at most ``speed``): an independent check of
    :func:`fall_back_time`."""
    x, w, a = 0.0, start, 0.0
    dt = duration / 200_000
    for _ in range(200_000):
        a = min(a + jerk * dt, accel)
        w_next = min(w + a * dt, max(speed, start))
        x += 0.5 * (w + w_next) * dt
        w = w_next
    return x, w


def _braking_distance(duration: float, jerk: float, accel: float, speed: float, start: float):
    return _braking(duration, jerk, accel, speed, start)[0]


def test_falling_back_under_jerk_alone_is_the_closed_form():
    """Within the jerk ramp (d <= A^3 / (6 J^2) = 0.30 m at 6 m/s^3 and 4 m/s^2): d = J t^3 / 6."""
    assert fall_back_time(0.2, 6.0, 4.0, 20.0) == pytest.approx((6 * 0.2 / 6.0) ** (1 / 3))
    assert (
        fall_back_time(0.0, 6.0, 4.0, 20.0) == 0.0 and fall_back_time(-3.0, 6.0, 4.0, 20.0) == 0.0
    )


@pytest.mark.parametrize(
    ("distance", "speed", "start"),
    [(13.0, 20.0, 0.0), (60.0, 20.0, 0.0), (60.0, 5.0, 0.0), (20.0, 20.0, 1.0), (20.0, 20.0, -2.0)],
)
def test_falling_back_takes_the_time_the_largest_braking_needs(distance, speed, start):
    """Integrated step by step, the largest braking covers the distance exactly in the
    bound's time (acceleration held, the speed cap, a start already falling back or still
    closing in)."""
    t = fall_back_time(distance, 6.0, 4.0, speed, start)
    assert _braking_distance(t, 6.0, 4.0, speed, start) == pytest.approx(distance, rel=1e-4)


def test_an_fv_already_falling_back_needs_less():
    sc = _scenario(100.0)
    start = straight((100.0, 100.0), 20.0, steps=0)[0]
    start[1, 1], start[1, 3] = 1.85, 19.0
    room = opening_time(13.0, Limits(), 0.05, 20.0, 1.0)
    lc = lane_change_time(3.2, 20.0, VehicleGeometry(), Limits())
    assert room == pytest.approx(fall_back_time(13.0, 6.0, 4.0, 20.0, 1.0))
    assert room < opening_time(13.0, Limits(), 0.05, 20.0)
    assert formation_bound(sc, start) == pytest.approx(room + lc)


def test_an_fv_closing_in_needs_its_prediction_to_keep_the_room():
    """15 m/s behind an LV at 7.5 m/s, 9.4 m more than its room: its constant-velocity
    prediction over the 1.5 s look-ahead closes 11.25 m, so it must brake first; the first
    time the room holds with the prediction's closing is when the largest braking gives
    ``x >= -9.4 + 1.5 max(-w, 0)`` (integrated), and not a step before."""
    t = fall_back_time(-9.4, 6.0, 4.0, 7.5, -7.5, 1.5)
    x, w = _braking(t, 6.0, 4.0, 7.5, -7.5)
    assert x + 9.4 - 1.5 * max(-w, 0.0) == pytest.approx(0.0, abs=1e-3)
    x, w = _braking(0.98 * t, 6.0, 4.0, 7.5, -7.5)
    assert x + 9.4 - 1.5 * max(-w, 0.0) < 0.0
    assert 2.0 < t < 3.0  # about 2.4 s
    assert fall_back_time(-12.0, 6.0, 4.0, 7.5, -7.5, 1.5) == 0.0  # 12 m to spare
    assert fall_back_time(-9.4, 6.0, 4.0, 7.5, -7.5) == 0.0  # no look-ahead: room now
