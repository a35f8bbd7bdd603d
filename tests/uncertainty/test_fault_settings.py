"""The scenario's ``faults:`` block: off by default, loaded from YAML and
``--set``, refused in one line naming the field."""

from __future__ import annotations

import pytest

from muacp.scenario import ScenarioError, dump_scenario, load_scenario, parse_yaml
from muacp.uncertainty.faults import BurstLoss, FaultSettings


def refused(overrides) -> str:
    with pytest.raises(ScenarioError) as info:
        load_scenario("lane_change_3", overrides)
    message = str(info.value)
    assert "\n" not in message
    return message


def test_every_fault_is_off_by_default():
    sc = load_scenario("lane_change_3")
    assert sc.faults == FaultSettings() and not sc.faults.active and sc.faults.kinds == ()
    # left out of the dump: a scenario without faults digests as before the block existed
    assert "faults" not in parse_yaml(dump_scenario(sc))


def test_blocks_and_dotted_keys_load():
    sc = load_scenario(
        "lane_change_3",
        {
            "faults.v2v_burst.p_good_to_bad": 0.1,
            "faults.actuator": {"vehicle": "fv1", "mode": "limit", "start": 3, "steps": 5},
        },
    )
    assert sc.faults.v2v_burst == BurstLoss(p_good_to_bad=0.1)
    assert sc.faults.kinds == ("v2v_burst", "actuator")
    assert sc.faults.actuator.mode == "limit" and sc.faults.actuator.vehicle == "fv1"
    again = parse_yaml(dump_scenario(sc))
    assert load_scenario("lane_change_3", {"faults": again["faults"]}).faults == sc.faults


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (
            {"faults.v2v_burst.p_good_to_bad": 2},
            "faults.v2v_burst.p_good_to_bad: must be a number in [0, 1], got 2",
        ),
        ({"faults.v2v_burst.loss": ".nan"}, "faults.v2v_burst.loss: must be a number"),
        (
            {"faults.v2v_burst": {"p_good_to_bad": 0.1, "p_bad_to_good": 0.0}},
            "faults.v2v_burst.p_bad_to_good: must be > 0",
        ),
        ({"faults.v2v_delay.steps": -1}, "faults.v2v_delay.steps: must be an integer in [0,"),
        ({"faults.v2v_delay.steps": 1.5}, "faults.v2v_delay.steps: must be an integer"),
        ({"faults.v2v_corrupt.jump": 0}, "faults.v2v_corrupt.jump: must be a number in (0,"),
        (
            {"faults.v2v_corrupt": {"p_nan": 0.6, "p_jump": 0.6}},
            "faults.v2v_corrupt.p_jump: p_nan + p_jump must be <= 1",
        ),
        ({"faults.detector_drop.steps": True}, "faults.detector_drop.steps: must be an integer"),
        ({"faults.detector_drop.target": "nobody"}, "faults.detector_drop.target: unknown vehicle"),
        ({"faults.planner_failure.start": -3}, "faults.planner_failure.start: must be an integer"),
        ({"faults.actuator.mode": "wobbly"}, "faults.actuator.mode: must be one of stuck, limit"),
        ({"faults.actuator.accel_scale": 0}, "faults.actuator.accel_scale: must be a number in (0"),
        ({"faults.actuator.vehicle": "../x"}, "faults.actuator.vehicle: must be 1-64 letters"),
        ({"faults.v2v_burst.p_gb": 0.1}, "faults.v2v_burst.p_gb: unknown key"),
        ({"faults.lightning": {}}, "faults.lightning: unknown key"),
        ({"faults": [1, 2]}, "faults: must be a mapping"),
    ],
)
def test_bad_values_name_the_field(overrides, message):
    overrides = {k: float("nan") if v == ".nan" else v for k, v in overrides.items()}
    assert refused(overrides).startswith(message)
