"""The Wilson interval from SciPy gives what the hand-written formula it replaced gave."""

from __future__ import annotations

import math

import pytest

from muacp.experiments.measures.tables import wilson_interval


def _by_hand(successes: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """The formula muacp used before SciPy's ``binomtest(...).proportion_ci``."""
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


@pytest.mark.parametrize("n", [1, 2, 3, 7, 10, 20, 50, 200, 1000])
@pytest.mark.parametrize("z", [1.959964, 1.0, 2.575829])
def test_wilson_interval_matches_the_old_values(n, z):
    for successes in sorted({0, 1, n // 3, n // 2, n - 1, n}):
        if 0 <= successes <= n:
            assert wilson_interval(successes, n, z) == pytest.approx(
                _by_hand(successes, n, z), abs=1e-9
            )


def test_wilson_interval_known_values_and_no_runs():
    # 8 of 10: the textbook 95% Wilson interval
    assert wilson_interval(8, 10) == pytest.approx((0.4902, 0.9433), abs=1e-4)
    low, high = wilson_interval(0, 0)
    assert math.isnan(low) and math.isnan(high)
