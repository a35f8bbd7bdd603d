"""Success as a platoon means it: order and headway at the end, on hand-made states."""

from __future__ import annotations

import numpy as np
import pytest

from muacp.experiments.measures.formation_check import (
    FleetEnd,
    formation_faults,
    lane_faults,
    navigation_averages,
)

LENGTHS = np.array([4.5, 4.5, 4.5])


def _final(xs: list[float], v: float = 20.0) -> np.ndarray:
    return np.array([[x, 1.85, 0.0, v] for x in xs])


def test_a_spaced_formation_in_order_has_no_fault() -> None:
    # bumper gaps 11 m at 20 m/s: 0.55 s headway, above 0.5 s and the 2 m standstill gap
    final = _final([100.0, 84.5, 69.0])
    assert formation_faults(final, LENGTHS, [FleetEnd((0, 1, 2), 1)], 2.0, 0.5) == ()


def test_a_006_s_headway_is_not_a_formation() -> None:
    """The four-lane case that 'succeeded' at 1.2 m bumper gaps and 21 m/s."""
    final = _final([100.0, 94.3, 88.6], v=21.0)  # 1.2 m bumper gaps: 0.057 s
    assert formation_faults(final, LENGTHS, [FleetEnd((0, 1, 2), 1)], 2.0, 0.5) == ("headway",)


def test_the_headway_threshold_is_the_followers_time_gap() -> None:
    final = _final([100.0, 85.0, 70.0])  # 10.5 m at 20 m/s: 0.525 s
    fleet = [FleetEnd((0, 1, 2), 1)]
    assert formation_faults(final, LENGTHS, fleet, 2.0, 0.5) == ()
    assert formation_faults(final, LENGTHS, fleet, 2.0, 0.55) == ("headway",)
    slow = _final([100.0, 95.0, 90.0], v=0.5)  # 0.5 m/s but 0.5 m bumper gaps
    assert formation_faults(slow, LENGTHS, fleet, 2.0, 0.5) == ("headway",)


def test_fvs_out_of_slot_order_or_ahead_of_the_lv_fail_on_order() -> None:
    swapped = _final([100.0, 69.0, 84.5])  # fv2 ahead of fv1
    assert formation_faults(swapped, LENGTHS, [FleetEnd((0, 1, 2), 1)], 2.0, 0.5) == ("order",)
    ahead = _final([100.0, 106.0, 69.0])  # an FV 6 m ahead of the LV
    assert formation_faults(ahead, LENGTHS, [FleetEnd((0, 1, 2), 1)], 2.0, 0.5) == ("order",)


def test_an_oncoming_fleet_is_ordered_along_minus_x() -> None:
    final = _final([-100.0, -84.5, -69.0])
    assert formation_faults(final, LENGTHS, [FleetEnd((0, 1, 2), -1)], 2.0, 0.5) == ()
    assert formation_faults(final, LENGTHS, [FleetEnd((0, 1, 2), 1)], 2.0, 0.5) == ("order",)


def test_trucks_need_their_length_in_the_gap() -> None:
    lengths = np.array([4.5, 12.0, 4.5])
    final = _final([100.0, 84.5, 69.0])  # centre gaps of cars are too short for a truck
    assert formation_faults(final, lengths, [FleetEnd((0, 1, 2), 1)], 2.0, 0.5) == ("headway",)


def test_lane_faults() -> None:
    merged = np.array([[False, False], [True, False], [True, True]])
    assert lane_faults(merged) == ()
    never = np.array([[False, False], [True, False], [True, False]])
    assert lane_faults(never) == ("not_merged",)
    left_again = np.array([[False, False], [True, True], [True, False]])
    assert lane_faults(left_again) == ("timeout",)


def test_averages_over_the_navigation_window() -> None:
    """Vehicle 0 reaches its lane at step 2 (t = 0.1 s), vehicle 1 never: the averages cover
    one vehicle over steps 0..2."""
    speeds = np.array([[10.0, 30.0], [12.0, 30.0], [14.0, 30.0], [99.0, 30.0]])
    headings = np.array([[0.0, 0.5], [-0.1, 0.5], [-0.2, 0.5], [9.0, 0.5]])
    in_lane = np.array([[False, False], [False, False], [True, False], [True, False]])
    avg = navigation_averages(speeds, headings, in_lane, 0.05)
    assert avg.covered == 1
    assert avg.navigation_time == pytest.approx(0.1)
    assert avg.avg_velocity == pytest.approx(12.0)
    assert avg.avg_heading == pytest.approx(-0.1)
    none = navigation_averages(speeds, headings, np.zeros_like(in_lane), 0.05)
    assert none.covered == 0 and none.navigation_time is None
