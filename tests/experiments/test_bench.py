"""The benchmark's rows and its scenario (timings are measured by `muacp bench`, not here)."""

from __future__ import annotations

import pytest

from muacp.experiments.benchmarks.bench import (
    GAP,
    bench_episode,
    bench_scenario,
    plane_bench,
    ratios,
    solver_bench,
)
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


def test_solver_bench_rows_pair_each_peer_with_the_default():
    rows = solver_bench((10,), (2,), steps=4)
    assert [r["config"] for r in rows] == ["reference", "fatrop", "default"]
    assert all(r.keys() >= KEYS for r in rows)
    assert all(r["failures"] == 0 and r["median_ms"] > 0 for r in rows)
    for r in rows:  # the planning call split into the solve and the rest
        assert 0 < r["cpu_median_ms"] <= r["plan_cpu_median_ms"]
        assert r["overhead_cpu_median_ms"] > 0 and r["overhead_median_ms"] > 0
    ipopt, fatrop = ratios(rows)
    assert (ipopt["peer"], fatrop["peer"]) == ("reference", "fatrop")
    for ratio in (ipopt, fatrop):
        assert ratio["N"] == 10 and ratio["median_ratio"] > 0
        assert ratio["cost_ratio"] == pytest.approx(1.0, abs=1e-3)  # the same plans


def test_bench_scenario_with_fewer_than_two_neighbours_keeps_the_ego_lv():
    one, none = bench_scenario(20, 1, 10, "fast"), bench_scenario(20, 0, 10, "fast")
    assert [v.id for v in one.vehicles] == [v.id for v in none.vehicles] == ["gap_front", "ego"]
    lv, ego = initial_state(none, "gap_front"), initial_state(none, "ego")
    assert one.planner.neighbour_range > 50.0
    assert none.planner.neighbour_range < abs(lv[:2] - ego[:2]).max()  # the one slot stays empty
    assert one.planner.max_neighbours == none.planner.max_neighbours == 1


def test_bench_ego_really_changes_lanes():
    # the gap must pass the gap acceptance, or the benchmark times an ego cruising in its
    # lane with zero inputs (trivial QPs), as an 8.5 m gap would
    sc = bench_scenario(20, 5, 60, "fast")
    ep, clock = bench_episode(sc)
    k = ep.ids.index("ego")
    y = ep.states()[:, k, 1]
    assert abs(y[0] - sc.road.lane_centre(1)) < 1e-9
    assert abs(y[-1] - sc.road.lane_centre(0)) < 0.1  # in the bottom lane's centre
    assert abs(ep.controls()[:, k, 1]).max() > 0.01  # it steered
    assert len(clock.plan_cpu_s) == 60


def test_plane_bench_times_both_and_checks_they_agree():
    from muacp.planning.compiled import compiler

    rows = plane_bench(horizon=5, slots=2, calls=5)
    assert [r["function"] for r in rows] == ["planes", "axes"]
    for r in rows:
        assert r["pairs"] == 10 and r["vm_us"] > 0 and r["compiled_us"] > 0
        assert r["identical"] and r["compiled"] == (compiler() is not None)


def test_episode_rows_report_the_largest_planning_call_and_the_backups(monkeypatch):
    """The episode part's calls are every vehicle's: its largest is the largest
    ``compute_time_s`` of the episode's records, its backups theirs."""
    from muacp.experiments.benchmarks import bench
    from muacp.scenario import load_scenario

    seen = []
    run = bench.Simulator.run

    def kept(self, *args, **kwargs):
        seen.append(run(self, *args, **kwargs))
        return seen[-1]

    monkeypatch.setattr(bench, "load_scenario", lambda name: load_scenario(name, {"steps": 5}))
    monkeypatch.setattr(bench.Simulator, "run", kept)
    (row,) = bench.episode_bench(("lane_change_3",))
    outs = [v.output for r in seen[0].records for v in r.vehicles]
    assert len(outs) == 15 and row["deadline_ms"] == 50.0
    assert row["call_max_ms"] == max(o.compute_time_s for o in outs) * 1e3
    assert 0.0 < row["call_p99_ms"] <= row["call_max_ms"]
    assert (
        row["backups"] == sum(o.backup for o in outs) and row["deadline_backups"] <= row["backups"]
    )


def test_the_humans_cpu_ratio_leaves_the_solvers_build_out(monkeypatch):
    """The run without humans comes second and finds the solvers built: the ratio is the
    two runs' CPU times without the build (injected process clock: building costs 4 s the
    first time, 0 after; a run 3 s with the humans, 2 s without)."""
    from muacp.experiments.benchmarks import bench
    from muacp.scenario import load_scenario

    now = [0.0]
    built = []

    def planners(sc):
        now[0] += 0.0 if built else 4.0
        built.append(sc)
        return {}

    def run(self, planners, label):
        now[0] += 3.0 if self.scenario.traffic.active else 2.0
        return seen.pop(0)

    seen = []
    sc = load_scenario("mixed_6", {"steps": 1})
    for twin in (sc, bench.replace(sc, humans=(), traffic=bench.TrafficSettings())):
        seen.append(bench.Simulator(twin).run(bench.make_planners(twin), "muacp"))
    monkeypatch.setattr(bench, "load_scenario", lambda name: sc)
    monkeypatch.setattr(bench, "make_planners", planners)
    monkeypatch.setattr(bench.Simulator, "run", run)
    monkeypatch.setattr(bench.time, "process_time", lambda: now[0])
    first, second = bench.episode_bench(("mixed_6",))
    assert (first["build_cpu_s"], first["run_cpu_s"], first["cpu_s"]) == (4.0, 3.0, 7.0)
    assert (second["build_cpu_s"], second["run_cpu_s"], second["cpu_s"]) == (0.0, 2.0, 2.0)
    assert first["cpu_ratio_without_humans"] == 1.5  # not 7 / 2
