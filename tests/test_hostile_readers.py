"""Readers that trust nothing: a hostile run or experiment folder ends in one line naming
the file and what is wrong with it, before anything large is allocated or parsed."""

from __future__ import annotations

import io
import shutil
import zipfile
from dataclasses import replace

import numpy as np
import pytest

from muacp import records
from muacp.cli import main
from muacp.experiments.running.journal import read_manifest
from muacp.scenario import dump_scenario, load_scenario


@pytest.fixture(scope="module")
def source(tmp_path_factory):
    """A short run folder, to be copied and broken."""
    run = tmp_path_factory.mktemp("sources") / "run"
    args = ["run", "lane_change_3", "--steps", "2", "--quiet", "--no-criticality", "--out"]
    assert main([*args, str(run)]) == 0
    return run


def _npy(array: np.ndarray, shape: tuple[int, ...] | None = None) -> bytes:
    """A ``.npy`` of ``array``, its header claiming ``shape`` if given."""
    out = io.BytesIO()
    header = {"descr": np.lib.format.dtype_to_descr(array.dtype), "fortran_order": False}
    np.lib.format.write_array_header_1_0(out, {**header, "shape": shape or array.shape})
    out.write(array.tobytes())
    return out.getvalue()


def _member(path, name: str, data: bytes) -> None:
    """``path`` (an npz) with member ``name`` replaced by ``data``."""
    with zipfile.ZipFile(path) as old:
        members = {i.filename: old.read(i) for i in old.infolist()}
    members[name] = data
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as new:
        for key, value in members.items():
            new.writestr(key, value)


def _huge_header(path):  # a few KB whose header claims 298 GiB
    _member(path, "states.npy", _npy(np.zeros(8), (10_000_000_000, 4)))


def _zeros(path):
    path.write_bytes(bytes(42_000))


def _objects(path):
    out = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        out, {"descr": "|O", "fortran_order": False, "shape": (1,)}
    )
    _member(path, "states.npy", out.getvalue() + b"\x80\x04N.")


def _nan_states(path):
    data = dict(np.load(path))
    data["states"] = np.full_like(data["states"], np.nan)
    np.savez(path, **data)


def _other_ids(path):
    scenario = load_scenario(path)
    renamed = [replace(v, id=f"x{k}") for k, v in enumerate(scenario.vehicles)]
    path.write_text(dump_scenario(replace(scenario, vehicles=tuple(renamed))))


DEEP = "[" * 100_000 + "]" * 100_000
CASES = [
    ("animate", "episode.npz", _huge_header, "claims 320000000000 bytes"),
    ("export", "episode.npz", _huge_header, "claims 320000000000 bytes"),
    ("animate", "episode.npz", _zeros, "not a zip archive of arrays"),
    ("animate", "episode.npz", _objects, "holds Python objects"),
    ("animate", "episode.npz", _nan_states, "states holds values that are not finite"),
    ("export", "scenario.yaml", _other_ids, "name different vehicles"),
    ("report", "result.json", lambda p: p.write_text(DEEP), "nested deeper than 64"),
]


@pytest.mark.parametrize(("command", "name", "damage", "says"), CASES)
def test_a_hostile_file_is_one_line_naming_it(
    tmp_path, capsys, source, command, name, damage, says
):
    folder = tmp_path / "run"
    shutil.copytree(source, folder)
    damage(folder / name)
    before = sorted(p.name for p in folder.iterdir())
    args = [command, "commonroad", str(folder)] if command == "export" else [command, str(folder)]
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("muacp: error: ") and "\n" not in err, err
    assert name in err and says in err, err
    assert sorted(p.name for p in folder.iterdir()) == before  # nothing written


def test_an_honest_episode_still_loads(source):
    frames = records.load_frames(source / "episode.npz")
    assert frames.states.shape[0] == 3


def test_json_depth_is_refused_before_parsing_and_strings_do_not_count():
    parse_json, MAX_JSON_DEPTH = records.parse_json, records.MAX_JSON_DEPTH  # noqa: N806
    assert parse_json("[" * MAX_JSON_DEPTH + "]" * MAX_JSON_DEPTH, "x") is not None
    assert parse_json('{"a": "[[[[' + "[" * 100 + '\\"]"}', "x") == {"a": "[[[[" + "[" * 100 + '"]'}
    with pytest.raises(ValueError, match="^x: JSON nested deeper than 64 levels$"):
        parse_json("[" * (MAX_JSON_DEPTH + 1) + "]" * (MAX_JSON_DEPTH + 1), "x")


def test_a_deep_experiment_manifest_is_refused_by_resume(tmp_path):
    (tmp_path / "experiment.json").write_text(DEEP)
    with pytest.raises(ValueError, match="nested deeper"):
        read_manifest(tmp_path)


def _figure_cases(folder):
    """A run folder with hostile figures; the names and what the page must say of each."""
    (folder / "leak.png").symlink_to("/etc/hostname")  # not a figure muacp writes
    (folder / "trajectories.png").unlink(missing_ok=True)
    (folder / "trajectories.png").symlink_to("/etc/hostname")
    with open(folder / "profiles.png", "wb") as fh:  # sparse: no disk used
        fh.truncate(2**31)
    (folder / "comparison.png").write_text("<script>alert(1)</script>")
    return {
        "trajectories.png": "trajectories.png not embedded: a symbolic link.",
        "profiles.png": "profiles.png not embedded: larger than 64 MiB.",
        "comparison.png": "comparison.png not embedded: not a PNG file.",
    }


def test_report_embeds_only_muacps_own_figures_and_never_a_link(tmp_path, source):
    from muacp.experiments.reporting.report import build_report

    folder = tmp_path / "run"
    shutil.copytree(source, folder)
    says = _figure_cases(folder)
    png = b"\x89PNG\r\n\x1a\n" + bytes(20)
    (folder / "detections.png").write_bytes(png)
    page = build_report(folder)
    assert "leak.png" not in page and "alert(1)" not in page
    for line in says.values():
        assert line in page
    assert page.count("data:image/png;base64,") == 1  # detections.png only
