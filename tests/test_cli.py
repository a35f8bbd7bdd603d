"""The command line: outputs of a run, and one-line errors with exit code 2."""

from __future__ import annotations

import argparse
import csv
import importlib.util
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from muacp.cli import _print_run, main
from muacp.experiments.measures.metrics import episode_metrics
from muacp.scenario import load_scenario
from tests.experiments.scripted import platoon, scripted, straight

RESULT_KEYS = {
    "scenario",
    "method",
    "seed",
    "success",
    "collision",
    "navigation_time",
    "avg_velocity",
    "avg_heading",
    "min_gap",
    "solve_time_ms",
    "solver_failures",
    "backup_activations",
    "steps",
    "dt",
    "vehicles",
}


def test_scenarios_lists_bundled(capsys):
    assert main(["scenarios"]) == 0
    out = capsys.readouterr().out
    assert "lane_change_3" in out and "two_way_6lane" in out


def test_run_writes_all_outputs(tmp_path, capsys):
    out = tmp_path / "run"
    assert (
        main(["run", "lane_change_3", "--steps", "12", "--seed", "3", "--out", str(out), "--quiet"])
        == 0
    )
    assert {p.name for p in out.iterdir()} == {
        "result.json",
        "trajectory.csv",
        "trajectories.png",
        "profiles.png",
        "scenario.yaml",
        "versions.json",
        "episode.npz",
    }
    result = json.loads((out / "result.json").read_text())
    assert result.keys() >= RESULT_KEYS
    assert result["seed"] == 3 and result["steps"] == 12 and result["method"] == "muacp"
    assert set(result["solve_time_ms"]) == {"median", "p95", "p99", "max"}
    with open(out / "trajectory.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == [
        "step",
        "t",
        "id",
        "kind",
        "x",
        "y",
        "phi",
        "v",
        "a",
        "delta",
        "steer",
        "throttle",
        "brake",
        "solve_ms",
        "status",
    ]
    assert len(rows) == 3 * 13  # steps 0 .. 12, the last one the final states
    assert [r["step"] for r in rows[:4]] == ["0", "0", "0", "1"]
    assert rows[-1]["step"] == "12" and rows[-1]["t"] == "0.6" and rows[-1]["status"] == "final"
    for png in ("trajectories.png", "profiles.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "wrote" in capsys.readouterr().out


def _run_cli(*args, cwd):
    return subprocess.run(
        [sys.executable, "-m", "muacp.cli", *args], capture_output=True, text=True, cwd=cwd
    )


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["run", "nope.yaml"], "no file"),
        (["run", "lane_change_3", "--seed", "-1"], "--seed"),
        (["run", "lane_change_3", "--method", "magic"], "--method"),
        (["run", "lane_change_3", "--steps", "0"], "--steps"),
        (["frobnicate"], "invalid choice"),
        (["run", "lane_change_3", "--set", "planner.horizon"], "--set: expected KEY=VALUE"),
        (["run", "lane_change_3", "--set", "planner.horizn=30"], "planner.horizn: unknown key"),
        (["run", "lane_change_3", "--set", "planner.horizon=0"], "planner.horizon: must be"),
        (["run", "lane_change_3", "--set", "planner.horizon=[1"], "--set planner.horizon: value"),
        (["run", "lane_change_3", "--set", "planner.formation_gap=8"], "planner.formation_gap:"),
    ],
)
def test_bad_input_is_one_line_exit_2(tmp_path, args, needle):
    proc = _run_cli(*args, cwd=tmp_path)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) <= 3 and needle in lines[-1] and "Traceback" not in proc.stderr


def test_set_overrides_fields_and_the_written_scenario_shows_them(tmp_path):
    out = tmp_path / "run"
    args = ["run", "lane_change_3", "--steps", "3", "--out", str(out), "--quiet", "--no-figures"]
    args += ["--set", "planner.horizon=12", "--set", "weights.road_slack=2e4"]
    assert main(args) == 0
    written = load_scenario(out / "scenario.yaml")
    assert written.planner.horizon == 12 and written.weights.road_slack == 2.0e4
    assert written.steps == 3


def test_bad_yaml_value_names_field_and_writes_nothing(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: t\nvehicles:\n  - {id: a, role: LV, lane: 9, x: 0.0, v: 10.0}\n")
    proc = _run_cli("run", str(bad), "--out", str(tmp_path / "out"), cwd=tmp_path)
    assert proc.returncode == 2
    assert proc.stderr.strip() == (
        "muacp: error: vehicles[0].lane: must be a lane index in [0, 2], got 9"
    )
    assert not (tmp_path / "out").exists() and not (tmp_path / "runs").exists()


def test_non_empty_out_is_refused(tmp_path):
    out = tmp_path / "full"
    out.mkdir()
    (out / "keep.txt").write_text("x")
    proc = _run_cli("run", "lane_change_3", "--out", str(out), cwd=tmp_path)
    assert proc.returncode == 2 and "--out" in proc.stderr
    assert [p.name for p in out.iterdir()] == ["keep.txt"]


def test_the_run_summary_says_why_a_run_failed(capsys):
    """A 0.06 s final headway (tests/experiments/scripted.py): the verdict names the reason."""
    xs = (100.0, 94.24, 88.48)
    metrics = episode_metrics(scripted(platoon(xs), straight(xs, 21.0), ("f1", "f2")))
    args = argparse.Namespace(method="muacp", sim="2d")
    _print_run(args, metrics, [])
    out = capsys.readouterr().out
    assert out.splitlines()[0].endswith(": FAILURE (headway)")
    assert "final min headway 0.06 s" in out and "formation time 0.00 s" in out
    xs = (100.0, 84.5, 69.0)
    clean = episode_metrics(scripted(platoon(xs), straight(xs, 21.0), ("f1", "f2")))
    _print_run(args, clean, [metrics])
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].endswith(": SUCCESS") and "compare scripted: FAILURE (headway)" in lines[-1]


def _unwritable(tmp_path):
    """Places no one can write: under a regular file, and (Linux, even as root) /sys."""
    (tmp_path / "afile").write_text("x")
    places = [tmp_path / "afile" / "sub"]
    sys_dir = Path("/sys")
    if sys_dir.is_dir():
        try:
            (sys_dir / "muacp-probe").mkdir()
        except OSError:
            places.append(sys_dir / "muacp-out")
    return places


def _no_simulation(monkeypatch):
    """Fail the test if an episode or a benchmark starts."""
    from muacp.experiments.benchmarks import bench
    from muacp.experiments.running import jobs, run

    def refuse(*args, **kw):
        raise AssertionError("simulated before checking the output location")

    for module, name in ((run, "run_episode"), (jobs, "run_job"), (bench, "solver_bench")):
        monkeypatch.setattr(module, name, refuse)


@pytest.mark.parametrize("command", ["run", "experiment", "bench"])
def test_unwritable_outputs_are_refused_before_simulating(tmp_path, monkeypatch, capsys, command):
    _no_simulation(monkeypatch)
    for place in _unwritable(tmp_path):
        args = {
            "run": ["run", "lane_change_3", "--steps", "3", "--quiet", "--out", str(place)],
            "experiment": ["experiment", "table1", "--runs", "1", "--quiet", "--out", str(place)],
            "bench": ["bench", "--quick", "--json", str(place / "b.json")],
        }[command]
        assert main(args) == 2
        err = capsys.readouterr().err.strip()
        assert "\n" not in err and err.startswith("muacp: error: --") and str(place) in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]


def test_bench_json_is_strict_and_written_whole(tmp_path, monkeypatch, capsys):
    from muacp.experiments.benchmarks import bench

    row = {"config": "default", "N": 20, "neighbours": 5, "median_ms": 1.0, "p95_ms": 1.0}
    row |= {"p99_ms": 1.0, "max_ms": 1.0, "iterations": 1.0, "failures": 0, "fallbacks": 0}
    row |= {"plan_median_ms": 1.0, "cost": float("nan"), "min_margin_slack": float("inf")}
    row |= dict.fromkeys(("overhead_median_ms", "cpu_median_ms", "cpu_p99_ms"), 1.0)
    row |= dict.fromkeys(("plan_cpu_median_ms", "overhead_cpu_median_ms"), 1.0)
    monkeypatch.setattr(
        bench, "solver_bench", lambda *a, **k: [row, {**row, "config": "reference"}]
    )
    out = tmp_path / "deep" / "b.json"
    assert main(["bench", "--quick", "--json", str(out)]) == 0
    text = out.read_text()
    rows = json.loads(text, parse_constant=lambda c: pytest.fail(f"non-strict JSON {c}"))
    assert rows[0]["cost"] is None and rows[0]["min_margin_slack"] is None
    assert sorted(p.name for p in out.parent.iterdir()) == ["b.json"]
    capsys.readouterr()


def test_bench_planes_prints_and_writes_its_rows(tmp_path, monkeypatch, capsys):
    from muacp.experiments.benchmarks import bench

    row = {"function": "planes", "pairs": 150, "calls": 1, "compiled": True, "vm_us": 2.0}
    row |= {"compiled_us": 1.0, "speedup": 2.0, "identical": True}
    monkeypatch.setattr(bench, "plane_bench", lambda: [row])
    out = tmp_path / "p.json"
    assert main(["bench", "--planes", "--json", str(out)]) == 0
    assert json.loads(out.read_text()) == [row]
    assert (
        "planes 150 pairs: virtual machine 2.0 us, compiled 1.0 us (2.0x)"
        in capsys.readouterr().out
    )
    for other in (["--quick"], ["--episodes", "platoon_20"], ["--horizons", "20"]):
        assert main(["bench", "--planes", *other]) == 2
        assert capsys.readouterr().err.strip() == f"muacp: error: {other[0]}: not with --planes"


def test_bench_horizons_and_neighbours_choose_the_solver_part(monkeypatch, capsys):
    from muacp.experiments.benchmarks import bench

    seen = []
    monkeypatch.setattr(bench, "solver_bench", lambda h, m, *a, **k: seen.append((h, m)) or [])
    monkeypatch.setattr(bench, "episode_bench", lambda *a, **k: pytest.fail("no episodes"))
    assert main(["bench", "--quick"]) == 0
    assert main(["bench", "--horizons", "20,30", "--neighbours", "0,5"]) == 0
    assert seen == [((20, 30), (5,)), ((20, 30), (0, 5))]
    for bad in (["--horizons", "20,x"], ["--horizons", "1"], ["--neighbours", "-1"]):
        assert _exit_code(["bench", *bad]) == 2
        err = capsys.readouterr().err.strip().splitlines()[-1]
        assert f"argument {bad[0]}: must be comma-separated integers" in err


def _exit_code(args):
    """``main``'s exit code, argparse's errors included."""
    try:
        return main(args)
    except SystemExit as exc:
        return exc.code


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["table1", "--runs", "100001"], "argument --runs: must be at most 100000"),
        (["table1", "--set", "solver.max_iter=5", "--set", "solver.max_iter=9"], "given twice"),
        (["table1", "--resume", "elsewhere"], "--out: not with --resume"),
        ([], "config: give 'table1', 'margins', 'mixed' or a sweep YAML file, or --resume DIR"),
        (["sweep.yaml", "--runs", "3"], "--runs: only with table1 or margins"),
        (["sweep.yaml", "--seed", "3"], "--seed: only with table1 or margins"),
        (["table1", "--sigma", "0.3"], "--sigma: only with margins"),
        (["margins", "--solver", "ipopt"], "--solver: only with table1"),
        (["margins", "--sigma", "0.3,2"], "argument --sigma: must be comma-separated numbers"),
        (["margins", "--tau", "1,1"], "--tau: a value is listed twice"),
        (["margins", "--set", "planner.d_max=3"], "--set planner.d_max: the margins experiment"),
    ],
)
def test_experiment_option_errors_are_one_line(tmp_path, monkeypatch, capsys, args, needle):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "sweep.yaml").write_text("name: s\nscenarios: [lane_change_3]\n")
    assert _exit_code(["experiment", *args, "--out", "o"]) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and "\n" not in err and not (tmp_path / "o").exists()


def test_experiment_jobs_are_capped_at_the_cpu_count(tmp_path, monkeypatch, capsys):
    from muacp.experiments.running import jobs

    started = []
    real = jobs.ProcessPoolExecutor
    monkeypatch.setattr(
        jobs, "ProcessPoolExecutor", lambda n, **kw: started.append(n) or real(n, **kw)
    )
    monkeypatch.setattr(jobs, "cpu_count", lambda: 2)
    args = ["experiment", "table1", "--runs", "1", "--steps", "2", "--quiet"]
    assert main([*args, "--jobs", "1000", "--out", str(tmp_path / "a")]) == 0
    assert started == [2]
    err = capsys.readouterr().err
    assert "--jobs 1000 is more than the 2 CPUs here; using 2 (--force-jobs to insist)" in err
    assert main([*args, "--jobs", "3", "--force-jobs", "--out", str(tmp_path / "b")]) == 0
    assert started == [2, 3] and "CPUs" not in capsys.readouterr().err


@pytest.mark.skipif(importlib.util.find_spec("ray") is None, reason="needs muacp[ray]")
def test_a_bad_ray_address_fails_at_once_and_writes_nothing(tmp_path):
    start = time.monotonic()
    proc = subprocess.run(
        [sys.executable, "-m", "muacp.cli", "experiment", "table1", "--runs", "1", "--steps", "2"]
        + ["--backend", "ray", "--out", "o", "--quiet"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env={**os.environ, "RAY_ADDRESS": "bogus:1"},
        timeout=120,
    )
    assert proc.returncode == 2 and time.monotonic() - start < 60
    (line,) = proc.stderr.strip().splitlines()
    assert line.startswith("muacp: error: RAY_ADDRESS: cannot reach 'bogus:1' (")
    assert list(tmp_path.iterdir()) == []
