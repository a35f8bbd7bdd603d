"""The per-vehicle RC-MPC planner: margins, predictions and its failure statuses."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from tests.helpers import make_scenario

from muacp.models.footprint import polygon
from muacp.models.road import Road
from muacp.planning.factory import make_planners
from muacp.planning.interface import Outcome, PlannerInput
from muacp.planning.neighbours import safety_margin
from muacp.sensing import Detection, Message
from muacp.simulation.simulator import initial_state


def _input(scenario, ego, step=0, messages=()):
    dets = tuple(
        Detection(v.id, initial_state(scenario, v.id), 4.5, 1.8, 1.0, ego)
        for v in scenario.vehicles
        if v.id != ego
    )
    return PlannerInput(step, initial_state(scenario, ego), np.zeros(2), dets, messages)


def test_margin_follows_eq_21():
    assert safety_margin(1.0, 0.5, 2.0) == pytest.approx(0.5)
    assert safety_margin(0.7, 0.5, 2.0) == pytest.approx(0.5 + 0.3 * 2.0)
    assert safety_margin(np.array([0.0, 1.5]), 0.5, 2.0) == pytest.approx([2.5, 0.5])


def test_plan_is_ok_and_starts_a_lane_change(scenario):
    """The FV level with its slot (15.5 m behind the LV at 15 m/s): the gap is open."""
    scenario = make_scenario(
        vehicles=[
            {"id": "lv", "role": "LV", "lane": 0, "x": 20.0, "v": 15.0},
            {"id": "fv", "role": "FV", "lane": 1, "x": 4.5, "v": 15.0},
        ]
    )
    planners = make_planners(scenario)
    out = planners["fv"].plan(_input(scenario, "fv"))
    assert out.status.outcome is Outcome.OK and not out.backup
    n = scenario.planner.horizon
    assert out.trajectory.shape == (n + 1, 4) and out.inputs.shape == (n, 2)
    assert out.trajectory[0] == pytest.approx(initial_state(scenario, "fv"))
    assert out.trajectory[-1, 1] < out.trajectory[0, 1]  # heading for lane 0
    assert out.compute_time_s > 0


def test_the_iteration_cap_is_a_deadline_and_backup_follows(scenario):
    """``solver.max_iter`` bounds the planning time deterministically: reaching it is a
    missed deadline, and the vehicle brakes."""
    sc = replace(scenario, solver=replace(scenario.solver, max_iter=1, name="ipopt"))
    out = make_planners(sc)["fv"].plan(_input(sc, "fv"))
    assert out.status.outcome is Outcome.BACKUP_DEADLINE and out.backup
    assert out.status.detail == "Maximum_Iterations_Exceeded" and out.status.solver_failed
    assert out.control[0] <= 0.0  # brakes
    assert np.isfinite(out.trajectory).all()


def test_solver_failure_is_a_status_and_backup_follows(scenario):
    """Beyond the heading bound no input meets eq. (7) at the next step: IPOPT finds the
    problem infeasible, and the vehicle takes its backup."""
    sc = replace(scenario, solver=replace(scenario.solver, name="ipopt"))
    inp = _input(sc, "fv")
    inp = replace(inp, ego=inp.ego + np.array([0.0, 0.0, 0.9, 0.0]))
    out = make_planners(sc)["fv"].plan(inp)
    assert out.status.outcome in (Outcome.BACKUP_SOLVER, Outcome.BACKUP_DEADLINE) and out.backup
    assert out.status.detail != "Solve_Succeeded"
    assert np.isfinite(out.trajectory).all()


@pytest.mark.parametrize("headway", [0.0, 0.3])
def test_broadcast_plan_that_cuts_in_is_avoided(scenario, headway):
    """The FV announces it will cut into the LV's lane 5 m ahead of it: the LV must keep
    the margin from that plan at every checked step and yield. With the headway rows on,
    the margin towards the car now ahead in its lane grows by ``h v`` (5 m at 15 m/s) and
    by the distance to brake from 15 to its 14 m/s (3.6 m), more than braking within the
    rate limits can open in 1 s: the plan relaxes it (``ok:margin``, the backup being no
    safer) but still keeps ``d_min`` and brakes at least as hard."""
    rows = replace(scenario.formation, headway=headway, closing=headway > 0.0)
    scenario = replace(scenario, formation=rows)
    planners = make_planners(scenario)
    lv0 = initial_state(scenario, "lv")
    s = np.arange(22)
    y = 5.55 - (5.55 - 1.85) * np.clip(s / 15.0, 0.0, 1.0)
    cut_in = np.column_stack([lv0[0] + 5.0 + 0.7 * s, y, np.zeros(22), np.full(22, 14.0)])
    msg = Message("fv", -1, cut_in[0], cut_in)
    out = planners["lv"].plan(_input(scenario, "lv", step=0, messages=(msg,)))
    gaps = [
        polygon(*out.trajectory[k, :3], 4.5, 1.8).distance(polygon(*cut_in[k + 1, :3], 4.5, 1.8))
        for k in range(1, 21)
    ]
    free = make_planners(scenario)["lv"].plan(_input(scenario, "lv"))
    assert out.status.outcome is (Outcome.OK if headway == 0.0 else Outcome.MARGIN)
    assert min(gaps) >= scenario.planner.d_min - 1e-3
    assert out.trajectory[-1, 0] < free.trajectory[-1, 0] - 0.1  # it yields: slows down


def test_two_way_fleet_plans_in_its_own_frame():
    sc = make_scenario(
        vehicles=[
            {"id": "lv", "role": "LV", "lane": 3, "x": 50.0, "v": 15.0, "fleet": "B"},
            {"id": "other", "role": "LV", "lane": 1, "x": 60.0, "v": 15.0},
        ],
        road=Road(lanes=4, lane_width=3.7, oncoming_lanes=2),
    )
    out = make_planners(sc)["lv"].plan(_input(sc, "lv"))
    assert out.status.outcome is Outcome.OK
    assert out.trajectory[-1, 0] < out.trajectory[0, 0]  # drives towards -x
    assert out.trajectory[:, 1] == pytest.approx(
        np.full(sc.planner.horizon + 1, sc.road.lane_centre(3)), abs=1e-3
    )
    assert out.trajectory[:, 2] == pytest.approx(np.full(sc.planner.horizon + 1, np.pi), abs=1e-3)


def test_predictions_shift_plans_and_extend_at_constant_velocity():
    from muacp.planning.neighbours import predict_tracks
    from muacp.uncertainty.communication import FusedTrack

    det = Detection("a", np.array([3.0, 1.0, 0.0, 10.0]), 4.5, 1.8, 0.7, "e")
    short = np.array([[0.0, 0, 0, 10.0], [1.0, 0, 0, 10.0], [2.0, 0, 0, 10.0]])
    long = np.column_stack([np.arange(10.0), np.zeros((10, 2)), np.full(10, 10.0)])
    got = predict_tracks(
        [FusedTrack(det, short), FusedTrack(det, long), FusedTrack(det, None)], 3, 0.1
    )
    assert got.shape == (3, 4, 4)
    # the plan made one step ago: its row 0 is the past, the rest continues at 10 m/s
    assert got[0, :, 0] == pytest.approx([1.0, 2.0, 3.0, 4.0])
    assert got[1, :, 0] == pytest.approx([1.0, 2.0, 3.0, 4.0])  # cut to the horizon
    assert got[2, :, 0] == pytest.approx([3.0, 4.0, 5.0, 6.0])  # the box, 1 m per step
    assert got[2, :, 1] == pytest.approx([1.0] * 4)
    assert predict_tracks([], 3, 0.1).shape == (0, 4, 4)


@pytest.mark.parametrize("check_steps, expected", [(10, "backup:collision"), (0, "ok")])
def test_check_steps_zero_turns_the_pre_collision_check_off(scenario, check_steps, expected):
    """A zero-confidence box right beside the FV: its 2.5 m margin is wider than the 1.9 m
    between the lanes, so every plan intrudes. The check brakes (the backup keeps the lane
    and intrudes less); with ``check_steps: 0`` the plan is executed unchecked."""
    sc = replace(scenario, planner=replace(scenario.planner, check_steps=check_steps))
    ego = initial_state(sc, "fv")
    beside = Detection("lv", np.array([ego[0], 1.85, 0.0, 15.0]), 4.5, 1.8, 0.0, "fv")
    out = make_planners(sc)["fv"].plan(PlannerInput(0, ego, np.zeros(2), (beside,), ()))
    assert str(out.status) == expected and out.backup == (check_steps > 0)
