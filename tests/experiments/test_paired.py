"""The margins experiment's seed-by-seed comparison: Newcombe's paired interval, McNemar's
exact test and the navigation-time difference, against hand computation and simulation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.stats import binomtest, ttest_rel

from muacp.experiments.measures.tables import (
    margins_paired,
    margins_paired_markdown,
    paired_difference_interval,
)


def test_no_positives_give_the_wilson_bounds_by_hand():
    """0 of 10 in both: each Wilson interval is [0, z^2 / (n + z^2)] and phi = 0, so the
    difference's interval is +-z^2 / (n + z^2) = +-0.27753 (z = 1.96)."""
    z2 = 1.959964**2
    diff, low, high = paired_difference_interval(0, 0, 0, 10)
    assert diff == 0.0
    assert high == pytest.approx(z2 / (10 + z2), abs=1e-12)
    assert low == pytest.approx(-z2 / (10 + z2), abs=1e-12)


def test_swapping_the_arms_mirrors_the_interval():
    for table in ((36, 12, 2, 0), (5, 1, 1, 5), (95, 3, 2, 2), (1, 1, 7, 12), (0, 4, 0, 6)):
        a, b, c, d = table
        diff, low, high = paired_difference_interval(a, b, c, d)
        back = paired_difference_interval(a, c, b, d)
        assert back == pytest.approx((-diff, -high, -low), abs=1e-12)
        assert -1.0 <= low <= diff <= high <= 1.0
        assert diff == pytest.approx((b - c) / (a + b + c + d))
    assert all(math.isnan(v) for v in paired_difference_interval(0, 0, 0, 0))


def test_the_interval_covers_the_true_difference_about_95_percent_of_the_time():
    """Correlated paired outcomes (a shared latent draw), p_arm = 0.85, p_ref = 0.90,
    n = 102 (a margins setting's runs): 600 simulated experiments."""
    rng = np.random.default_rng(4)
    covered = 0
    for _ in range(600):
        shared = rng.random(102)
        own = rng.random(102)
        latent = np.where(rng.random(102) < 0.6, shared, own)
        arm, ref = latent < 0.85, shared < 0.90
        table = [int(np.sum(arm & ref)), int(np.sum(arm & ~ref))]
        table += [int(np.sum(~arm & ref)), int(np.sum(~arm & ~ref))]
        _, low, high = paired_difference_interval(*table)
        covered += low <= 0.85 - 0.90 <= high
    assert 0.92 <= covered / 600 <= 0.985


def _rows(arm: str, success: list[bool], nav: list[float | None], noise: str = "n") -> list:
    return [
        {
            "noise": noise,
            "arm": arm,
            "run": i,
            "seed": 100 + i,
            "success": s,
            "collision": False,
            "navigation_time": t,
        }
        for i, (s, t) in enumerate(zip(success, nav, strict=True))
    ]


def test_runs_are_paired_by_seed_and_compared_with_mcnemar_and_a_paired_t_interval():
    ref_ok = [True] * 8 + [False] * 2
    arm_ok = [True] * 5 + [False] * 3 + [True, False]  # 3 lost, 1 gained, against the ref
    ref_nav = [8.0, 8.5, 9.0, 9.5, 10.0, 8.2, 8.4, 8.6, None, 9.0]
    arm_nav = [8.4, 9.0, 9.1, 10.5, 10.1, 8.0, None, 9.6, 9.9, 9.2]
    rows = _rows("muacp d_max=2", ref_ok, ref_nav) + _rows("tcm d_min=1", arm_ok, arm_nav)
    rows.append({**rows[-1], "run": 10, "seed": 999})  # no partner: left out
    [row] = margins_paired(rows)
    assert (row["pairs"], row["arm_only"], row["reference_only"]) == (10, 1, 3)
    assert row["success_diff"] == pytest.approx(-0.2)
    assert row["mcnemar_p"] == pytest.approx(binomtest(1, 4).pvalue)  # 0.625
    both = [(a, r) for a, r in zip(arm_nav, ref_nav, strict=True) if a and r]
    test = ttest_rel([a for a, _ in both], [r for _, r in both])
    ci = test.confidence_interval()
    assert row["navigation_pairs"] == 8
    assert row["navigation_diff"] == pytest.approx(np.mean([a - r for a, r in both]))
    assert (row["navigation_low"], row["navigation_high"]) == pytest.approx((ci.low, ci.high))
    assert row["collision_diff"] == 0.0
    md = margins_paired_markdown([row])
    assert "| tcm d_min=1 | 10 | -0.200 [" in md and "| 1 / 3 | 0.625 |" in md


def test_csv_text_cells_count_as_their_values_and_settings_without_reference_give_nothing():
    rows = _rows("muacp d_max=2", [True, False], [8.0, ""])
    rows += _rows("sem", [True, True], [7.0, 7.5])
    text = [{k: str(v) for k, v in r.items()} for r in rows]
    assert margins_paired(text) == margins_paired(rows)
    assert margins_paired(text)[0]["arm_only"] == 1
    assert margins_paired(_rows("sem", [True], [7.0])) == []


def _journal_rows(path):
    """The episode rows of a margins experiment's journal (the last entry per index)."""
    import gzip
    import json

    by_index = {}
    with gzip.open(path, "rt") as fh:
        for line in fh:
            entry = json.loads(line)
            by_index[entry["index"]] = entry["row"]
    return [by_index[k] for k in sorted(by_index)]


@pytest.mark.parametrize("setting", ["sigma1_tau0", "sigma1_tau1"])
def test_the_navigation_interval_is_the_one_the_measured_tables_hold(setting):
    """SciPy's ``ttest_rel(...).confidence_interval()`` gives, on a measured experiment's
    journal, the navigation-time intervals its ``margins_paired.csv`` holds, written by the
    hand-written Student-t interval it replaced (mean +- t_0.975 s / sqrt(n))."""
    import csv
    from pathlib import Path

    data = Path(__file__).resolve().parents[2] / "docs" / "data" / "margins" / setting
    paired = {r["arm"]: r for r in margins_paired(_journal_rows(data / "runs.jsonl.gz"))}
    with open(data / "margins_paired.csv") as fh:
        stored = list(csv.DictReader(fh))
    assert {r["arm"] for r in stored} == set(paired) and len(stored) == 8
    for old in stored:
        new = paired[old["arm"]]
        assert new["navigation_pairs"] == int(old["navigation_pairs"])
        for key in ("navigation_diff", "navigation_low", "navigation_high"):
            assert new[key] == pytest.approx(float(old[key]), rel=1e-12, abs=1e-12), key
