"""The README's code runs as written: the Python API example and the gymnasium and PettingZoo
examples."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"


def _python_block(after: str) -> str:
    """The first ```python block after the line ``after`` in the README."""
    text = README.read_text()
    start = text.index(after)
    match = re.search(r"```python\n(.*?)```", text[start:], re.S)
    assert match is not None, f"no python block after {after!r}"
    return match.group(1)


def test_python_api_example_runs_as_written(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    names: dict = {}
    exec(compile(_python_block("## Python API"), "README.md", "exec"), names)
    metrics = names["metrics"]
    assert metrics.success and metrics.collision is False
    assert 2.0 < metrics.formation_time < 5.0 and metrics.min_gap > 5.0
    assert [v.target_lane for v in metrics.vehicles] == [0, 0, 0]
    assert names["episode"].states().shape == (101, 3, 4)
    assert (tmp_path / "runs" / "my_merge" / "result.json").is_file()
    printed = capsys.readouterr().out.splitlines()
    assert printed[0].startswith("True ")


def test_gymnasium_example_runs_as_written():
    pytest.importorskip("highway_env")
    names: dict = {}
    exec(compile(_python_block("**As a gymnasium environment.**"), "README.md", "exec"), names)
    assert names["terminated"] is False and set(names["info"]["rewards"]) == {
        "progress",
        "lane",
        "collision",
        "off_road",
    }
    names["env"].close()


def test_pettingzoo_example_runs_as_written():
    pytest.importorskip("highway_env")
    pytest.importorskip("pettingzoo")
    names: dict = {}
    exec(compile(_python_block("**As a PettingZoo environment.**"), "README.md", "exec"), names)
    assert set(names["rewards"]) == {"lv", "fv1", "fv2"} == set(names["observations"])
    assert not any(names["terminations"].values())
    names["env"].close()


def test_human_driver_example_loads_as_written():
    import yaml

    from muacp.scenario import scenario_from_dict

    text = README.read_text()
    start = text.index("### Human drivers, sensors that fail")
    block = re.search(r"```yaml\n(.*?)```", text[start:], re.S)
    assert block is not None
    sc = scenario_from_dict({"name": "readme", **yaml.safe_load(block.group(1))})
    assert [h.id for h in sc.humans] == ["h1"] and sc.humans[0].driver.politeness == 0
    assert sc.traffic.density == 20 and sc.perception.failures.anonymous
