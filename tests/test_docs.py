"""The documentation works as written: every code block of the README and the user guide
marked to run (an HTML comment ``<!-- run -->``, or ``<!-- run: needs MODULE ... -->`` for
one that needs an optional package, on the line before the block) runs, each in a fresh
folder; the README is a front door (the two commands first, as CI runs them; at most about
400 lines); the product carries no development history; and the site builds with
``mkdocs build --strict`` where MkDocs is installed (the ``docs`` extra)."""

from __future__ import annotations

import importlib.util
import os
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
GUIDE = sorted((ROOT / "docs" / "guide").glob("*.md")) + [ROOT / "docs" / "index.md"]
MARK = re.compile(r"^<!-- run(?::\s*needs\s+(?P<needs>[\w .]+?))?\s*-->\n```(?P<lang>\w+)\n", re.M)


@dataclass(frozen=True)
class Block:
    """A code block marked to run: its page, line, language, code and needed modules."""

    page: Path
    line: int
    lang: str
    code: str
    needs: tuple[str, ...]

    @property
    def name(self) -> str:
        return f"{self.page.relative_to(ROOT)}:{self.line}"


def marked_blocks(page: Path) -> list[Block]:
    """The blocks of ``page`` marked to run, in page order."""
    text = page.read_text()
    blocks = []
    for m in MARK.finditer(text):
        end = text.index("\n```", m.end() - 1)
        needs = tuple((m.group("needs") or "").split())
        line = text.count("\n", 0, m.start()) + 2
        blocks.append(Block(page, line, m.group("lang"), text[m.end() : end + 1], needs))
    return blocks


BLOCKS = [b for page in [README, *GUIDE] for b in marked_blocks(page)]


def _block_after(page: Path, heading: str) -> str:
    """The code of the first marked block after the text ``heading`` of ``page``."""
    start = page.read_text().index(heading)
    line = page.read_text().count("\n", 0, start) + 1
    return next(b.code for b in marked_blocks(page) if b.line > line)


def _run_python(code: str, name: str) -> dict:
    names: dict = {"__name__": "__docs__"}
    exec(compile(code, name, "exec"), names)
    return names


def _run_bash(code: str) -> subprocess.CompletedProcess:
    shell = f'muacp() {{ "{sys.executable}" -m muacp.cli "$@"; }}\nset -euo pipefail\n{code}'
    env = os.environ | {"MPLBACKEND": "Agg"}
    return subprocess.run(
        ["bash", "-c", shell], capture_output=True, text=True, env=env, timeout=600
    )


def _load_yaml(code: str):
    from muacp.scenario import parse_yaml, scenario_from_dict

    data = parse_yaml(code)  # as muacp reads a scenario file (YAML 1.2 numbers)
    return scenario_from_dict({"name": "docs", **data})


def test_the_guide_has_blocks_marked_to_run_in_each_language():
    assert {b.lang for b in BLOCKS} >= {"bash", "python", "yaml"}
    assert len({b.page for b in BLOCKS}) >= 4


@pytest.mark.slow
@pytest.mark.parametrize("block", BLOCKS, ids=[b.name for b in BLOCKS])
def test_marked_block_runs_as_written(block, tmp_path, monkeypatch):
    for module in block.needs:
        pytest.importorskip(module)
    monkeypatch.chdir(tmp_path)
    if block.lang == "python":
        names = _run_python(block.code, block.name)
        env = names.get("env")
        if hasattr(env, "close"):
            env.close()
    elif block.lang == "bash":
        done = _run_bash(block.code)
        assert done.returncode == 0, f"{block.name}:\n{done.stdout[-2000:]}\n{done.stderr[-2000:]}"
    elif block.lang == "yaml":
        _load_yaml(block.code)
    else:
        pytest.fail(f"{block.name}: no runner for ```{block.lang}")


def test_python_api_example_gives_what_the_page_says(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    page = ROOT / "docs" / "guide" / "python-api.md"
    names = _run_python(_block_after(page, "Build a scenario in code"), "python-api.md")
    metrics = names["metrics"]
    assert metrics.success and metrics.collision is False
    assert 2.0 < metrics.formation_time < 5.0 and metrics.min_gap > 5.0
    assert [v.target_lane for v in metrics.vehicles] == [0, 0, 0]
    assert names["episode"].states().shape == (101, 3, 4)
    assert (tmp_path / "runs" / "my_merge" / "result.json").is_file()
    assert capsys.readouterr().out.splitlines()[0].startswith("True ")


def test_gymnasium_example_gives_what_the_page_says():
    pytest.importorskip("highway_env")
    page = ROOT / "docs" / "guide" / "simulators.md"
    names = _run_python(_block_after(page, "**As a gymnasium environment.**"), "gymnasium")
    assert names["terminated"] is False and set(names["info"]["rewards"]) == {
        "progress",
        "lane",
        "collision",
        "off_road",
    }
    names["env"].close()


def test_pettingzoo_example_gives_what_the_page_says():
    pytest.importorskip("highway_env")
    pytest.importorskip("pettingzoo")
    page = ROOT / "docs" / "guide" / "simulators.md"
    names = _run_python(_block_after(page, "**As a PettingZoo environment.**"), "pettingzoo")
    assert set(names["rewards"]) == {"lv", "fv1", "fv2"} == set(names["observations"])
    assert not any(names["terminations"].values())
    names["env"].close()


def test_human_driver_example_loads_as_the_page_says():
    page = ROOT / "docs" / "guide" / "scenario-format.md"
    sc = _load_yaml(_block_after(page, "## Human drivers, sensors that fail"))
    assert [h.id for h in sc.humans] == ["h1"] and sc.humans[0].driver.politeness == 0
    assert sc.traffic.density == 20 and sc.perception.failures.anonymous


def test_readme_opens_with_the_two_commands_as_ci_runs_them():
    ci = (ROOT / ".ci" / "run").read_text()
    test_command = 'pip install -e ".[test]" && python -m pytest -q'
    assert test_command in ci.splitlines()
    blocks = re.findall(r"```bash\n(.*?)\n```", README.read_text(), re.S)[:2]
    assert blocks == [
        "pip install -e . && muacp run lane_change_3 --animate --report",
        test_command,
    ]
    assert len(README.read_text().splitlines()) <= 400


HISTORY = re.compile(r"session ?[0-9]|issue ?[0-9]", re.I)


def _product_text_files():
    for top in ("README.md", "docs", "src", "tests", "benchmarks"):
        path = ROOT / top
        for f in [path] if path.is_file() else sorted(path.rglob("*")):
            if f.is_file() and f.suffix in {".md", ".py", ".yaml", ".yml", ".txt", ".csv", ".sh"}:
                yield f


def test_no_development_history_in_the_product():
    """Development rounds and tracker numbers belong in CHANGELOG.md, not in the docs, the
    code, the tests or file names."""
    found = [
        f"{f.relative_to(ROOT)}: {m.group(0)!r}"
        for f in _product_text_files()
        for m in [HISTORY.search(str(f.relative_to(ROOT))) or HISTORY.search(f.read_text())]
        if m
    ]
    assert found == []


def test_every_relative_link_of_the_docs_leads_to_a_file():
    """Every relative link of the README and the docs pages points at a file that exists."""
    missing = []
    for page in [README, *(ROOT / "docs").rglob("*.md")]:
        for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", page.read_text()):
            if "://" in target or target.startswith("mailto:"):
                continue
            if not (page.parent / target).exists():
                missing.append(f"{page.relative_to(ROOT)} -> {target}")
    assert missing == []


_MKDOCS = all(importlib.util.find_spec(m) for m in ("mkdocs", "material", "mkdocstrings"))


@pytest.mark.slow
@pytest.mark.skipif(not _MKDOCS, reason="needs the docs extra: pip install -e '.[docs]'")
def test_the_site_builds_with_warnings_as_errors(tmp_path):
    env = os.environ | {"PYTHONPATH": os.pathsep.join([str(ROOT / "src"), str(ROOT)])}
    env["NO_MKDOCS_2_WARNING"] = "1"
    done = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "-d", str(tmp_path / "site")],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env=env,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr[-4000:]
    assert (tmp_path / "site" / "results" / "margins" / "index.html").is_file()
