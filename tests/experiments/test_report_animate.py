"""Outputs for people: the episode file, the animation, the self-contained HTML report."""

from __future__ import annotations

import re
from dataclasses import replace

import pytest
import yaml
from PIL import Image
from tests.experiments.scripted import platoon, scripted, straight
from tests.helpers import random_scenario

from muacp.cli import main
from muacp.experiments.measures.metrics import episode_metrics
from muacp.experiments.reporting.report import build_report
from muacp.records import load_frames
from muacp.scenario import bundled_names, dump_scenario, load_scenario, scenario_from_dict
from muacp.visualization.animation import frame_steps


@pytest.mark.parametrize("seed", [1, 2])
def test_scenario_dump_round_trips(seed):
    for sc in [load_scenario(n) for n in bundled_names()] + [random_scenario(seed)]:
        assert scenario_from_dict(yaml.safe_load(dump_scenario(sc))) == sc


def test_run_animate_report(tmp_path, capsys):
    out = tmp_path / "run"
    args = ["run", "occlusion_3", "--steps", "12", "--animate", "--report", "--quiet"]
    assert main([*args, "--out", str(out)]) == 0
    for name in ("scenario.yaml", "versions.json", "episode.npz", "animation.gif", "report.html"):
        assert (out / name).is_file(), name
    gif = Image.open(out / "animation.gif")
    assert gif.n_frames == len(frame_steps(12, 2)) == 7  # steps 0, 2, ..., 12
    page = (out / "report.html").read_text()
    sources = re.findall(r'src="([^"]*)"', page)
    assert sources and all(s.startswith("data:image/") for s in sources)
    assert "animation.gif" in page and "trajectories.png" in page
    assert not re.search(r'(href|src)="(?!data:)', page)  # no file or URL the page needs
    assert not re.search(r"url\(", page)
    assert "occlusion_3" in page and "casadi" in page  # scenario and versions
    frames = load_frames(out / "episode.npz")
    assert frames.states.shape == (13, 3, 4) and frames.steps == 12
    assert frames.detections.shape[1] == 9 and len(frames.detection_ids) == len(frames.detections)


def test_report_of_an_experiment(tmp_path):
    out = tmp_path / "t1"
    assert (
        main(["experiment", "table1", "--runs", "1", "--steps", "4", "--quiet", "--out", str(out)])
        == 0
    )
    assert (out / "scenarios" / "table1_3.yaml").is_file()
    page = build_report(out)
    assert "<h2>Table I</h2>" in page and "Runs (6)" in page
    assert page.count("<tr>") >= 1 + 6 + 1 + 6  # Table I rows, runs rows (with headers)
    assert not re.search(r'(href|src)="(?!data:)', page)


def test_animate_and_report_refuse_other_folders(tmp_path, capsys):
    assert main(["animate", str(tmp_path)]) == 2
    assert "not a muacp run folder" in capsys.readouterr().err
    assert main(["report", str(tmp_path / "nope")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("muacp: error: DIR:") and "\n" not in err


def test_report_of_a_failed_run_names_its_reasons(tmp_path):
    """A result.json with a 0.06 s final headway (tests/experiments/scripted.py)."""
    xs = (100.0, 94.24, 88.48)
    metrics = episode_metrics(scripted(platoon(xs), straight(xs, 21.0), ("f1", "f2")))
    (tmp_path / "result.json").write_text(metrics.to_json())
    page = build_report(tmp_path)
    assert "<title>test [scripted]: FAILURE (headway)</title>" in page
    assert "<th>failure_reasons</th>" in page and "<td>headway</td>" in page
    assert "<th>final_min_headway</th>" in page and "<th>formation_time</th>" in page


@pytest.fixture(scope="module")
def folders(tmp_path_factory):
    """A short run folder and a tiny Table I folder, to be copied and broken."""
    root = tmp_path_factory.mktemp("sources")
    run, t1 = root / "run", root / "t1"
    quiet = ["--steps", "2", "--quiet", "--out"]
    assert main(["run", "lane_change_3", "--no-figures", *quiet, str(run)]) == 0
    assert main(["experiment", "table1", "--runs", "1", *quiet, str(t1)]) == 0
    return {"run": run, "t1": t1}


def _other_vehicles(path):
    scenario = load_scenario(path)
    fewer = replace(scenario, vehicles=scenario.vehicles[:2])
    path.write_text(dump_scenario(fewer))


def _truncate(path):
    path.write_bytes(path.read_bytes()[:-200])


def _shapes(path):
    import numpy as np

    data = dict(np.load(path))
    data["states"] = data["states"][:-1]  # one state short of the controls
    np.savez(path, **data)


BROKEN = [
    ("report", "run", "result.json", lambda p: p.write_text("[1, 2, 3]")),
    ("report", "run", "result.json", lambda p: p.write_text('{"vehicles": 5}')),
    ("report", "run", "result.json", lambda p: p.write_text('{"solve_time_ms": [1]}')),
    ("report", "run", "result.json", lambda p: p.write_text('{"failure_reasons": 3}')),
    ("report", "run", "versions.json", lambda p: p.write_text("[1]")),
    ("report", "t1", "table1.md", lambda p: p.write_text("")),
    ("report", "t1", "table1.csv", lambda p: p.write_text("")),
    ("report", "t1", "runs.csv", lambda p: p.write_text(p.read_text() + "1,2\n")),
    ("report", "t1", "runs.csv", lambda p: p.write_text("")),
    ("report", "t1", "versions.json", lambda p: p.write_text('"x"')),
    ("animate", "run", "episode.npz", _truncate),
    ("animate", "run", "episode.npz", _shapes),
    ("animate", "run", "scenario.yaml", lambda p: p.write_text("name: [")),
    ("animate", "run", "scenario.yaml", _other_vehicles),
]


@pytest.mark.parametrize("case", BROKEN)
def test_a_corrupted_file_is_one_line_naming_it(tmp_path, capsys, folders, case):
    import shutil

    command, source, name, damage = case
    folder = tmp_path / source
    shutil.copytree(folders[source], folder)
    damage(folder / name)
    before = sorted(p.name for p in folder.iterdir())
    assert main([command, str(folder)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("muacp: error: ") and "\n" not in err
    assert name in err, err
    assert sorted(p.name for p in folder.iterdir()) == before  # nothing written


def test_report_of_an_unfinished_experiment_says_how_to_finish_it(tmp_path, capsys):
    (tmp_path / "experiment.json").write_text('{"definition": {"kind": "table1"}}')
    (tmp_path / "runs.jsonl").write_text("")
    assert main(["report", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.endswith(f"finish it with: muacp experiment --resume {tmp_path}")
