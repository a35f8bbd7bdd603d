"""Stage timers of the planning call, on an injected clock: which stages each call runs,
how the call splits, and that the planner is left as it was."""

from __future__ import annotations

import itertools
from dataclasses import replace

import pytest

from muacp.experiments.benchmarks import stages
from muacp.experiments.running.run import run_episode
from muacp.planning import rcmpc
from muacp.planning.platoon import PlatoonRole
from muacp.scenario import load_scenario


@pytest.fixture
def ticks(monkeypatch):
    """A CPU clock that advances one unit at every read."""
    clock = itertools.count()
    monkeypatch.setattr(stages.time, "process_time", lambda: float(next(clock)))


def test_every_call_runs_each_stage_and_the_call_splits_into_them(ticks):
    sc = load_scenario("lane_change_3")
    sc = replace(sc, steps=4)
    with stages.stage_timers() as times:
        run_episode(sc, "muacp")
    assert len(times.calls) == 4 * len(sc.vehicles)
    # each invocation reads the clock twice: one unit per stage function a call runs
    expected = {
        "world view": 1,  # observe
        "formation": 2,  # update_order, corridor
        "gap checks": 1,  # lateral_goal
        "reference": 1,
        "problem": 2,  # with_headway, fill
        "solve": 1,
        "safety": 2,  # overlaps, check
    }
    for call in times.calls:
        assert {s: call[s] for s in stages.STAGES} == expected
        # the call's own two reads enclose 2 reads per stage function
        assert call["call"] == 2 * sum(expected.values()) + 1
        assert call["other"] == call["call"] - sum(expected.values())
    summary = times.summary()
    assert summary["solve"] == {"median_ms": 1e3, "p99_ms": 1e3, "mean_ms": 1e3}


def test_the_planner_is_left_as_it_was():
    before = (rcmpc.observe, rcmpc.RCMPCPlanner._step, PlatoonRole.lateral_goal)
    with pytest.raises(RuntimeError), stages.stage_timers():
        assert rcmpc.observe is not before[0]
        raise RuntimeError
    assert (rcmpc.observe, rcmpc.RCMPCPlanner._step, PlatoonRole.lateral_goal) == before


def test_the_table_has_a_row_per_stage_and_a_column_per_start(ticks):
    rows = stages.stage_bench(steps=2, scenarios=("lane_change_3",))
    table = stages.stage_table(rows)
    lines = table.splitlines()
    assert lines[0] == "| stage | 3 vehicles (lane_change_3) |"
    assert [line.split(" | ")[0][2:] for line in lines[2:]] == [
        *stages.STAGES,
        "other",
        "call",
    ]
    assert rows[0]["calls"] == 2 * 3
