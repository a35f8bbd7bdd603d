"""Monte Carlo experiments: seeds, tables, backends and config errors."""

from __future__ import annotations

import csv
import importlib.util
import json
import subprocess
import sys

import pytest
from tests.experiments.rows import NO_DEADLINE, untimed

from muacp.experiments.measures.formation_check import FAILURE_REASONS
from muacp.experiments.measures.tables import (
    FAILURE_COLUMNS,
    TABLE1_COLUMNS,
    summarize,
    table1_markdown,
    wilson_interval,
)
from muacp.experiments.running.jobs import Execution, run_jobs, run_seed
from muacp.experiments.studies.experiment import run_table1, sweep_from_file, table1_jobs
from muacp.scenario import ScenarioError


def test_wilson_interval_by_hand():
    low, high = wilson_interval(8, 10)
    assert low == pytest.approx(0.4902, abs=1e-4) and high == pytest.approx(0.9433, abs=1e-4)
    assert wilson_interval(10, 10)[1] == pytest.approx(1.0)
    assert wilson_interval(0, 10)[0] == pytest.approx(0.0, abs=1e-12)


def test_seeds_are_independent_per_run_and_shared_by_methods():
    jobs = table1_jobs(runs=3, seed=5)
    assert len(jobs) == 2 * 3 * 3
    by_run = {}
    for job in jobs:
        by_run.setdefault((job.scenario, job.run), set()).add(job.seed)
    assert all(len(seeds) == 1 for seeds in by_run.values())  # same seed for all methods
    assert len({next(iter(s)) for s in by_run.values()}) == 6  # distinct runs differ
    assert run_seed(5, 0, 1) == run_seed(5, 0, 1) != run_seed(6, 0, 1)


def test_table1_overrides_reach_every_job_and_keep_the_seeds():
    plain = table1_jobs(runs=2, seed=5)
    longer = table1_jobs(runs=2, seed=5, overrides={"planner.horizon": 30}, solver="ipopt")
    assert [j.seed for j in longer] == [j.seed for j in plain]
    for job in longer:
        assert dict(job.overrides) == {"planner.horizon": 30, "solver.name": "ipopt"}
    with pytest.raises(ScenarioError, match="planner.horizon"):
        table1_jobs(runs=1, seed=5, overrides={"planner.horizon": 0})


def _read(path):
    with open(path) as fh:
        return list(csv.DictReader(fh))


def test_tiny_table1_is_laid_out_and_reproducible(tmp_path):
    a = run_table1(
        tmp_path / "a",
        runs=1,
        seed=3,
        steps=6,
        execution=Execution(workers=1),
        overrides=NO_DEADLINE,
    )
    b = run_table1(
        tmp_path / "b",
        runs=1,
        seed=3,
        steps=6,
        execution=Execution(workers=2),
        overrides=NO_DEADLINE,
    )
    table = _read(tmp_path / "a" / "table1.csv")
    assert list(table[0]) == list(TABLE1_COLUMNS)
    assert [(r["platoon_size"], r["method"]) for r in table] == [
        (str(n), m) for n in (3, 6) for m in ("muacp", "tcm", "sem")
    ]
    assert len(_read(tmp_path / "a" / "runs.csv")) == 6
    assert untimed(a) == untimed(b)
    md = (tmp_path / "a" / "table1.md").read_text()
    assert "## 3 AVs" in md and "| Success rate |" in md


def test_summary_counts_successes():
    rows = [
        {
            "k": 1,
            "success": s,
            "collision": c,
            "navigation_time": n,
            "avg_velocity": 1.0,
            "avg_heading": 0.0,
            "backup_activations": 0,
            "min_gap": 1.0,
            "solve_ms_median": 2.0,
            "rms_jerk": j,
        }
        for s, c, n, j in (
            (True, False, 2.0, 0.1),
            (False, True, None, 0.5),
            (True, False, 4.0, 0.2),
        )
    ]
    (row,) = summarize(rows, ("k",))
    assert row["success_rate"] == pytest.approx(2 / 3) and row["collisions"] == 1
    assert row["navigation_time"] == pytest.approx(3.0)
    assert row["rms_jerk"] == pytest.approx(0.2) and row["rms_heading_rate"] is None


def _reason_rows():
    """Four runs as ``runs.csv`` has them: a success, a collision that also timed out, a
    0.06 s headway and an FV out of order that never merged."""
    cases = (
        (True, "", 2.0, 3.0, 0.8),
        (False, "collision+timeout", 3.0, 4.0, 0.7),
        (False, "headway", 1.0, 1.5, 0.06),
        (False, "not_merged+order", None, None, -0.2),
    )
    return [
        {
            "platoon_size": 3,
            "method": "muacp",
            "success": s,
            "failure_reasons": f,
            "collision": "collision" in f,
            "navigation_time": n,
            "formation_time": t,
            "avg_velocity": None if n is None else 10.0,
            "avg_heading": None if n is None else 0.01,
            "final_min_headway": h,
            "backup_activations": 0,
            "min_gap": 1.0,
            "solve_ms_median": 2.0,
        }
        for s, f, n, t, h in cases
    ]


def test_summary_counts_failure_reasons_and_what_the_averages_cover():
    (row,) = summarize(_reason_rows(), ("platoon_size", "method"))
    assert row["runs"] == 4 and row["success_rate"] == pytest.approx(0.25)
    assert (row["success_ci_low"], row["success_ci_high"]) == pytest.approx(wilson_interval(1, 4))
    counts = {reason: row[f"failed_{reason}"] for reason in FAILURE_REASONS}
    assert counts == {
        "collision": 1,
        "departure": 0,
        "line": 0,
        "not_merged": 1,
        "timeout": 1,
        "deadlock": 0,
        "order": 1,
        "headway": 1,
    }
    assert row["collisions"] == 1
    assert row["navigation_runs"] == 3 and row["navigation_time"] == pytest.approx(2.0)
    assert row["avg_velocity"] == pytest.approx(10.0)
    assert row["formation_runs"] == 3 and row["formation_time"] == pytest.approx(8.5 / 3)
    assert row["final_min_headway"] == pytest.approx(-0.2)


def test_summary_reads_reasons_as_lists_and_rows_without_the_column():
    rows = _reason_rows()
    rows[1]["failure_reasons"] = ["collision", "timeout"]
    del rows[2]["failure_reasons"]  # a row written before the column existed
    (row,) = summarize(rows, ("method",))
    assert row["failed_collision"] == row["failed_timeout"] == 1 and row["failed_headway"] == 0


def test_table1_markdown_shows_the_counts():
    summary = summarize(_reason_rows(), ("platoon_size", "method"))
    md = table1_markdown(summary, "t")
    assert "| Success rate | 0.25 |" in md
    assert "| Runs the three averages cover | 3 |" in md
    for reason in FAILURE_REASONS:
        assert f"| Failed: {reason} | {summary[0][f'failed_{reason}']} |" in md
    assert set(FAILURE_COLUMNS) <= set(TABLE1_COLUMNS)


def test_sweep_file_errors_name_the_field(tmp_path):
    bad = tmp_path / "s.yaml"
    bad.write_text("name: s\nscenarios: [lane_change_3]\nrunz: 3\n")
    with pytest.raises(ScenarioError, match="runz: unknown key"):
        sweep_from_file(bad)
    bad.write_text("name: s\nscenarios: [lane_change_3]\ngrid: {planner.horizon: [0]}\n")
    with pytest.raises(ScenarioError, match="planner.horizon"):
        sweep_from_file(bad)
    proc = subprocess.run(
        [sys.executable, "-m", "muacp.cli", "experiment", str(bad)],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


def test_sweep_runs_every_grid_point(tmp_path):
    cfg = tmp_path / "s.yaml"
    cfg.write_text(
        "name: s\nscenarios: [lane_change_3]\nmethods: [muacp, sem]\nruns: 1\n"
        "steps: 4\ngrid: {communication.sigma: [0.2, 1.0]}\n"
    )
    from muacp.experiments.studies.experiment import run_sweep

    summary = run_sweep(sweep_from_file(cfg), tmp_path / "out")
    assert len(summary) == 4
    assert {r["point"] for r in summary} == {
        '{"communication.sigma": 0.2}',
        '{"communication.sigma": 1.0}',
    }


def test_sweep_in_highway_env(tmp_path):
    pytest.importorskip("highway_env")
    cfg = tmp_path / "s.yaml"
    cfg.write_text(
        "name: hw\nscenarios: [highway_traffic_3]\nmethods: [muacp]\nruns: 2\nsteps: 3\n"
        "sim: highway\n"
    )
    from muacp.experiments.studies.experiment import run_sweep

    run_sweep(sweep_from_file(cfg), tmp_path / "out")
    with open(tmp_path / "out" / "runs.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["sim"] for r in rows] == ["highway", "highway"]
    assert (tmp_path / "out" / "scenarios" / "highway_traffic_3.yaml").is_file()
    bad = tmp_path / "b.yaml"
    bad.write_text("name: b\nscenarios: [lane_change_3]\nsim: carla\n")
    with pytest.raises(ScenarioError, match="^sim:"):
        sweep_from_file(bad)


@pytest.mark.slow
@pytest.mark.skipif(importlib.util.find_spec("ray") is None, reason="needs muacp[ray]")
def test_ray_backend_gives_the_same_rows():
    jobs = table1_jobs(runs=1, seed=1, steps=4, overrides=NO_DEADLINE)[:3]
    local = run_jobs(jobs, workers=1)
    remote = run_jobs(jobs, backend="ray")
    assert untimed(local) == untimed(remote)


def test_the_shipped_sweep_files_are_valid():
    """The sweeps the results pages quote load and expand to their grid points."""
    from pathlib import Path

    files = sorted((Path(__file__).parents[2] / "sweeps").glob("*.yaml"))
    assert files
    for path in files:
        config = sweep_from_file(path)
        assert config.points() and config.runs > 0


TEN = list(range(1, 11))
BIG_GRID = json.dumps({**{f"weights.q_z.{i}": TEN for i in range(4)}, "planner.horizon": [10, 11]})
"""20000 points: refused before a scenario is loaded."""


def _sweep(tmp_path, text):
    path = tmp_path / "s.yaml"
    path.write_text(text)
    return path


def test_an_episode_that_raises_is_a_failed_row_and_the_others_are_kept(tmp_path, monkeypatch):
    from muacp.experiments.running import run as run_module
    from muacp.experiments.studies.experiment import run_sweep

    real = run_module.run_episode

    def flaky(scenario, method, seed=None, plant=None, **kw):
        if method == "sem" and seed == first_seed:
            raise RuntimeError("solver\nexploded")
        return real(scenario, method, seed=seed, plant=plant, **kw)

    monkeypatch.setattr(run_module, "run_episode", flaky)
    text = "name: s\nscenarios: [lane_change_3]\nmethods: [muacp, sem]\nruns: 2\nsteps: 3\n"
    config = sweep_from_file(_sweep(tmp_path, text))
    first_seed = run_seed(config.seed, 0, 0)
    summary = run_sweep(config, tmp_path / "out")
    rows = _read(tmp_path / "out" / "runs.csv")
    assert [(r["method"], r["run"]) for r in rows] == [
        ("muacp", "0"),
        ("sem", "0"),
        ("muacp", "1"),
        ("sem", "1"),
    ]
    assert rows[1]["error"] == "RuntimeError: solver exploded" and rows[1]["success"] == ""
    assert [r["error"] for r in rows if r is not rows[1]] == ["", "", ""]
    assert all(r["steps"] == "3" for r in rows if r is not rows[1])
    by_method = {r["method"]: r for r in summary}
    assert (by_method["sem"]["runs"], by_method["sem"]["errors"]) == (1, 1)
    assert (by_method["muacp"]["runs"], by_method["muacp"]["errors"]) == (2, 0)


def test_a_group_of_failed_episodes_summarizes_to_none():
    (row,) = summarize([{"method": "m", "error": "RuntimeError: x"}], ("method",))
    assert row["runs"] == 0 and row["errors"] == 1
    assert row["success_rate"] is None and row["min_gap"] is None
    assert "| Episodes that raised (not in the rows below) |" in table1_markdown(
        [{**row, "platoon_size": 3}], "t"
    )


def test_every_grid_point_is_checked_against_the_simulator_before_anything_runs(tmp_path):
    (tmp_path / "mixed.yaml").write_text(
        "name: mixed\nvehicles:\n"
        "  - {id: lv, role: LV, lane: 0, x: 20.0, v: 15.0}\n"
        "  - {id: fv, role: FV, lane: 1, x: 5.0, v: 15.0}\n"
        "  - {id: h1, role: HV, lane: 2, x: 0.0, v: 15.0}\n"
    )
    text = "name: s\nscenarios: [mixed.yaml]\nmethods: [muacp]\nsim: sumo\n"
    with pytest.raises(ScenarioError, match=r"mixed\.yaml: vehicles: human-driven vehicles"):
        sweep_from_file(_sweep(tmp_path, text))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mixed.yaml", "s.yaml"]


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("scenarios: [lane_change_3, lane_change_3]", "scenarios: lane_change_3 is listed twice"),
        ("scenarios: [lane_change_3]\nmethods: [muacp, muacp]", "methods: muacp is listed twice"),
        (
            "scenarios: [lane_change_3]\ngrid: {communication.sigma: [0.1, 0.5, 0.1]}",
            "grid: communication.sigma lists 0.1 twice",
        ),
        ("scenarios: [a.yaml, b.yaml]", "are both named 'twin'"),
        ("scenarios: [lane_change_3]\nruns: 100001", "runs: at most 100000"),
        (f"scenarios: [lane_change_3]\ngrid: {BIG_GRID}", "grid: at most 10000 points, got 20000"),
        (
            "scenarios: [lane_change_3]\nruns: 100000\n"
            "grid: {communication.sigma: [0.1, 0.2, 0.3, 0.4]}",
            "would run 1200000 episodes",
        ),
    ],
)
def test_sweeps_refuse_repeats_shared_names_and_absurd_sizes(tmp_path, text, message):
    from importlib import resources

    bundled = resources.files("muacp.scenarios").joinpath("lane_change_3.yaml").read_text()
    for name in ("a", "b"):
        (tmp_path / f"{name}.yaml").write_text(bundled.replace("name: lane_change_3", "name: twin"))
    with pytest.raises(ScenarioError, match=message.replace(".", r"\.")):
        sweep_from_file(_sweep(tmp_path, f"name: s\n{text}\n"))


def test_table1_runs_are_capped():
    from muacp.experiments.studies.experiment import MAX_RUNS

    with pytest.raises(ScenarioError, match="runs: at most"):
        table1_jobs(runs=MAX_RUNS + 1, seed=0)


def test_workers_never_outnumber_the_jobs(monkeypatch):
    from muacp.experiments.running import jobs as jobs_module

    started = []
    real = jobs_module.ProcessPoolExecutor

    def pool(workers, **kw):
        started.append(workers)
        return real(workers, **kw)

    monkeypatch.setattr(jobs_module, "ProcessPoolExecutor", pool)
    jobs = table1_jobs(runs=1, seed=0, steps=2)[:3]
    rows = run_jobs(jobs, workers=64)
    assert started == [3] and [r["method"] for r in rows] == ["muacp", "tcm", "sem"]
