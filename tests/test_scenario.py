"""The YAML scenario loader: bundled scenarios load, bad input names its field."""

from __future__ import annotations

import textwrap

import pytest

from muacp.config import formation_slots
from muacp.scenario import ScenarioError, bundled_names, load_scenario

GOOD = """
name: tiny
road: {lanes: 3, lane_width: 3.7}
vehicles:
  - {id: lv, role: LV, lane: 0, x: 20.0, v: 15.0}
  - {id: fv1, role: FV, lane: 1, x: 10.0, v: 15.0}
"""


def _write(tmp_path, text):
    path = tmp_path / "s.yaml"
    path.write_text(textwrap.dedent(text))
    return path


def test_bundled_scenarios_load():
    names = bundled_names()
    for required in (
        "lane_change_3",
        "lane_change_4",
        "lane_change_5",
        "lane_change_6",
        "two_way_6lane",
    ):
        assert required in names
    for name in names:
        sc = load_scenario(name)
        assert sc.name == name
        assert sc.limits.a_max == 4.0 and sc.weights.q_z == (1.0, 100.0, 1.0, 0.1)


def test_two_way_scenario_has_two_fleets_on_their_sides():
    sc = load_scenario("two_way_6lane")
    assert sc.road.centre_line == pytest.approx(11.1)
    fleets = {v.fleet for v in sc.vehicles}
    assert fleets == {"A", "B"}
    assert {sc.target_lane(v) for v in sc.vehicles if v.fleet == "A"} == {2}
    assert {sc.target_lane(v) for v in sc.vehicles if v.fleet == "B"} == {3}


def test_good_file_and_defaults(tmp_path):
    sc = load_scenario(_write(tmp_path, GOOD))
    assert sc.steps == 100 and sc.dt == 0.05 and sc.planner.horizon == 30
    assert sc.target_lane(sc.vehicle("fv1")) == 0
    assert formation_slots(sc) == {"fv1": 1}


def test_exponent_floats_are_numbers(tmp_path):
    # YAML 1.1 (PyYAML's default) reads 1e6 and 1.0e-6 as strings; scenarios take them as numbers
    text = GOOD + "weights: {road_slack: 1e6, margin_slack: 2.5E+5}\nsolver: {tol: 1.0e-7}\n"
    sc = load_scenario(_write(tmp_path, text))
    assert sc.weights.road_slack == 1.0e6 and sc.weights.margin_slack == 2.5e5
    assert sc.solver.tol == 1.0e-7
    with pytest.raises(ScenarioError, match=r"^weights.road_slack: must be a number, got '1e'$"):
        load_scenario(_write(tmp_path, GOOD + "weights: {road_slack: 1e}\n"))


def test_overrides_reach_nested_fields_and_list_entries(tmp_path):
    path = _write(tmp_path, GOOD)
    sc = load_scenario(
        path, {"planner.horizon": 40, "vehicles.1.x": 4.0, "communication.sigma": 0.5}
    )
    assert sc.planner.horizon == 40 and sc.vehicle("fv1").x == 4.0
    assert sc.communication.sigma.value(0.0) == 0.5
    with pytest.raises(ScenarioError, match=r"^vehicles.2.x: vehicles has 2 entries"):
        load_scenario(path, {"vehicles.2.x": 1.0})
    with pytest.raises(ScenarioError, match=r"^vehicles.0.id.a: vehicles.0.id is not a"):
        load_scenario(path, {"vehicles.0.id.a": 1})


def test_slots_follow_start_order_and_explicit_slots(tmp_path):
    sc = load_scenario(
        _write(tmp_path, GOOD + "  - {id: fv2, role: FV, lane: 2, x: 30.0, v: 15.0, slot: 2}\n")
    )
    assert formation_slots(sc) == {"fv1": 1, "fv2": 2}


@pytest.mark.parametrize(
    ("edit", "field"),
    [
        ("name: tiny\ncolour: red\n", "colour: unknown key"),
        ("road: {lanes: 3, lane_width: 3.7, kerb: 1}\n", "road.kerb: unknown key"),
        ("road: {lanes: three}\n", "road.lanes: must be an integer"),
        ("road: {lanes: 1}\n", "vehicles[1].lane"),
        ("steps: 0\n", "steps"),
        ("dt: -0.1\n", "dt"),
        ("limits: {a_max: -1}\n", "a_max"),
        ("weights: {q_z: [1, 2]}\n", "weights.q_z: must have 4 entries"),
        ("planner: {model: rk4}\n", "planner.model"),
        ("planner: {horizon: 2.5}\n", "planner.horizon"),
        ("planner: {check_steps: -1}\n", "planner.check_steps: must be an integer >= 0"),
        ("tested: [ghost]\n", "tested: unknown vehicle id"),
        ("perception: {model: noise, correlation_time: -1}\n", "perception.correlation_time"),
    ],
)
def test_bad_values_name_their_field(tmp_path, edit, field):
    text = GOOD
    key = edit.split(":")[0]
    lines = [ln for ln in text.splitlines() if not ln.startswith(f"{key}:")]
    path = _write(tmp_path, "\n".join(lines) + "\n" + edit)
    with pytest.raises(ScenarioError, match=field.replace("[", r"\[").replace("]", r"\]")):
        load_scenario(path)


@pytest.mark.parametrize(
    ("vehicles", "field"),
    [
        (
            "  - {id: lv, role: LV, lane: 0, x: 1.0, v: 1.0}\n"
            "  - {id: lv, role: FV, lane: 1, x: 0.0, v: 1.0}\n",
            "vehicles[1].id: duplicate",
        ),
        (
            "  - {id: a, role: LV, lane: 0, x: 1.0, v: 1.0}\n"
            "  - {id: b, role: LV, lane: 1, x: 0.0, v: 1.0}\n",
            "exactly one LV",
        ),
        ("  - {id: a, role: boss, lane: 0, x: 1.0, v: 1.0}\n", "vehicles[0].role"),
        ("  - {id: a, role: LV, lane: 0, x: 1.0}\n", "vehicles[0].v: missing"),
        (
            "  - {id: a, role: LV, lane: 0, x: 1.0, v: 1.0, wings: 2}\n",
            "vehicles[0].wings: unknown key",
        ),
        ("  - {id: a, role: LV, lane: 7, x: 1.0, v: 1.0}\n", "vehicles[0].lane"),
        ("  - {id: a, role: LV, lane: 0, x: 1.0, v: 99.0}\n", "vehicles[0].v"),
        (
            "  - {id: a, role: LV, lane: 0, x: 1.0, v: 1.0, geometry: {length: -4}}\n",
            "vehicles[0].geometry.length",
        ),
    ],
)
def test_bad_vehicles_name_their_field(tmp_path, vehicles, field):
    path = _write(tmp_path, "name: t\nvehicles:\n" + vehicles)
    with pytest.raises(ScenarioError, match=field.replace("[", r"\[").replace("]", r"\]")):
        load_scenario(path)


def test_wrong_direction_target(tmp_path):
    text = (
        "name: t\nroad: {lanes: 4, oncoming_lanes: 2}\nvehicles:\n"
        "  - {id: a, role: LV, lane: 0, x: 1.0, v: 1.0, target_lane: 3}\n"
    )
    with pytest.raises(ScenarioError, match=r"vehicles\[0\].target_lane: .*other direction"):
        load_scenario(_write(tmp_path, text))


@pytest.mark.parametrize("text", ["name: [unclosed\n", "- just\n- a list\n", "42\n"])
def test_malformed_documents(tmp_path, text):
    with pytest.raises(ScenarioError, match="scenario"):
        load_scenario(_write(tmp_path, text))


def test_missing_file():
    with pytest.raises(ScenarioError, match="no file"):
        load_scenario("no_such_scenario.yaml")


def test_solver_block_is_settable_strict_and_round_trips():
    import yaml

    from muacp.scenario import dump_scenario, scenario_from_dict

    sc = load_scenario("lane_change_3", {"solver.name": "ipopt", "solver.fallback_hold": 3})
    assert sc.solver.name == "ipopt" and sc.solver.fallback_hold == 3
    assert scenario_from_dict(yaml.safe_load(dump_scenario(sc))) == sc
    with pytest.raises(ScenarioError, match=r"^solver\.bogus: unknown key"):
        load_scenario("lane_change_3", {"solver.bogus": 1})
    with pytest.raises(ScenarioError, match=r"^planner\.solver: unknown key"):
        load_scenario("lane_change_3", {"planner.solver": "fast"})
    with pytest.raises(ScenarioError, match=r"^solver\.name: must be one of"):
        load_scenario("lane_change_3", {"solver.name": "osqp"})


def test_a_formation_gap_that_cannot_hold_the_fleet_is_refused():
    """Two 12 m trucks need 12 m + the 2 m standstill gap between their centres."""
    with pytest.raises(ScenarioError, match=r"planner\.formation_gap: 10\.0 m .*needs >= 14 m"):
        load_scenario("interaction_trucks", {"planner.formation_gap": 10.0})
    assert load_scenario("interaction_trucks").planner.formation_gap is None  # time-gap slots


def _fleet(gap: float, speed: float, length: float = 4.5, form: dict | None = None):
    """An LV at ``speed`` and two FVs of ``length``, slots ``gap`` apart."""
    from muacp.scenario import scenario_from_dict

    truck = {"length": length, "width": 2.5, "lf": 2.5, "lr": 3.5} if length > 5 else None
    fvs = [
        {"id": f"fv{k}", "role": "FV", "lane": k, "x": 20.0 - 25.0 * k, "v": speed} for k in (1, 2)
    ]
    if truck:
        for fv in fvs:
            fv["geometry"] = truck
    lv = {"id": "lv", "role": "LV", "lane": 0, "x": 30.0, "v": speed}
    data = {"name": "gap", "planner": {"formation_gap": gap}, "vehicles": [lv, *fvs]}
    if form:
        data["formation"] = form
    return scenario_from_dict(data)


@pytest.mark.parametrize(
    ("length", "speed", "gap", "need"),
    [
        # 4.5 m cars: 4.5 + d_min 0.5 + s_0 2 + T_a 0.4 * v
        (4.5, 20.0, 8.0, 15.0),  # a 3.5 m bumper gap, 0.17 s
        (4.5, 25.0, 12.0, 17.0),  # 7.5 m, 0.3 s
        (4.5, 15.0, 12.0, 13.0),
        # two 12 m trucks at 15 m/s: 12 + 0.5 + 2 + 6 (14 m held them with s_0 between)
        (12.0, 15.0, 14.0, 20.5),
    ],
)
def test_a_formation_gap_below_the_gap_acceptance_is_refused(length, speed, gap, need):
    """A fixed gap whose bumper gap at the fleet's speed is below what the merge accepts
    (``d_min + s_0 + T_a v``) would leave every FV waiting for good: refused, naming the
    field and the least gap; the least gap itself loads."""
    with pytest.raises(ScenarioError, match=rf"planner\.formation_gap: {gap} m .*gap acceptance"):
        _fleet(gap, speed, length)
    with pytest.raises(ScenarioError, match=rf"needs >= {need:g} m"):
        _fleet(need - 0.01, speed, length)
    assert _fleet(need, speed, length).planner.formation_gap == need


def test_a_formation_gap_below_the_least_final_headway_is_refused():
    """With ``min_headway`` 1 s at 15 m/s a success needs 15 m bumper to bumper (above the
    gap acceptance's 0.5 + 2 + 0.4 * 15 = 8.5 m): 4.5 + 15 = 19.5 m between centres."""
    form = {"min_headway": 1.0, "time_gap": 1.0}
    with pytest.raises(ScenarioError, match=r"below min_headway \* v = 15 m .*needs >= 19\.5 m"):
        _fleet(19.0, 15.0, form=form)
    assert _fleet(19.5, 15.0, form=form).planner.formation_gap == 19.5


def test_slots_that_could_never_make_a_formation_are_refused():
    with pytest.raises(ScenarioError, match="time_gap"):
        load_scenario("lane_change_3", {"formation.time_gap": 0.4})
    with pytest.raises(ScenarioError, match="standstill_gap"):
        load_scenario("lane_change_3", {"formation.standstill_gap": 0.0})


@pytest.mark.parametrize("value", [0.0, 1.5, "fast"])
def test_a_stretch_speed_outside_its_range_is_refused(value):
    with pytest.raises(ScenarioError, match="stretch_speed"):
        load_scenario("lane_change_3", {"formation.stretch_speed": value})
