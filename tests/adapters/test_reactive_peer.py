"""CommonRoad's reactive planner as a peer (muacp.adapters.reactive_peer, muacp peer): its
solution starts where the planning problem starts and passes CommonRoad's checks, and the
table puts it beside muacp."""

from __future__ import annotations

import json
import sys
from importlib.util import find_spec
from pathlib import Path

import numpy as np
import pytest

from muacp.adapters.reactive_peer import PeerSettings, closed_loop, extend_path, require_peer
from muacp.experiments.benchmarks.peer import MUACP, PEER, PeerRow, table

DATA = Path(__file__).parent.parent / "data" / "commonroad"
US101 = DATA / "USA_US101-4_1_T-1.xml"
needs_peer = pytest.mark.skipif(
    find_spec("commonroad_rp") is None, reason="commonroad-reactive-planner is not installed"
)


def test_a_path_is_extended_straight_along_its_end_segments():
    path = np.array([[0.0, 0.0], [3.0, 4.0], [6.0, 4.0]])
    out = extend_path(path, back=10.0, ahead=4.0, step=2.0)
    assert len(out) == 5 + 3 + 2
    np.testing.assert_allclose(
        out[:5], [[-6, -8], [-4.8, -6.4], [-3.6, -4.8], [-2.4, -3.2], [-1.2, -1.6]]
    )
    np.testing.assert_allclose(out[5:8], path)
    np.testing.assert_allclose(out[8:], [[8.0, 4.0], [10.0, 4.0]])


def test_bad_settings_name_their_field():
    with pytest.raises(ValueError, match="horizon"):
        PeerSettings(horizon=0.0)
    with pytest.raises(ValueError, match="low_speed"):
        PeerSettings(low_speed=-1.0)


def test_a_missing_reactive_planner_is_one_line_exit_2(monkeypatch, capsys):
    from muacp.cli import main

    monkeypatch.setitem(sys.modules, "commonroad_rp", None)  # import raises ImportError
    with pytest.raises(ValueError, match=r"commonroad_rp is missing.*muacp\[peer\]"):
        require_peer()
    assert main(["peer", str(US101), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "pip install 'muacp[peer]'" in err[0]


class _State:
    def __init__(self, step: int, velocity: float = 10.0) -> None:
        self.time_step, self.velocity = step, velocity


class _Plans:
    """A reactive planner's closed-loop surface, scripted: ``script[i]`` is what the i-th
    ``plan()`` does (``"plan"``: a 4-state plan from the current step, ``None``: no
    trajectory, an exception: raised)."""

    def __init__(self, script: list) -> None:
        self.script, self.calls, self.x_0 = list(script), 0, _State(0)
        self.record_state_list: list[_State] = []
        self.resets: list[tuple] = []
        self.collision_checker = self.coordinate_system = object()

    def record_state_and_input(self, state: _State) -> None:
        self.record_state_list.append(state)

    def set_desired_velocity(self, current_speed: float) -> None:
        assert current_speed == self.x_0.velocity

    def plan(self):
        what = self.script[self.calls]
        self.calls += 1
        if isinstance(what, Exception):
            raise what
        if what is None:
            return None
        t0 = self.x_0.time_step
        states = [_State(t0 + i) for i in range(4)]
        return _Traj(states), [(t0 + i, 0, 0) for i in range(4)], [0] * 4

    def reset(self, initial_state_cart, initial_state_curv, collision_checker, coordinate_system):
        assert collision_checker is self.collision_checker
        self.x_0 = initial_state_cart
        self.resets.append(initial_state_curv)


class _Traj:
    def __init__(self, states: list) -> None:
        self.state_list = states


def test_the_loop_replans_every_step_and_drives_on_along_its_last_plan_when_one_fails():
    ticks = iter(range(100))
    planner = _Plans(["plan", None, RuntimeError("off the frame"), "plan", "plan"])
    times, failures, error = closed_loop(planner, 5, clock=lambda: float(next(ticks)))
    assert [s.time_step for s in planner.record_state_list] == [0, 1, 2, 3, 4, 5]
    assert [curv[0][0] for curv in planner.resets] == [1, 2, 3, 4, 5]  # the plan's own s
    assert failures == 2 and error == "RuntimeError: off the frame"
    assert times == [1.0] * 5  # one tick of the injected clock per cycle


def test_the_loop_stops_where_its_last_plan_ends_or_with_none_at_all():
    planner = _Plans(["plan", None, None, None, None])
    times, failures, _ = closed_loop(planner, 10, clock=lambda: 0.0)
    assert [s.time_step for s in planner.record_state_list] == [0, 1, 2, 3]
    assert failures == 3 and len(times) == 4  # the cycle that found the plan exhausted counts
    planner = _Plans([None])
    times, failures, _ = closed_loop(planner, 10, clock=lambda: 0.0)
    assert [s.time_step for s in planner.record_state_list] == [0] and failures == 1


def _row(planner: str, **kw) -> PeerRow:
    values = dict(
        file="X.xml",
        planner=planner,
        dt=0.1,
        calls=100,
        goal_reached=True,
        collision_free=True,
        feasible=None,
        cost=12.345,
        plan_ms_median=1.26,
        plan_ms_p99=2.5,
        setup_s=0.5,
        failures=0,
    )
    return PeerRow(**(values | kw))


def test_the_table_has_a_line_per_row_and_says_what_a_check_could_not_tell():
    text = table([_row(MUACP, cost=None), _row(PEER, goal_reached=False)])
    head, rule, first, second = text.splitlines()
    assert head.count("|") == rule.count("|") == first.count("|") == 13
    assert first.split("|")[2].strip() == MUACP and second.split("|")[2].strip() == PEER
    assert "| yes | yes | error | n/a |" in first
    assert "| no | yes | error | 12.3 | 1.3 | 2.5 | 0.50 | 0 |" in second


@pytest.fixture(scope="module")
def us101_peer(tmp_path_factory):
    """``muacp peer`` on US101, run once for the slow tests."""
    pytest.importorskip("commonroad_dc")
    from muacp.cli import main

    out = tmp_path_factory.mktemp("peer")
    code = main(["peer", str(US101), "--out", str(out / "runs"), "--json", str(out / "t.json")])
    assert code == 0
    return out


@needs_peer
@pytest.mark.slow
def test_the_peer_starts_at_the_initial_state_and_passes_the_feasibility_check(us101_peer):
    from commonroad.common.file_reader import CommonRoadFileReader
    from commonroad.common.solution import CommonRoadSolutionReader

    _, problems = CommonRoadFileReader(str(US101)).open()
    start = problems.planning_problem_dict[458].initial_state
    folder = us101_peer / "runs" / US101.stem / "reactive"
    solution = CommonRoadSolutionReader.open(str(folder / f"solution_{US101.stem}.xml"))
    (pps,) = solution.planning_problem_solutions
    first = pps.trajectory.state_list[0]
    assert pps.planning_problem_id == 458 and first.time_step == start.time_step == 0
    np.testing.assert_allclose(first.position, start.position, atol=1e-6)
    assert first.orientation == pytest.approx(start.orientation, abs=1e-6)
    assert first.velocity == pytest.approx(start.velocity, abs=1e-6)
    assert pps.trajectory.state_list[-1].time_step == 100  # the goal's latest time step
    peer = [r for r in json.loads((us101_peer / "t.json").read_text()) if r["planner"] == PEER]
    assert peer[0]["feasible"] is True and peer[0]["calls"] == 100


@needs_peer
@pytest.mark.slow
def test_the_table_has_both_planners_checked_by_commonroad(us101_peer):
    rows = json.loads((us101_peer / "t.json").read_text())
    assert [(r["file"], r["planner"]) for r in rows] == [(US101.name, MUACP), (US101.name, PEER)]
    for r in rows:
        assert r["collision_free"] is not None and r["goal_reached"] is not None
        assert r["cost"] > 0.0 and r["plan_ms_median"] > 0.0 and r["calls"] > 0
    assert (us101_peer / "runs" / US101.stem / "muacp" / "result.json").is_file()


def test_a_full_out_folder_is_refused_before_any_run(tmp_path, capsys):
    from muacp.cli import main

    (tmp_path / "old.txt").write_text("x")
    assert main(["peer", str(US101), "--out", str(tmp_path), "--quiet"]) == 2
    assert "--out:" in capsys.readouterr().err and not (tmp_path / US101.stem).exists()
