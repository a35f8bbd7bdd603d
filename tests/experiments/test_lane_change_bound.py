"""The shortest lane change the limits allow (docs/results/table1.md: the paper's 1.25 s)."""

from __future__ import annotations

import pytest

from muacp.experiments.measures.lane_change_bound import min_lane_change_time
from muacp.models.limits import Limits


def test_a_rest_to_rest_lane_change_at_15_m_s_takes_at_least_1_9_s():
    t = min_lane_change_time(15.0, 3.7)
    assert t == pytest.approx(1.90, abs=0.02)
    assert t > 1.25  # Table I's navigation time is not a rest-to-rest lane change


@pytest.mark.slow
def test_the_bound_scales_as_a_jerk_limited_move():
    """Steering-rate limited, the lateral jerk is ~ v^2 ddelta_max / L, and a rest-to-rest
    move over w takes ~ (w / J)^(1/3): doubling the rate shortens it by 2^(-1/3), a lane
    twice as wide takes 2^(1/3) as long."""
    base = min_lane_change_time(15.0, 3.7, intervals=120)
    faster = min_lane_change_time(15.0, 3.7, limits=Limits(ddelta_max=0.4), intervals=120)
    assert faster / base == pytest.approx(2 ** (-1 / 3), rel=0.05)
    wide = min_lane_change_time(15.0, 2 * 3.7, intervals=120)
    assert wide / base == pytest.approx(2 ** (1 / 3), rel=0.08)
