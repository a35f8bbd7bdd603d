"""Stopping an experiment: signals stop the workers at once, finished episodes are kept in
the journal, ``--resume`` runs only the rest and gives the tables of an uninterrupted run."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from tests.experiments.rows import NO_DEADLINE, read_csv, untimed

from muacp.cli import main
from muacp.experiments.running import jobs
from muacp.experiments.running.journal import JOURNAL, MANIFEST
from muacp.experiments.running.runner import ExperimentInterrupted
from muacp.experiments.studies.experiment import resume_experiment, run_table1

ROOT = Path(__file__).parents[2]


def _children(pid: int) -> list[int]:
    """The processes whose parent is ``pid`` (Linux /proc)."""
    kids = []
    for entry in Path("/proc").iterdir():
        try:
            stat = (entry / "stat").read_text() if entry.name.isdigit() else ""
        except OSError:
            continue
        if stat and int(stat.rsplit(")", 1)[1].split()[1]) == pid:
            kids.append(int(entry.name))
    return kids


def _gone(pids: list[int], within: float) -> bool:
    """Every process of ``pids`` has exited (or is a zombie) within ``within`` [s]."""
    end = time.monotonic() + within
    while time.monotonic() < end:
        alive = []
        for pid in pids:
            try:
                state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
            except OSError:
                continue
            if state != "Z":
                alive.append(pid)
        if not alive:
            return True
        time.sleep(0.05)
    return False


def _env() -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": f"{ROOT / 'src'}{os.pathsep}{ROOT}"}


SLOW_POOL = textwrap.dedent(
    """
    import sys, time
    from muacp.experiments.running.jobs import Job, run_jobs, stop_on_sigterm

    def slow(job):
        time.sleep(0.1 if job.index == 0 else 120)
        return {"index": job.index}

    jobs = [Job(i, "s", "muacp", 0, i) for i in range(6)]
    with stop_on_sigterm():
        try:
            run_jobs(jobs, workers=2, runner=slow, on_row=lambda j, r: print("row", flush=True))
        except KeyboardInterrupt as exc:
            print("stopped", type(exc).__name__, flush=True)
            sys.exit(3)
    """
)


def _sigint_as_usual() -> None:
    """In the child before it starts Python: SIGINT back to its default. A test run started
    in the background of a non-interactive shell (``.ci/run &``) inherits SIGINT ignored,
    and Python then keeps ignoring it (as ``nohup muacp experiment ... &`` should)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs Linux /proc")
@pytest.mark.parametrize(
    "signum", [signal.SIGINT, signal.SIGTERM, signal.SIGKILL], ids=["INT", "TERM", "KILL"]
)
def test_a_signal_stops_the_pool_workers_at_once(signum):
    """Two workers busy for two minutes: a signal to the experiment's process ends it and
    both workers within seconds (after SIGKILL, the workers see their parent gone)."""
    proc = subprocess.Popen(
        [sys.executable, "-c", SLOW_POOL],
        stdout=subprocess.PIPE,
        text=True,
        env=_env(),
        preexec_fn=_sigint_as_usual,
    )
    try:
        assert proc.stdout.readline().strip() == "row"  # job 0 done, two workers sleeping
        workers = _children(proc.pid)
        assert len(workers) == 2
        start = time.monotonic()
        proc.send_signal(signum)
        proc.wait(timeout=20)
        assert time.monotonic() - start < 10
        if signum == signal.SIGKILL:
            assert proc.returncode == -signal.SIGKILL
        else:
            assert proc.returncode == 3
            expected = "Terminated" if signum == signal.SIGTERM else "KeyboardInterrupt"
            assert proc.stdout.read().strip() == f"stopped {expected}"
        assert _gone(workers, within=5.0), "pool workers outlived the experiment"
    finally:
        proc.kill()
        proc.wait()


def _stop_at(monkeypatch, index: int) -> list[int]:
    """Make job ``index`` stop the experiment as SIGINT would; returns the jobs that ran."""
    real, ran = jobs.run_job, []

    def runner(job):
        if job.index == index:
            raise KeyboardInterrupt
        ran.append(job.index)
        return real(job)

    monkeypatch.setattr(jobs, "run_job", runner)
    return ran


def test_resume_runs_only_the_missing_episodes_and_gives_the_same_tables(tmp_path, monkeypatch):
    ran = _stop_at(monkeypatch, index=2)
    out = tmp_path / "stopped"
    with pytest.raises(ExperimentInterrupted) as stop:
        run_table1(out, runs=1, seed=4, steps=5, overrides=NO_DEADLINE)
    assert (stop.value.kept, stop.value.total, stop.value.signum) == (2, 6, signal.SIGINT)
    assert ran == [0, 1]
    assert sorted(p.name for p in out.iterdir()) == [MANIFEST, JOURNAL]
    lines = (out / JOURNAL).read_text().splitlines()
    assert [json.loads(line)["index"] for line in lines] == [0, 1]
    # the process was killed while writing job 2's line: it is dropped and run again
    with open(out / JOURNAL, "a") as fh:
        fh.write('{"index": 2, "key": ["table1_3", "[[')
    monkeypatch.undo()
    ran = _stop_at(monkeypatch, index=-1)
    plan, summary = resume_experiment(out)
    assert ran == [2, 3, 4, 5] and plan.summary == "table1"
    assert len((out / JOURNAL).read_text().splitlines()) == 6
    whole = run_table1(tmp_path / "whole", runs=1, seed=4, steps=5, overrides=NO_DEADLINE)
    assert untimed(summary) == untimed(whole)
    for name in ("table1.csv", "runs.csv"):
        assert untimed(read_csv(out / name)) == untimed(read_csv(tmp_path / "whole" / name))
    tables = [(f / "table1.md").read_text().splitlines() for f in (out, tmp_path / "whole")]
    untimed_md = [[x for x in t if not x.startswith("| Solve time")] for t in tables]
    assert untimed_md[0] == untimed_md[1] and len(untimed_md[0]) < len(tables[0])
    assert (out / "scenarios" / "table1_6.yaml").is_file() and not list(out.glob(".final-*"))


def test_stopped_before_any_episode_leaves_nothing(tmp_path, monkeypatch):
    _stop_at(monkeypatch, index=0)
    with pytest.raises(ExperimentInterrupted) as stop:
        run_table1(tmp_path / "out", runs=1, seed=0, steps=3)
    assert stop.value.kept == 0 and not (tmp_path / "out").exists()
    assert list(tmp_path.iterdir()) == []


def test_resume_refuses_another_experiment_and_a_complete_one(tmp_path, monkeypatch, capsys):
    _stop_at(monkeypatch, index=1)
    out = tmp_path / "t"
    with pytest.raises(ExperimentInterrupted):
        run_table1(out, runs=1, seed=0, steps=3)
    monkeypatch.undo()
    before = (out / JOURNAL).read_text()
    args = ["experiment", "table1", "--steps", "4", "--resume", str(out), "--quiet"]
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"muacp: error: --resume: steps is 4 here but 3 in {out / MANIFEST}"
    assert (out / JOURNAL).read_text() == before  # nothing ran
    assert main(["experiment", "table1", "--runs", "1", "--resume", str(out), "--quiet"]) == 0
    capsys.readouterr()
    assert main(["experiment", "--resume", str(out)]) == 2
    assert capsys.readouterr().err.strip().endswith("is complete (table1.csv exists)")
    assert main(["experiment", "--resume", str(tmp_path / "none")]) == 2
    assert "has no experiment.json" in capsys.readouterr().err


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs Linux /proc")
def test_sigint_to_a_table1_run_keeps_its_episodes_and_resume_finishes_it(tmp_path):
    """The acceptance test, small: ``table1 --runs 2 --steps 10 --jobs 2`` interrupted
    after its first episode, resumed, equals an uninterrupted run (timing columns aside)."""
    out = tmp_path / "t1"
    command = [sys.executable, "-m", "muacp.cli", "experiment", "table1", "--runs", "2"]
    command += ["--steps", "10", "--jobs", "2", "--quiet", "--out", str(out)]
    command += ["--set", "solver.deadline=null"]  # rows that do not depend on the load
    proc = subprocess.Popen(
        command,
        stderr=subprocess.PIPE,
        text=True,
        env=_env(),
        cwd=tmp_path,
        preexec_fn=_sigint_as_usual,
    )
    try:
        journal = out / JOURNAL
        while proc.poll() is None and not (journal.is_file() and journal.read_text()):
            time.sleep(0.01)
        workers = _children(proc.pid)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=30)
    finally:
        proc.kill()
        proc.wait()
    assert proc.returncode == 130, err
    (line,) = err.strip().splitlines()
    kept = len(journal.read_text().splitlines())
    assert 1 <= kept < 12
    assert line == (
        f"muacp: interrupted (SIGINT): kept {kept} of 12 episodes in {out}; "
        f"continue with: muacp experiment --resume {out} --jobs 2"
    )
    assert _gone(workers, within=5.0)
    assert sorted(p.name for p in out.iterdir()) == [MANIFEST, JOURNAL]
    assert main(["experiment", "--resume", str(out), "--jobs", "2", "--quiet"]) == 0
    run_table1(tmp_path / "whole", runs=2, seed=0, steps=10, overrides=NO_DEADLINE)
    for name in ("table1.csv", "runs.csv"):
        assert untimed(read_csv(out / name)) == untimed(read_csv(tmp_path / "whole" / name))
