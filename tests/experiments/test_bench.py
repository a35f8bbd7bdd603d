"""The benchmark's rows and its scenario (timings are measured by `muacp bench`, not here)."""

from __future__ import annotations

from muacp.experiments.bench import GAP, bench_scenario, ratios, solver_bench
from muacp.models.footprint import polygon
from muacp.simulation.simulator import initial_state

KEYS = {
    "config",
    "N",
    "neighbours",
    "median_ms",
    "p95_ms",
    "p99_ms",
    "max_ms",
    "failures",
    "cost",
    "iterations",
    "min_margin_slack",
}


def test_bench_scenario_has_the_gap_and_neighbours():
    sc = bench_scenario(20, 5, 10, "fast")
    assert len(sc.vehicles) == 6
    front, back = initial_state(sc, "gap_front"), initial_state(sc, "gap_back")
    gap = polygon(*front[:3], 4.5, 1.8).distance(polygon(*back[:3], 4.5, 1.8))
    assert abs(gap - GAP) < 1e-9
    assert sc.planner.max_neighbours == 5


def test_solver_bench_rows_pair_reference_and_default():
    rows = solver_bench((10,), (2,), steps=4)
    assert [r["config"] for r in rows] == ["reference", "default"]
    assert all(r.keys() >= KEYS for r in rows)
    assert all(r["failures"] == 0 and r["median_ms"] > 0 for r in rows)
    (ratio,) = ratios(rows)
    assert ratio["N"] == 10 and ratio["median_ratio"] > 0
