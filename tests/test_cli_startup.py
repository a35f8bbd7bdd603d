"""The command line answers at once: ``muacp --help`` and a bad scenario's one-line error
import none of the heavy modules (counted in a fresh interpreter, not timed)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

HEAVY = (
    "scipy",
    "matplotlib",
    "casadi",
    "shapely",
    "daqp",
    "tqdm",
    "PIL",
    "muacp.experiments.running.runner",
    "muacp.experiments.measures.tables",
    "muacp.experiments.studies.experiment",
    "muacp.experiments.studies.mixed",
    "muacp.experiments.studies.margins",
    "muacp.planning.factory",
    "muacp.simulation",
)
"""Modules (and their submodules) that the parser and a scenario's validation do not need."""

PROBE = """
import json, sys
from muacp.cli import main
try:
    code = main(sys.argv[1:])
except SystemExit as stop:
    code = stop.code
heavy = json.loads({heavy!r})
loaded = sorted(m for m in sys.modules if any(m == h or m.startswith(h + ".") for h in heavy))
print(json.dumps({{"code": code, "heavy": loaded, "numpy": "numpy" in sys.modules}}))
"""


def _imports(*argv: str) -> dict:
    """Exit code of ``muacp ARGV`` in a fresh interpreter, and which heavy modules it
    imported."""
    probe = PROBE.format(heavy=json.dumps(HEAVY))
    done = subprocess.run(
        [sys.executable, "-c", probe, *argv], capture_output=True, text=True, check=True
    )
    return json.loads(done.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize(
    "argv", [("--help",), ("run", "--help"), ("experiment", "--help"), ("bench", "--help")]
)
def test_help_imports_nothing_heavy(argv):
    seen = _imports(*argv)
    assert seen["code"] == 0
    assert seen["heavy"] == []
    assert not seen["numpy"]  # not even NumPy: the parser is plain argparse and constants


def test_a_bad_scenario_is_refused_before_the_heavy_imports(tmp_path: Path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: typo\nvehiclez: []\n")
    seen = _imports("run", str(bad))
    assert seen["code"] == 2
    assert seen["heavy"] == []


def test_the_help_shows_the_experiments_defaults():
    """The defaults the help prints are the experiments' own (moved, not copied)."""
    from muacp.cli import build_parser
    from muacp.config import SOLVERS
    from muacp.experiments.studies import experiment, margins, mixed
    from muacp.planning.factory import METHODS

    parser = build_parser()
    sub = parser._subparsers._group_actions[0].choices  # noqa: SLF001 - argparse internals
    run, exp = sub["run"], sub["experiment"]
    method = next(a for a in run._actions if a.dest == "method")
    solver = next(a for a in run._actions if a.dest == "solver")
    assert method.choices == sorted(METHODS)
    assert tuple(solver.choices) == SOLVERS
    text = exp.format_help()
    for name in mixed.SETTINGS:
        assert name in " ".join(text.split())
    assert f"default {margins.RUNS}" in text and f"default {mixed.RUNS}" in text
    runs = next(a for a in exp._actions if a.dest == "runs")
    with pytest.raises(SystemExit):
        exp.parse_args(["table1", "--runs", str(experiment.MAX_RUNS + 1)])
    assert runs.type(str(experiment.MAX_RUNS)) == experiment.MAX_RUNS
