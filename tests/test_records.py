"""The run folder on disk: ``episode.npz`` round trip with margins and status flags, and
loading errors that name the file."""

from __future__ import annotations

import json
from dataclasses import fields, replace

import numpy as np
import pytest

from muacp.experiments.running.outputs import write_run
from muacp.experiments.running.run import run_episode
from muacp.records import (
    EPISODE,
    RECORDED_SINCE,
    RESULT,
    SCENARIO,
    TRAJECTORY,
    TRAJECTORY_COLUMNS,
    EpisodeFrames,
    RunFolder,
    episode_frames,
    json_text,
    load_frames,
    read_csv_rows,
    save_frames,
    trajectory_rows,
)
from muacp.scenario import load_scenario


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """A short noisy Table I episode, its metrics and its run folder."""
    sc = replace(load_scenario("table1_3"), steps=6)
    episode, metrics = run_episode(sc, seed=4)
    out = tmp_path_factory.mktemp("records") / "run"
    write_run(episode, metrics, out, figures=False)
    return episode, metrics, out


def _equal(a: EpisodeFrames, b: EpisodeFrames) -> None:
    for f in fields(EpisodeFrames):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, np.ndarray):
            np.testing.assert_array_equal(x, y, err_msg=f.name)
        else:
            assert x == y, f.name


def test_episode_file_holds_the_episode(tmp_path, run):
    episode, _, _ = run
    frames = episode_frames(episode)
    np.testing.assert_array_equal(frames.states, episode.states())
    rec = episode.records[3]
    k = 1
    dets = frames.detections[(frames.detections[:, 0] == 3) & (frames.detections[:, 1] == k)]
    assert len(dets) == len(rec.vehicles[k].detections)
    np.testing.assert_allclose(dets[0, 2:6], rec.vehicles[k].detections[0].state)
    np.testing.assert_allclose(frames.plans[3, k], rec.vehicles[k].output.trajectory)
    bad = tmp_path / "bad.npz"
    np.savez(bad, states=np.zeros(3))
    with pytest.raises(ValueError, match="not a muacp episode file"):
        load_frames(bad)


def test_recorded_margins_and_flags_are_the_planners(run):
    episode, _, _ = run
    frames = episode_frames(episode)
    assert len(frames.margins) > 0
    for t, record in enumerate(episode.records):
        for k, v in enumerate(record.vehicles):
            assert frames.margins_at(t, k) == pytest.approx(v.output.margins)
            assert frames.fallback[t, k] == v.output.status.fallback
            assert frames.soft[t, k] == v.output.status.soft
            assert frames.backup[t, k] == v.output.backup
            assert frames.status[t, k] == str(v.output.status)


def test_episode_file_round_trips(tmp_path, run):
    episode, _, _ = run
    frames = episode_frames(episode)
    save_frames(frames, tmp_path / EPISODE)
    _equal(load_frames(tmp_path / EPISODE), frames)


def test_truncated_or_corrupted_episode_file_is_refused_by_name(tmp_path, run):
    _, _, out = run
    data = (out / EPISODE).read_bytes()
    cut = tmp_path / "cut.npz"
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(ValueError, match="cut.npz"):
        load_frames(cut)
    garbled = tmp_path / "garbled.npz"
    garbled.write_bytes(data[:200] + bytes(len(data) - 200))
    with pytest.raises(ValueError, match="garbled.npz"):
        load_frames(garbled)
    with pytest.raises(ValueError, match="missing.npz"):
        load_frames(tmp_path / "missing.npz")


def test_episode_file_without_margins_is_refused(tmp_path, run):
    frames = episode_frames(run[0])
    old = {
        f.name: getattr(frames, f.name)
        for f in fields(EpisodeFrames)
        if f.name not in RECORDED_SINCE
    }
    np.savez_compressed(tmp_path / "old.npz", **old)
    with pytest.raises(ValueError, match=r"old\.npz: an episode file from an older muacp"):
        load_frames(tmp_path / "old.npz")


def test_run_folder_reads_what_the_run_wrote(run):
    _, metrics, out = run
    folder = RunFolder.open(out, require=(RESULT, SCENARIO, EPISODE, TRAJECTORY))
    assert folder.result() == json.loads(metrics.to_json())
    assert folder.scenario().name == "table1_3" and folder.scenario().steps == 6
    assert folder.frames().steps == 6 and folder.compare() == []
    assert "numpy" in folder.versions()
    rows = folder.trajectory()
    assert list(rows[0]) == list(TRAJECTORY_COLUMNS) and len(rows) == 3 * 6 + 3


def test_run_folder_errors_name_the_file(tmp_path):
    with pytest.raises(ValueError, match="has no result.json"):
        RunFolder.open(tmp_path)
    (tmp_path / RESULT).write_text('{"scenario": "x", ')
    with pytest.raises(ValueError, match="result.json: not a readable JSON file"):
        RunFolder.open(tmp_path).result()
    (tmp_path / TRAJECTORY).write_text("a,b\n1,2\n")
    with pytest.raises(ValueError, match="trajectory.csv: not a muacp trajectory file"):
        RunFolder(tmp_path).trajectory()


def _strict(text: str):
    """JSON that a strict parser accepts (no NaN, Infinity)."""
    return json.loads(text, parse_constant=lambda c: pytest.fail(f"not strict JSON: {c}"))


def test_json_is_strict_nan_and_infinity_become_null(run):
    _, metrics, _ = run
    value = {"a": float("nan"), "b": [np.float64("inf"), 1.5, (2, np.int64(3))], "c": None}
    assert _strict(json_text(value)) == {"a": None, "b": [None, 1.5, [2, 3]], "c": None}
    broken = replace(metrics, rms_jerk=float("nan"), min_gap=float("-inf"))
    result = _strict(broken.to_json())
    assert result["rms_jerk"] is None and result["min_gap"] is None
    assert result["seed"] == metrics.seed


def test_ragged_or_empty_csv_is_refused_naming_the_file_and_line(tmp_path):
    path = tmp_path / "runs.csv"
    path.write_text("a,b\n1,2\n3\n")
    with pytest.raises(ValueError, match=r"runs\.csv: line 3 has 1 cells, the header 2"):
        read_csv_rows(path)
    path.write_text("")
    with pytest.raises(ValueError, match=r"runs\.csv: empty"):
        read_csv_rows(path)
    path.write_text("a,b\n1,2\n")
    assert read_csv_rows(path) == [{"a": "1", "b": "2"}]


def test_episode_file_whose_arrays_do_not_fit_is_refused(tmp_path, run):
    frames = episode_frames(run[0])
    bad = replace(frames, plans=frames.plans[:-1], states=frames.states[:-1])
    save_frames(bad, tmp_path / "short.npz")
    with pytest.raises(ValueError, match=r"short\.npz: states has shape"):
        load_frames(tmp_path / "short.npz")
    save_frames(replace(frames, plans=frames.plans[:-1]), tmp_path / "plans.npz")
    with pytest.raises(ValueError, match=r"plans\.npz: plans has shape"):
        load_frames(tmp_path / "plans.npz")


def test_trajectory_rows_have_step_time_units_and_traffic():
    """trajectory.csv: a row per vehicle and step 0 .. T with ``t = step dt``, the fleet's
    inputs and status, the traffic's states (``kind`` traffic, no input), the final states
    at step T; every state equals the episode's own ground truth."""
    sc = load_scenario("lane_change_3", {"steps": 3, "traffic.vehicles": 2})
    episode, _ = run_episode(sc, seed=1)
    rows = trajectory_rows(episode)
    fleet, traffic = episode.ids, episode.traffic_ids
    assert len(traffic) == 2
    assert len(rows) == 4 * (len(fleet) + len(traffic))
    assert [r["step"] for r in rows] == [k for k in range(4) for _ in fleet + traffic]
    assert all(r["t"] == pytest.approx(r["step"] * sc.dt) for r in rows)
    truth = {"fleet": episode.states(), "traffic": episode.traffic_states()}
    order = {"fleet": fleet, "traffic": traffic}
    for r in rows:
        z = truth[r["kind"]][r["step"], order[r["kind"]].index(r["id"])]
        assert [r["x"], r["y"], r["phi"], r["v"]] == pytest.approx(list(z))
        last = r["step"] == 3
        if r["kind"] == "fleet" and not last:
            assert r["status"] != "" and isinstance(r["a"], float) and r["solve_ms"] >= 0
        else:
            assert r["a"] == r["delta"] == r["solve_ms"] == ""
            assert r["status"] == ("final" if r["kind"] == "fleet" else "")
