"""The ecosystem's habits: a licence matching pyproject's, a citation file, the PEP 561
marker shipped as package data, logging options on the command line."""

from __future__ import annotations

import tomllib
from pathlib import Path

import yaml

from muacp.cli import configure_logging, main

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())


def test_licence_file_matches_pyproject():
    assert PYPROJECT["project"]["license"] == "MIT"
    text = (ROOT / "LICENSE").read_text()
    assert text.startswith("MIT License") and "WITHOUT WARRANTY OF ANY KIND" in text


def test_citation_cites_the_paper_and_the_software():
    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    assert cff["cff-version"] == "1.2.0" and cff["type"] == "software"
    assert cff["version"] == PYPROJECT["project"]["version"]
    assert cff["license"] == PYPROJECT["project"]["license"]
    paper = cff["preferred-citation"]
    assert paper["title"] == "Multi-Uncertainty Aware Autonomous Cooperative Planning"
    assert paper["year"] == 2024 and "IROS" in paper["collection-title"]
    assert [a["family-names"] for a in paper["authors"]][:2] == ["Zhang", "Li"]


def test_py_typed_ships_as_package_data():
    assert (ROOT / "src" / "muacp" / "py.typed").is_file()
    assert "py.typed" in PYPROJECT["tool"]["setuptools"]["package-data"]["muacp"]


def test_verbose_logs_and_quiet_silences(tmp_path, capsys):
    args = ["run", "lane_change_3", "--steps", "2", "--no-figures", "--no-criticality"]
    assert main([*args, "-v", "--out", str(tmp_path / "a")]) == 0
    err = capsys.readouterr().err
    assert "muacp: INFO: run lane_change_3: method muacp, simulator 2d, 2 steps" in err
    assert main([*args, "--out", str(tmp_path / "b")]) == 0
    assert "INFO" not in capsys.readouterr().err  # warnings only by default
    assert main([*args, "-q", "--progress", "--out", str(tmp_path / "c")]) == 0
    captured = capsys.readouterr()
    assert captured.err == ""  # no progress bar, no log: quiet
    assert "wrote" in captured.out  # the command's own result is still printed
    assert main(["scenarios", "-vv"]) == 0  # every subcommand takes them


def test_quiet_keeps_warnings(capsys):
    """``-q``: warnings and errors only, as its help says (a compiler failure is a warning)."""
    import logging

    configure_logging(0, quiet=True)
    logging.getLogger("muacp.planning.compiled").warning("no C compiler")
    logging.getLogger("muacp.planning.compiled").info("compiled")
    assert capsys.readouterr().err == "muacp: WARNING: no C compiler\n"
    configure_logging()


def test_logging_levels():
    import logging

    assert configure_logging() == logging.WARNING
    assert configure_logging(1) == logging.INFO
    assert configure_logging(5) == logging.DEBUG
    assert configure_logging(2, quiet=True) == logging.WARNING
    handlers = [h for h in logging.getLogger("muacp").handlers if getattr(h, "muacp_cli", 0)]
    assert len(handlers) == 1  # replaced, never stacked
    configure_logging()
