"""A formation that stops making progress is a deadlock, with who waits for whom, on scripted
ground truth (tests/experiments/scripted.py): no simulator, no planner."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest
from tests.experiments.scripted import LANE_1, scripted, straight
from tests.helpers import make_scenario

from muacp.config import FormationSettings
from muacp.experiments.measures.formation_check import find_deadlock, merge_shortfalls
from muacp.experiments.measures.metrics import episode_metrics
from muacp.models.road import Road
from muacp.planning.formation import Acceptance

LANE_0 = LANE_1 - 3.7
STEPS = 120  # 6 s at 0.05 s


def _episode(f2_x: float, f2_drop: float = 0.0, steps: int = STEPS, **formation):
    """An LV and f1 in lane 1, f2 in lane 0 at ``f2_x`` (all at 20 m/s), f2 falling back at
    ``f2_drop`` [m/s] relative to them; nobody changes lanes."""
    xs = (100.0, 80.0, f2_x)
    sc = make_scenario(
        vehicles=[
            {"id": "lv", "role": "LV", "lane": 1, "x": 100.0, "v": 20.0},
            {"id": "f1", "role": "FV", "lane": 1, "x": 80.0, "v": 20.0},
            {"id": "f2", "role": "FV", "lane": 0, "x": f2_x, "v": 20.0},
        ],
        steps=steps,
    )
    if formation:
        sc = replace(sc, formation=replace(sc.formation, **formation))
    states = straight(xs, 20.0, steps)
    states[:, 2, 1] = LANE_0
    states[:, 2, 0] -= f2_drop * np.arange(steps + 1) * sc.dt
    states[:, 2, 3] -= f2_drop
    return sc, states


def test_an_fv_level_with_its_predecessor_for_6_s_is_a_deadlock():
    """f2 (slot 2) holds 3 m behind f1's centre, beside it, for 6 s: the acceptance rule
    needs f1's rear 0.5 + 2 + 0.4 * 20 = 10.5 m ahead of f2's front."""
    sc, states = _episode(77.0)
    m = episode_metrics(scripted(sc, states, ("f1", "f2")))
    assert m.failure_reasons == ("not_merged", "deadlock", "headway")  # 3 m behind f1
    assert m.deadlock is not None and m.deadlock.since == 0.0
    (wait,) = m.deadlock.waits
    assert wait.vehicle == "f2" and wait.blockers == ("f1",)
    # the shortfall by hand: need 10.5 m, bumper gap 3 - 4.5 = -1.5 m
    assert wait.shortfall == pytest.approx(10.5 + 1.5)
    assert m.row()["deadlock"] == "f2<f1"
    assert json.loads(m.to_json())["deadlock"]["waits"] == [
        {"vehicle": "f2", "blockers": ["f1"], "shortfall": pytest.approx(12.0)}
    ]


def test_a_gap_that_opens_is_progress():
    """f2 falls back at 0.5 m/s: its gap opens by 3 m in 6 s, more than deadlock_gap."""
    sc, states = _episode(77.0, f2_drop=0.5)
    m = episode_metrics(scripted(sc, states, ("f1", "f2")))
    assert "deadlock" not in m.failure_reasons and m.deadlock is None
    assert m.row()["deadlock"] == ""


def test_a_gap_that_opens_less_than_deadlock_gap_is_no_progress():
    sc, states = _episode(77.0, f2_drop=0.5, deadlock_gap=4.0)
    m = episode_metrics(scripted(sc, states, ("f1", "f2")))
    assert "deadlock" in m.failure_reasons


def test_a_stall_shorter_than_deadlock_time_is_none():
    sc, states = _episode(77.0, deadlock_time=6.5)
    assert episode_metrics(scripted(sc, states, ("f1", "f2"))).deadlock is None
    sc, states = _episode(77.0, deadlock_time=2.0)
    assert episode_metrics(scripted(sc, states, ("f1", "f2"))).deadlock.since == 0.0


def test_an_fv_whose_way_is_open_still_waits_for_nobody():
    """f2 30 m behind f1: the acceptance rule lets it go, it stays in lane 0 all the same."""
    sc, states = _episode(50.0)
    m = episode_metrics(scripted(sc, states, ("f1", "f2")))
    assert m.deadlock is not None and m.row()["deadlock"] == "f2<-"


def test_an_fv_that_merges_is_progress():
    sc, states = _episode(77.0)
    states[-10:, 2, 1] = LANE_1 + 3.7  # ends two lanes up: one lane from its target
    states[-10:, 2, 0] = 40.0 + 20.0 * np.arange(STEPS - 9, STEPS + 1) * sc.dt
    m = episode_metrics(scripted(sc, states, ("f1", "f2")))
    assert m.deadlock is None


def test_find_deadlock_dates_the_stall():
    lanes = np.array([[2], [1], [1], [1], [1], [1]])
    shortfall = np.array([[9.0], [8.0], [7.5], [7.2], [7.1], [7.0]])
    assert find_deadlock(lanes, shortfall, window=3, opened=1.0) == 2
    assert find_deadlock(lanes, shortfall, window=5, opened=1.0) is None  # lane at step 0
    assert find_deadlock(lanes * 0, shortfall, window=3, opened=1.0) is None  # all merged


def test_the_slot_decides_the_side():
    """f2 (slot 2) ahead of f1 (slot 1) in the lane it enters: it must fall back behind f1,
    so its shortfall is f1's whole distance to the back of it plus the acceptance gap."""
    states = np.array(
        [[[100.0, LANE_1, 0.0, 20.0], [90.0, LANE_1, 0.0, 20.0], [95.0, LANE_0, 0.0, 20.0]]]
    )
    sizes = np.array([[4.5, 1.8]] * 3)
    rule = (Acceptance(2.0, 0.4), 0.5)
    lanes, short, blocked = merge_shortfalls(
        states, sizes, [(2, 1, 1)], {0: 0, 1: 1, 2: 2}, Road(lanes=3, lane_width=3.7), rule
    )
    # behind the LV: 100 - 95 - 4.5 = 0.5 m bumper, 10.5 needed; behind f1 instead of 5 m
    # ahead of it: 10.5 + 4.5 + 5 = 20 m to go
    assert lanes[0, 0] == 1 and blocked[0, 0].tolist() == [True, True, False]
    assert short[0, 0] == pytest.approx(10.0 + 20.0)


@pytest.mark.parametrize("field", ["deadlock_time", "deadlock_gap"])
def test_deadlock_settings_are_checked(field):
    with pytest.raises(ValueError, match=f"^{field}:"):
        FormationSettings(**{field: 0.0})


def test_a_human_driver_in_the_gap_is_named_among_whom_an_fv_waits_for():
    """f2 in lane 0 is clear of f1, but a human-driven car ``h1`` rides beside it in lane 1,
    2 m ahead of its centre, for 6 s: the acceptance rule needs h1's rear 10.5 m ahead of
    f2's front."""
    from muacp.experiments.measures.formation_check import deadlock_of

    sc, states = _episode(60.0)
    human = straight((62.0,), 20.0, STEPS)  # lane 1, as the platoon
    alone = deadlock_of(sc, states, {"lv": ("f1", "f2")})
    assert alone is not None and alone.text() == "f2<-"  # the fleet alone: nobody in its way
    seen = deadlock_of(sc, states, {"lv": ("f1", "f2")}, (("h1",), human, np.array([[4.5, 1.8]])))
    assert seen is not None and seen.text() == "f2<h1" and seen.since == 0.0
    (wait,) = seen.waits
    assert wait.shortfall == pytest.approx(10.5 + 2.5)  # bumper gap 2 - 4.5 = -2.5 m
    moving = human.copy()  # h1 falls back at 1 m/s: its gap opens by 6 m, progress
    moving[:, 0, 0] -= np.arange(STEPS + 1) * sc.dt
    moving[:, 0, 3] -= 1.0
    gone = deadlock_of(sc, states, {"lv": ("f1", "f2")}, (("h1",), moving, np.array([[4.5, 1.8]])))
    assert gone is None
