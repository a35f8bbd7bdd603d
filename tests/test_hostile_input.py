"""Hostile input: every bad scenario, file or ``--set`` ends in one line
naming the field (exit code 2 from the CLI), never a traceback, a hang or a half-written
folder; accepted values are finite and plausible."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from muacp.cli import main
from muacp.config import MAX_STEPS, MAX_VEHICLES, Scenario
from muacp.models.checks import short_repr
from muacp.scenario import (
    MAX_BYTES,
    MAX_NODES,
    ScenarioError,
    apply_overrides,
    load_scenario,
    parse_override,
    read_yaml,
    scenario_from_dict,
    scenario_to_dict,
)

TWO = (
    "name: t\nvehicles:\n"
    "  - {id: lv, role: LV, lane: 0, x: 20.0, v: 15.0}\n"
    "  - {id: fv, role: FV, lane: 1, x: 0.0, v: 15.0}\n"
)


def _write(tmp_path: Path, text: str, name: str = "s.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def _refused(source, overrides=None) -> str:
    """The one-line message of a refused scenario."""
    with pytest.raises(ScenarioError) as info:
        load_scenario(source, overrides)
    message = str(info.value)
    assert "\n" not in message and len(message) < 400, message
    return message


def _cli_refuses(tmp_path: Path, capsys, monkeypatch, *args: str) -> str:
    """Run the CLI in ``tmp_path``: exit 2, one line on stderr, nothing written there."""
    monkeypatch.chdir(tmp_path)
    before = set(tmp_path.iterdir())
    assert main(list(args)) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("muacp: error: "), captured.err
    assert set(tmp_path.iterdir()) == before, "something was written"
    return lines[0].removeprefix("muacp: error: ")


# -- 1: names that become file names ------------------------------------------------------
@pytest.mark.parametrize(
    "bad", ["/tmp/victim", "a/b", "..", "a..b", "-x", ".hidden", "x" * 65, "$x^2$", "a b", ""]
)
@pytest.mark.parametrize("field", ["name", "vehicles.0.id", "vehicles.1.fleet"])
def test_names_are_identifiers(field, bad):
    where = {"name": "name", "vehicles.0.id": "vehicles[0].id"}.get(field, "vehicles[1].fleet")
    message = _refused("lane_change_3", {field: bad})
    assert message.startswith(f"{where}: must be 1-64 letters, digits"), message


def test_good_names_still_load():
    sc = load_scenario("lane_change_3", {"name": "my.run-2_b", "vehicles.1.id": "FV.1-a"})
    assert sc.name == "my.run-2_b" and sc.vehicles[1].id == "FV.1-a"


def test_run_with_a_path_as_name_writes_nothing(tmp_path, capsys, monkeypatch):
    victim = tmp_path / "victim"
    msg = _cli_refuses(
        tmp_path,
        capsys,
        monkeypatch,
        "run",
        "lane_change_3",
        "--steps",
        "3",
        "--set",
        f"name={victim}",
    )
    assert msg.startswith("name: ")


def test_table1_with_a_path_as_name_writes_nothing(tmp_path, capsys, monkeypatch):
    victim = tmp_path / "victim"
    args = ["experiment", "table1", "--runs", "1", "--steps", "10", "--quiet"]
    args += ["--set", f"name={victim}", "--out", str(tmp_path / "X")]
    assert _cli_refuses(tmp_path, capsys, monkeypatch, *args).startswith("name: ")


# -- 2: alias bombs, huge files, many vehicles --------------------------------------------
def _bomb(levels: int, width: int = 10) -> str:
    """A "billion laughs" list: ``width ** levels`` leaves from a few hundred bytes."""
    text = "[&a0 [" + ",".join(["1"] * width) + "]"
    for i in range(1, levels):
        text += f", &a{i} [" + ",".join([f"*a{i - 1}"] * width) + "]"
    return text + "]"


def test_an_alias_bomb_is_refused_quickly(tmp_path):
    path = _write(tmp_path, TWO + f"road: {{lanes: {_bomb(9)}}}\n")
    start = time.perf_counter()
    message = _refused(path)
    assert time.perf_counter() - start < 5.0
    assert message.startswith("scenario: bad YAML (line 5): more than")
    assert f"{MAX_NODES} nodes" in message
    with pytest.raises(ScenarioError, match=r"^--set road\.lanes: value is not valid YAML"):
        parse_override(f"road.lanes={_bomb(9)}")


def test_a_shared_value_below_the_limit_is_shown_short(tmp_path):
    """10^4 leaves (allowed): the message shows at most 80 characters of them."""
    message = _refused(_write(tmp_path, TWO + f"road: {{lanes: {_bomb(4)}}}\n"))
    assert message.startswith("road.lanes: must be an integer, got [") and len(message) < 140


def test_recursive_aliases_and_deep_nesting_are_refused(tmp_path):
    assert "inside the node it names" in _refused(_write(tmp_path, TWO + "tested: &r [*r]\n"))
    deep = TWO + "description: " + "[" * 5000 + "]" * 5000 + "\n"
    assert "nested deeper than 64 levels" in _refused(_write(tmp_path, deep))


def test_a_file_above_the_size_limit_is_refused_unread(tmp_path):
    path = _write(tmp_path, TWO + "description: " + "x" * MAX_BYTES + "\n")
    assert _refused(path) == f"scenario: {str(path)!r} is larger than {MAX_BYTES} bytes"
    path.write_text(TWO + "description: " + "x" * (MAX_BYTES - len(TWO) - 20) + "\n")
    assert load_scenario(path).name == "t"


def test_a_large_vehicle_list_is_refused_before_validation(tmp_path, monkeypatch):
    """A 1 MB list of 20000 vehicles: refused by the YAML node cap while it is read, so the
    (pairwise) validation of the vehicles never starts (checked by making it fail, not by
    a wall-clock bound, which a loaded machine breaks)."""
    import muacp.scenario

    def never(*args, **kwargs):
        raise AssertionError("the vehicles were validated")

    monkeypatch.setattr(muacp.scenario, "scenario_from_dict", never)
    rows = "".join(f"  - {{id: v{i}, role: FV, lane: 0, x: {i}, v: 1}}\n" for i in range(20000))
    text = ("name: big\nvehicles:\n" + rows)[: MAX_BYTES - 100]
    path = _write(tmp_path, text[: text.rfind("\n") + 1])
    assert f"more than {MAX_NODES} nodes" in _refused(path)


def test_vehicles_are_capped_and_the_cap_loads():
    rows = [{"id": "lv", "role": "LV", "lane": 0, "x": 5000.0, "v": 10.0}]
    rows += [{"id": f"f{i}", "role": "FV", "lane": 0, "x": 10.0 * i, "v": 10.0} for i in range(199)]
    doc = {"name": "cap", "road": {"lanes": 3}, "vehicles": rows}
    assert len(scenario_from_dict(doc).vehicles) == MAX_VEHICLES
    rows.append({"id": "extra", "role": "FV", "lane": 1, "x": -50.0, "v": 10.0})
    with pytest.raises(ScenarioError, match=rf"^vehicles: at most {MAX_VEHICLES} vehicles"):
        scenario_from_dict(doc)


def test_long_strings_are_cut_in_messages(tmp_path):
    message = _refused("lane_change_3", {"planner.model": "x" * 100_000})
    assert message.startswith("planner.model: must be") and len(message) <= 320


def test_short_repr_is_bounded_for_shared_structures():
    leaf: list = [1] * 10
    for _ in range(30):  # 10^30 leaves if expanded
        leaf = [leaf] * 10
    start = time.perf_counter()
    assert len(short_repr(leaf)) <= 80 and len(short_repr("y" * 10**6)) <= 80
    assert time.perf_counter() - start < 1.0


# -- 4 / 6 / 8 / 10: values that used to run, hang or end in a traceback ------------------
@pytest.mark.parametrize(
    ("override", "field"),
    [
        ("weights.q_z=[.nan,100,1,0.1]", "weights.q_z: must be 4 finite non-negative"),
        ("weights.road_slack=.inf", "weights.road_slack: must be a positive finite"),
        ("vehicles.0.geometry.length=.inf", "vehicles[0].geometry.length: must be a number"),
        ("vehicles.0.geometry.lf=.inf", "vehicles[0].geometry.lf: must be a number"),
        ("vehicles.0.geometry.width=40", "vehicles[0].geometry.width: must be a number"),
        ("dt=1e-300", "dt: must be a number in [0.001, 1] [s]"),
        ("dt=.inf", "dt: must be a number in [0.001, 1] [s], got inf"),
        ("dt=1000", "dt: must be a number in [0.001, 1] [s]"),
        ("solver.max_iter=1000000000000", "solver.max_iter: must be at most 10000"),
        ("tested=[]", "tested: must name at least one vehicle"),
        ("tested=[fv1,fv1]", "tested: 'fv1' is listed twice"),
        ("vehicles.0.id=$x^$", "vehicles[0].id: must be 1-64 letters"),
        ("steps=10000000", f"steps: must be an integer in [1, {MAX_STEPS}]"),
        ("planner.horizon=500", "planner.horizon: must be at most 200 [steps]"),
        ("road.lanes=1000000", "road.lanes: must be an integer in [1, 16]"),
        ("road.lane_width=.inf", "road.lane_width: must be a number in [1, 10] [m], got inf"),
        ("limits.a_max=.inf", "limits.a_max: must be a positive finite number"),
        ("limits.v_max=.inf", "limits.v_max: must be a positive finite number"),
        ("limits.v_max=150", "limits.v_max: must be at most 100 [m/s]"),
        ("limits.delta_max=.inf", "limits.delta_max: must be a positive finite number"),
        ("limits.delta_max=2", "limits.delta_max: must be below pi/2 [rad]"),
        ("perception.beams=1000000000", "perception.beams: must be an integer in [8, 10000]"),
        ("communication.sigma=[[0,1],[.nan,0.5]]", "communication.sigma: times must lie in"),
        ("traffic.vehicles=100000", "traffic.vehicles: must be an integer in [0, 200]"),
        ("vehicles.0.x=1" + "0" * 400, "vehicles[0].x: must be a finite number, got 1000"),
        ("formation.closing=yes please", "formation.closing: must be true or false"),
        ("solver.qp_warm_start=2", "solver.qp_warm_start: must be true or false"),
    ],
)
def test_implausible_values_exit_2_naming_the_field(tmp_path, capsys, monkeypatch, override, field):
    out = tmp_path / "out"
    args = ["run", "lane_change_3", "--steps", "3", "--quiet", "--set", override, "--out", str(out)]
    assert _cli_refuses(tmp_path, capsys, monkeypatch, *args).startswith(field)


def test_a_single_vehicle_scenario_is_refused_at_load(tmp_path, capsys, monkeypatch):
    path = _write(tmp_path, "name: one\nvehicles:\n  - {id: lv, role: LV, lane: 0, x: 0, v: 1}\n")
    msg = _cli_refuses(tmp_path, capsys, monkeypatch, "run", str(path), "--out", "o")
    assert msg.startswith("vehicles: a scenario needs at least two vehicles")


def test_the_steps_flag_is_bounded_too(tmp_path, capsys, monkeypatch):
    args = ["run", "lane_change_3", "--steps", str(MAX_STEPS + 1), "--out", "o"]
    assert _cli_refuses(tmp_path, capsys, monkeypatch, *args).startswith("steps: ")


def test_booleans_load_and_round_trip():
    sc = load_scenario("lane_change_3", {"formation.closing": False, "solver.qp_warm_start": True})
    assert sc.formation.closing is False and sc.solver.qp_warm_start is True
    assert scenario_from_dict(scenario_to_dict(sc)) == sc


@pytest.mark.parametrize(
    "text",
    [
        "name: a\nname: b\n" + TWO.removeprefix("name: t\n"),
        TWO + "road: {lanes: 3, lanes: 4}\n",
        TWO.replace("x: 20.0,", "x: 20.0, x: 30.0,"),
    ],
)
def test_duplicate_keys_are_refused(tmp_path, text):
    message = _refused(_write(tmp_path, text))
    assert message.startswith("scenario: bad YAML (line") and "duplicate key" in message


def test_duplicate_keys_in_a_set_value_are_refused():
    with pytest.raises(ScenarioError, match=r"^--set road: value is not valid YAML.*duplicate"):
        parse_override("road={a: 1, a: 2}")


def test_merge_keys_may_still_override_what_they_merge(tmp_path):
    text = TWO.replace("  - {id: fv, role: FV, lane: 1, x: 0.0, v: 15.0}\n", "")
    text += "  - &car {id: fv, role: FV, lane: 1, x: 0.0, v: 15.0}\n"
    text += "  - {<<: *car, id: fv2, x: -20.0}\n"
    sc = load_scenario(_write(tmp_path, text))
    assert [(v.id, v.x, v.lane) for v in sc.vehicles[1:]] == [("fv", 0.0, 1), ("fv2", -20.0, 1)]


def test_messages_name_the_right_field():
    assert _refused("lane_change_3", {"road.lanes": 0}).startswith("road.lanes: must be")
    assert _refused("lane_change_3", {"road.oncoming_lanes": 5}).startswith("road.oncoming")


# -- the lookup rule: a bundled name is the bundled scenario ------------------------------
def test_a_bundled_name_is_not_shadowed_by_the_working_directory(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "lane_change_3").mkdir()
    assert load_scenario("lane_change_3").name == "lane_change_3"
    (tmp_path / "lane_change_3").rmdir()
    _write(tmp_path, TWO.replace("name: t", "name: mine"), "lane_change_3")
    assert load_scenario("lane_change_3").name == "lane_change_3"
    assert load_scenario("./lane_change_3").name == "mine"
    assert load_scenario(Path("lane_change_3")).name == "mine"


def test_a_folder_named_like_a_bundled_scenario_does_not_break_run(tmp_path):
    (tmp_path / "lane_change_3").mkdir()
    proc = subprocess.run(
        [sys.executable, "-m", "muacp.cli", "run", "lane_change_3", "--steps", "2", "--quiet"]
        + ["--no-figures", "--out", "o"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "o" / "result.json").is_file()


# -- properties: any input ends in a scenario or one line ---------------------------------
SETTINGS = settings(
    max_examples=120,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
SOAK = settings(SETTINGS, max_examples=3000)

_scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(10**30), max_value=10**30),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=12),
    st.sampled_from(["LV", "FV", "A", "exact", "noise", "lidar", "fast", "ipopt", "..", "/x"]),
)
_values = st.recursive(
    _scalars,
    lambda inner: st.one_of(
        st.lists(inner, max_size=5), st.dictionaries(st.text(max_size=8), inner, max_size=4)
    ),
    max_leaves=12,
)


def _fields() -> list[str]:
    """Every dotted field of a bundled scenario, two levels deep, and some vehicle fields."""
    keys = {"vehicles.0.geometry.length", "vehicles.1.slot", "vehicles.2.target_lane"}
    for block, value in scenario_to_dict(load_scenario("two_way_6lane")).items():
        keys.add(block)
        if isinstance(value, dict):
            keys.update(f"{block}.{name}" for name in value)
    keys.update(f"vehicles.{i}.{k}" for i in range(3) for k in ("id", "fleet", "lane", "x", "v"))
    return sorted(keys)


_parts = st.sampled_from(["vehicles", "0", "1", "road", "lanes", "x", "\u00b2", "9" * 12])
_keys = st.one_of(
    st.sampled_from(_fields()),
    st.lists(_parts, min_size=1, max_size=4).map(".".join),
    st.text(max_size=20),
)


def _one_line_or_scenario(load) -> None:
    try:
        result = load()
    except ScenarioError as exc:
        message = str(exc)
        assert message and "\n" not in message and len(message) < 600, message
        return
    assert isinstance(result, Scenario)
    for value in _floats(scenario_to_dict(result)):
        assert math.isfinite(value)


def _floats(value):
    if isinstance(value, dict):
        for v in value.values():
            yield from _floats(v)
    elif isinstance(value, list):
        for v in value:
            yield from _floats(v)
    elif isinstance(value, float):
        yield value


def _overrides_property(pairs) -> None:
    def load():
        overrides = dict(parse_override(f"{k}={yaml.safe_dump(v)}") for k, v in pairs)
        return load_scenario("two_way_6lane", overrides)

    _one_line_or_scenario(load)


def _text_property(tmp_path, text) -> None:
    path = tmp_path / "fuzz.yaml"
    path.write_text(text, encoding="utf-8", errors="surrogatepass")
    _one_line_or_scenario(lambda: load_scenario(path))


def _document_property(doc) -> None:
    _one_line_or_scenario(lambda: scenario_from_dict(doc))


_pairs = st.lists(st.tuples(_keys, _values), min_size=1, max_size=4)
_set_text = st.text(max_size=60)
_yaml_text = st.one_of(
    st.text(max_size=200),
    st.builds(lambda d: yaml.safe_dump(d), _values),
    st.builds(
        lambda extra, v: TWO + f"{extra}: {yaml.safe_dump(v, default_flow_style=True)}",
        st.sampled_from(["road", "dt", "steps", "tested", "limits", "weights", "planner"]),
        _values,
    ),
    st.builds(lambda n: TWO + f"road: {{lanes: {_bomb(n)}}}\n", st.integers(1, 8)),
)
_docs = _values.map(
    lambda v: (
        {"name": "t", "vehicles": [v, {"id": "lv", "role": "LV", "lane": 0, "x": 0, "v": 1}]}
        if not isinstance(v, dict)
        else v
    )
)


@SETTINGS
@given(_pairs)
def test_property_any_set_override_loads_or_is_one_line(pairs):
    _overrides_property(pairs)


@SETTINGS
@given(_set_text)
def test_property_any_set_text_parses_or_is_one_line(text):
    try:
        key, _ = parse_override(text)
    except ScenarioError as exc:
        assert "\n" not in str(exc) and len(str(exc)) < 600
        return
    assert key and "=" in text


@SETTINGS
@given(_yaml_text)
def test_property_any_scenario_file_loads_or_is_one_line(tmp_path, text):
    _text_property(tmp_path, text)


@SETTINGS
@given(_docs)
def test_property_any_parsed_document_loads_or_is_one_line(doc):
    _document_property(doc)


@pytest.mark.slow
@SOAK
@given(_pairs)
def test_soak_set_overrides(pairs):
    _overrides_property(pairs)


@pytest.mark.slow
@SOAK
@given(_yaml_text)
def test_soak_scenario_files(tmp_path, text):
    _text_property(tmp_path, text)


@pytest.mark.slow
@SOAK
@given(_docs)
def test_soak_parsed_documents(doc):
    _document_property(doc)


def test_sweep_files_share_the_limits(tmp_path):
    path = _write(tmp_path, "name: a\nname: b\n")
    with pytest.raises(ScenarioError, match=r"^experiment: bad YAML \(line 2\): duplicate key"):
        read_yaml(path, what="experiment")
    assert apply_overrides({"vehicles": [1]}, {"vehicles.0": 2}) == {"vehicles": [2]}


@pytest.mark.parametrize("name", ["../escape", "a/b", "/abs", ".hidden", ""])
def test_a_sweep_name_is_an_identifier_not_a_path(tmp_path, monkeypatch, capsys, name):
    """The sweep's name names its default output folder runs/<name>-<timestamp>/: a path
    in it would write outside runs/ (as for scenario names)."""
    from muacp.experiments.studies.experiment import sweep_from_file

    path = tmp_path / "s.yaml"
    path.write_text(f"name: {json.dumps(name)}\nscenarios: [lane_change_3]\n")
    with pytest.raises(ScenarioError, match=r"^name: must be 1-64 letters"):
        sweep_from_file(path)
    monkeypatch.chdir(tmp_path)
    assert main(["experiment", str(path), "--quiet"]) == 2
    assert capsys.readouterr().err.startswith("muacp: error: name: must be")
    assert not (tmp_path / "runs").exists() and not (tmp_path.parent / "escape").exists()


# -- a grid's block and a dotted key inside it ----------------------------------------------
def test_overrides_never_alias_the_callers_values():
    block = {"v2v_burst": {"p_good_to_bad": 0.05, "p_bad_to_good": 0.2}}
    overrides = {"faults": block, "faults.v2v_burst.p_bad_to_good": 0.5}
    out = apply_overrides({"name": "x"}, overrides)
    assert out["faults"]["v2v_burst"]["p_bad_to_good"] == 0.5
    assert block == {"v2v_burst": {"p_good_to_bad": 0.05, "p_bad_to_good": 0.2}}


def test_a_sweep_records_the_block_its_file_gives(tmp_path):
    from muacp.experiments.studies.experiment import sweep_from_file, sweep_plan

    sweep = _write(
        tmp_path,
        "name: s\nscenarios: [lane_change_3]\nmethods: [muacp]\nruns: 1\ngrid:\n"
        "  faults:\n    - {v2v_burst: {p_good_to_bad: 0.05, p_bad_to_good: 0.2}}\n"
        "  faults.v2v_burst.p_bad_to_good: [0.5, 0.8]\n",
        "sweep.yaml",
    )
    config = sweep_from_file(sweep)
    plan = sweep_plan(config)
    block = {"v2v_burst": {"p_good_to_bad": 0.05, "p_bad_to_good": 0.2}}
    assert config.grid["faults"] == (block,)
    assert plan.definition["grid"]["faults"] == [block]
    points = [json.loads(dict(j.labels)["point"]) for j in plan.jobs]
    assert [p["faults"] for p in points] == [block, block]
    assert [p["faults.v2v_burst.p_bad_to_good"] for p in points] == [0.5, 0.8]


# -- YAML 1.2 core schema: no 1.1 readings ---------------------------------------------------
@pytest.mark.parametrize(
    ("line", "field"),
    [
        ("steps: 0x14", "steps"),  # hex: 20 in YAML 1.1
        ("steps: 010", "steps"),  # octal: 8 in YAML 1.1
        ("steps: 0o12", "steps"),
        ("steps: 1_000", "steps"),
        ("dt: 1:00", "dt"),  # sexagesimal: 60 in YAML 1.1
        ("formation: {closing: off}", "formation.closing"),  # false in YAML 1.1
        ("formation: {closing: yes}", "formation.closing"),
    ],
)
def test_yaml_1_1_readings_are_refused_by_field(tmp_path, line, field):
    message = _refused(_write(tmp_path, TWO + line + "\n"))
    assert message.startswith(f"{field}: "), message
    assert line.split(":", 1)[1].strip().strip("{}").split(":")[-1].strip() in message


def test_a_key_on_is_the_string_on(tmp_path):
    message = _refused(_write(tmp_path, TWO + "on: 1\n"))
    assert message.startswith("on: unknown key"), message


def test_core_schema_numbers_and_booleans_still_load(tmp_path):
    sc = load_scenario(_write(tmp_path, TWO + "steps: 20\ndt: 5e-2\nformation: {closing: false}\n"))
    assert (sc.steps, sc.dt, sc.formation.closing) == (20, 0.05, False)
    assert parse_override("x=-0")[1] == 0 and parse_override("x=.5")[1] == 0.5
    assert parse_override("x=on")[1] == "on" and parse_override("x=2001-12-14")[1] == "2001-12-14"


def test_a_sweeps_bundled_name_is_never_shadowed_by_a_file_beside_it(tmp_path):
    from muacp.experiments.studies.experiment import sweep_from_file

    _write(tmp_path, TWO.replace("name: t", "name: lane_change_3"), "lane_change_3")
    _write(tmp_path, TWO.replace("name: t", "name: mine"), "mine.yaml")
    sweep = _write(
        tmp_path,
        "name: s\nscenarios: [lane_change_3, mine.yaml]\nmethods: [muacp]\nruns: 1\n",
        "sweep.yaml",
    )
    config = sweep_from_file(sweep)
    assert config.scenarios == ("lane_change_3", str((tmp_path / "mine.yaml").resolve()))
