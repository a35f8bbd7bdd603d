"""Output paths a user names: a link is followed and kept, a device is written into, any
other non-regular file is refused, and ``--out`` is checked before anything simulates."""

from __future__ import annotations

import json
import os
import stat
from pathlib import Path

import pytest

from muacp.cli import main

ROW = {"function": "planes", "pairs": 150, "calls": 1, "compiled": True, "vm_us": 2.0}
ROW |= {"compiled_us": 1.0, "speedup": 2.0, "identical": True}


@pytest.fixture
def planes(monkeypatch):
    """``muacp bench --planes`` without benchmarking."""
    from muacp.experiments.benchmarks import bench

    monkeypatch.setattr(bench, "plane_bench", lambda: [ROW])


def _one_error(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and err.startswith("muacp: error: "), err
    return err.removeprefix("muacp: error: ")


def test_bench_json_through_a_link_writes_the_target_and_keeps_the_link(tmp_path, planes):
    real = tmp_path / "real.json"
    real.write_text("old")
    link = tmp_path / "link.json"
    link.symlink_to(real)
    assert main(["bench", "--planes", "--json", str(link)]) == 0
    assert link.is_symlink() and os.readlink(link) == str(real)
    assert json.loads(real.read_text()) == [ROW]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link.json", "real.json"]


def test_bench_json_on_a_dangling_link_creates_its_target(tmp_path, planes):
    link = tmp_path / "link.json"
    link.symlink_to(tmp_path / "new.json")
    assert main(["bench", "--planes", "--json", str(link)]) == 0
    assert link.is_symlink() and json.loads((tmp_path / "new.json").read_text()) == [ROW]


def test_bench_json_refuses_a_fifo_and_leaves_it(tmp_path, planes, capsys):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    assert main(["bench", "--planes", "--json", str(fifo)]) == 2
    assert "not a regular file" in _one_error(capsys)
    assert stat.S_ISFIFO(fifo.lstat().st_mode)
    assert [p.name for p in tmp_path.iterdir()] == ["pipe"]


def test_bench_json_writes_into_a_device(planes, capsys):
    assert main(["bench", "--planes", "--json", os.devnull]) == 0
    assert stat.S_ISCHR(os.lstat(os.devnull).st_mode)
    capsys.readouterr()
    if Path("/dev/full").exists():  # a full device: one line, and still a device
        assert main(["bench", "--planes", "--json", "/dev/full"]) == 2
        assert "No space left on device" in _one_error(capsys)
        assert stat.S_ISCHR(os.lstat("/dev/full").st_mode)


def _no_simulation(monkeypatch):
    from muacp.experiments.running import run

    def refuse(*args, **kw):
        raise AssertionError("simulated before checking --out")

    monkeypatch.setattr(run, "run_episode", refuse)


def _run(out: Path, *more: str) -> int:
    args = ["run", "lane_change_3", "--steps", "2", "--quiet", "--no-figures"]
    return main([*args, "--no-criticality", "--out", str(out), *more])


def test_run_out_through_a_link_fills_the_folder_it_points_to(tmp_path, capsys):
    real = tmp_path / "real"
    real.mkdir()
    link = tmp_path / "link"
    link.symlink_to(real)
    assert _run(link) == 0
    assert link.is_symlink() and (real / "result.json").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link", "real"]
    capsys.readouterr()


@pytest.mark.parametrize("where", [".", "../empty"])
def test_run_out_the_current_folder_is_refused_before_simulating(
    tmp_path, monkeypatch, capsys, where
):
    _no_simulation(monkeypatch)
    here = tmp_path / "empty"
    here.mkdir()
    monkeypatch.chdir(here)
    assert _run(Path(where)) == 2
    assert "current folder" in _one_error(capsys)


def test_run_out_on_a_nearly_full_disk_is_refused_before_simulating(tmp_path, monkeypatch, capsys):
    import shutil

    from muacp.experiments.running import outputs

    _no_simulation(monkeypatch)
    usage = shutil.disk_usage(tmp_path)
    monkeypatch.setattr(outputs.shutil, "disk_usage", lambda p: usage._replace(free=2**20))
    assert _run(tmp_path / "out") == 2
    assert "1 MiB free, a run needs at least 64 MiB" in _one_error(capsys)
    assert list(tmp_path.iterdir()) == []


def test_run_out_a_disk_filling_while_writing_is_one_line_and_leaves_nothing(
    tmp_path, monkeypatch, capsys
):
    import errno

    from muacp import records

    def full(*args, **kw):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(records, "save_frames", full)
    assert _run(tmp_path / "out") == 2
    assert "No space left on device" in _one_error(capsys)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="needs /dev/full")
def test_a_full_stdout_is_one_line_not_a_traceback():
    import subprocess
    import sys

    code = "import sys; from muacp.cli import main; sys.exit(main(['scenarios']))"
    with open("/dev/full", "w") as full:
        proc = subprocess.run(
            [sys.executable, "-c", code], stdout=full, stderr=subprocess.PIPE, text=True
        )
    assert proc.returncode == 1, proc.stderr
    assert proc.stderr == "muacp: error: cannot write the output (No space left on device)\n"


def test_sigterm_while_the_run_folder_is_written_leaves_nothing(tmp_path):
    import subprocess
    import sys

    code = (
        "import os, signal, sys\n"
        "from muacp import records\n"
        "from muacp.cli import main\n"
        "save = records.save_frames\n"
        "def killed(frames, path):\n"
        "    save(frames, path)\n"
        "    os.kill(os.getpid(), signal.SIGTERM)\n"
        "records.save_frames = killed\n"
        "sys.exit(main(['run', 'lane_change_3', '--steps', '2', '--quiet', '--no-figures',\n"
        "                '--no-criticality', '--out', 'out']))\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=300
    )
    assert proc.returncode == 143, proc.stderr
    assert proc.stderr.strip().endswith("muacp: interrupted")
    assert list(tmp_path.iterdir()) == []  # no staging folder, no half-written run


def test_experiment_out_on_a_nearly_full_disk_is_refused_before_any_episode(
    tmp_path, monkeypatch, capsys
):
    import shutil

    from muacp.experiments.running import jobs, outputs

    def refuse(*args, **kw):
        raise AssertionError("an episode ran before checking --out")

    monkeypatch.setattr(jobs, "run_job", refuse)
    usage = shutil.disk_usage(tmp_path)
    monkeypatch.setattr(outputs.shutil, "disk_usage", lambda p: usage._replace(free=2**20))
    args = ["experiment", "table1", "--runs", "1", "--steps", "2", "--quiet"]
    assert main([*args, "--out", str(tmp_path / "exp")]) == 2
    assert "1 MiB free, a run needs at least 64 MiB" in _one_error(capsys)
    assert list(tmp_path.iterdir()) == []
