"""A vehicle's side of the formation manager inside its planner: merge order, lane corridor,
slot order from the LV's broadcast, the deadline."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from tests.helpers import make_scenario

from muacp.models.footprint import corners_of
from muacp.planning.factory import make_planners
from muacp.planning.interface import Outcome, PlannerInput
from muacp.planning.platoon import Corridor, PlatoonRole
from muacp.sensing import Detection, Message
from muacp.simulation.simulator import initial_state


def _two(fv_x: float):
    return make_scenario(
        vehicles=[
            {"id": "lv", "role": "LV", "lane": 0, "x": 20.0, "v": 15.0},
            {"id": "fv", "role": "FV", "lane": 1, "x": fv_x, "v": 15.0},
        ]
    )


def _input(scenario, ego, dets=None, messages=()):
    if dets is None:
        dets = tuple(
            Detection(v.id, initial_state(scenario, v.id), 4.5, 1.8, 1.0, ego)
            for v in scenario.vehicles
            if v.id != ego
        )
    return PlannerInput(0, initial_state(scenario, ego), np.zeros(2), dets, messages)


def test_beside_the_lv_the_fv_waits_and_goes_once_level_with_its_slot():
    """Level with the LV (bumper gap 5.5 m, below margin + s0 + T_a v = 8.5 m) the FV keeps
    its lane and drops back; at its slot (11 m) it heads for the LV's lane."""
    beside = _two(10.0)
    out = make_planners(beside)["fv"].plan(_input(beside, "fv"))
    assert out.status.outcome is Outcome.OK
    assert np.abs(out.trajectory[:, 1] - 5.55).max() < 0.05  # stays in lane 1
    assert out.trajectory[-1, 3] < 15.0  # and slows down, towards its slot
    level = _two(4.5)
    out = make_planners(level)["fv"].plan(_input(level, "fv"))
    assert out.trajectory[-1, 1] < 5.55 - 0.1  # heading for lane 0


def test_the_corridor_holds_when_a_neighbours_margin_pushes(monkeypatch):
    """A car in lane 0 beside the ego heads into its lane (0.1 rad, confidence 0.5: margin
    1.5 m). Keeping the margin with the road as the only bound, the ego dodges with its
    corners into lane 2; with its lane as corridor it keeps its corners in lane 1."""
    sc = make_scenario(
        vehicles=[
            {"id": "lv", "role": "LV", "lane": 1, "x": 200.0, "v": 15.0},
            {"id": "fv", "role": "FV", "lane": 1, "x": 0.0, "v": 15.0},
        ]
    )
    drifting = Detection("car", np.array([0.0, 1.85, 0.1, 15.0]), 4.5, 1.8, 0.5, "fv")
    lv = Detection("lv", initial_state(sc, "lv"), 4.5, 1.8, 1.0, "fv")
    inp = _input(sc, "fv", dets=(lv, drifting))
    out = make_planners(sc)["fv"].plan(inp)
    corners_y = corners_of(out.trajectory, 4.5, 1.8)[..., 1]
    assert corners_y.max() <= 2 * 3.7 + 0.05  # never into lane 2
    assert corners_y.min() >= 3.7 - 0.05  # nor into lane 0
    assert out.margins["car"] == pytest.approx(1.5)
    road = Corridor((0, 2), (0.9, 3 * 3.7 - 0.9))  # the carriageway alone
    monkeypatch.setattr(PlatoonRole, "corridor", lambda self, z0, goal: road)
    dodge = make_planners(sc)["fv"].plan(inp)
    assert corners_of(dodge.trajectory, 4.5, 1.8)[..., 1].max() > 2 * 3.7 + 0.2


def test_a_body_reaching_into_the_next_lane_does_not_widen_the_corridor_to_it():
    """An FV whose centre is in lane 1 (y = 6.6 m) but whose body reaches 0.1 m into lane 2
    (target lane 0, not open): the corridor ends at its body (centre bound 6.6 m), not at the
    far side of lane 2, so a margin that pushes cannot walk it into lane 2 step by step."""
    sc = _two(4.5)
    planners = make_planners(sc)
    role = planners["fv"].platoon
    z0 = np.array([0.0, 6.6, 0.0, 15.0])
    corridor = role.corridor(z0, 1)
    assert corridor.lanes == (1, 1)
    assert corridor.bounds == pytest.approx((3.7 + 0.9, 6.6))
    # inside its lane the corridor is the lane
    inside = role.corridor(np.array([0.0, 5.55, 0.0, 15.0]), 1)
    assert inside.bounds == pytest.approx((3.7 + 0.9, 7.4 - 0.9))
    # while merging towards lane 0 it spans lanes 0 and 1 only
    merging = role.corridor(np.array([0.0, 4.2, -0.05, 15.0]), 0)
    assert merging.lanes == (0, 1)
    assert merging.bounds == pytest.approx((0.1 + 0.9, 7.4 - 0.9))


def test_the_lv_keeps_its_lane():
    """The same push on an LV: it keeps its own lane."""
    sc = make_scenario(vehicles=[{"id": "lv", "role": "LV", "lane": 1, "x": 0.0, "v": 15.0}])
    drifting = Detection("car", np.array([0.0, 2.75, 0.0, 15.0]), 4.5, 1.8, 0.0, "lv")
    out = make_planners(sc)["lv"].plan(_input(sc, "lv", dets=(drifting,)))
    corners_y = corners_of(out.trajectory, 4.5, 1.8)[..., 1]
    assert corners_y.min() >= 3.7 - 0.05 and corners_y.max() <= 7.4 + 0.05


def test_fvs_follow_the_slot_order_their_lv_broadcasts():
    sc = make_scenario(
        vehicles=[
            {"id": "lv", "role": "LV", "lane": 0, "x": 40.0, "v": 15.0},
            {"id": "a", "role": "FV", "lane": 1, "x": 24.5, "v": 15.0},
            {"id": "b", "role": "FV", "lane": 2, "x": 9.0, "v": 15.0},
        ]
    )
    planners = make_planners(sc)
    lv_out = planners["lv"].plan(_input(sc, "lv"))
    assert lv_out.formation == ("a", "b")  # by where they are
    swapped = Message("lv", -1, initial_state(sc, "lv"), None, (), (4.5, 1.8), ("b", "a"))
    out = planners["a"].plan(_input(sc, "a", messages=(swapped,)))
    assert out.formation == ("b", "a")  # the LV's word counts: "a" now has slot 2
    out = planners["a"].plan(_input(sc, "a"))
    assert out.formation == ("b", "a")  # and is kept while no new broadcast arrives


def test_a_missed_deadline_is_a_backup():
    sc = _two(4.5)
    sc = replace(sc, solver=replace(sc.solver, name="ipopt", deadline=1e-6))
    out = make_planners(sc)["fv"].plan(_input(sc, "fv"))
    assert out.status.outcome is Outcome.BACKUP_DEADLINE and out.backup
    assert out.status.detail == "User_Requested_Stop"  # stopped by the call's deadline
    assert out.status.solver_failed and np.isfinite(out.trajectory).all()


def test_the_deadline_counts_from_the_start_of_the_planning_call(monkeypatch):
    """A fast path that fails after using up the call's 40 ms: the IPOPT fallback gets no
    time of its own (its ``max_wall_time`` alone would allow 40 ms more) and stops at its
    first iteration, and the vehicle takes the backup."""
    import time

    from muacp.planning.sqp import FastMPC

    sc = _two(4.5)
    sc = replace(sc, solver=replace(sc.solver, deadline=0.04))
    planner = make_planners(sc)["fv"]
    real = FastMPC.solve

    def slow_failure(self, problem, guess):
        time.sleep(0.045)
        return replace(real(self, problem, guess), success=False, status="slow")

    monkeypatch.setattr(FastMPC, "solve", slow_failure)
    out = planner.plan(_input(sc, "fv"))
    assert out.status.fallback and out.status.detail == "User_Requested_Stop"
    assert out.iterations <= 1
    assert out.status.outcome is Outcome.BACKUP_DEADLINE and out.backup
