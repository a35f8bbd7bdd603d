"""A vehicle's side of the formation manager inside its planner: merge order, lane corridor,
slot order from the LV's broadcast, the deadline."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from tests.helpers import make_scenario

from muacp.experiments.running.run import run_episode
from muacp.models.footprint import corners_of
from muacp.planning import rcmpc
from muacp.planning.factory import make_planners
from muacp.planning.interface import Outcome, PlannerInput
from muacp.planning.neighbours import Neighbours
from muacp.planning.platoon import Corridor, PlatoonRole
from muacp.scenario import load_scenario
from muacp.sensing import Detection, Message
from muacp.simulation.simulator import initial_state


def _two(fv_x: float):
    return make_scenario(
        vehicles=[
            {"id": "lv", "role": "LV", "lane": 0, "x": 20.0, "v": 15.0},
            {"id": "fv", "role": "FV", "lane": 1, "x": fv_x, "v": 15.0},
        ]
    )


def _cruising(scenario, x0, y, v=15.0):
    """Predicted states ``(N+1, 4)`` of a car at constant speed ``v`` along ``y``."""
    times = np.arange(scenario.planner.horizon + 1) * scenario.dt
    states = np.zeros((len(times), 4))
    states[:, 0], states[:, 1], states[:, 3] = x0 + v * times, y, v
    return states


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


def test_without_v2v_two_fvs_merging_from_both_sides_take_turns(monkeypatch):
    """The LV in lane 1, FV "a" (slot 1) in lane 0 and FV "b" (slot 2) in lane 2, 3.5 m
    behind it, no messages (as SEM): both are predicted along their lanes, yet "b" waits for
    "a", which is bound for lane 1 too, while "a" heads for lane 1. Without the rule (the
    bound left out) "b" would go beside it."""
    sc = make_scenario(
        vehicles=[
            {"id": "lv", "role": "LV", "lane": 1, "x": 40.0, "v": 15.0},
            {"id": "a", "role": "FV", "lane": 0, "x": 24.5, "v": 15.0},
            {"id": "b", "role": "FV", "lane": 2, "x": 21.0, "v": 15.0},
        ]
    )
    planners = make_planners(sc)
    out_a = planners["a"].plan(_input(sc, "a"))
    out_b = planners["b"].plan(_input(sc, "b"))
    assert out_a.formation == ("a", "b") and out_b.formation == ("a", "b")
    assert planners["a"].platoon.goal == 1 and out_a.trajectory[-1, 1] > 1.85 + 0.1
    assert planners["b"].platoon.goal == 2
    assert np.abs(out_b.trajectory[:, 1] - 9.25).max() < 0.05  # keeps lane 2
    seen = {}
    unbound = PlatoonRole._neighbours

    def without_bounds(self, nbrs, dt):
        out = unbound(self, nbrs, dt)
        seen.update({n.rank: n.bound_for for n in out})
        return [replace(n, bound_for=None) for n in out]

    monkeypatch.setattr(PlatoonRole, "_neighbours", without_bounds)
    blind = make_planners(sc)["b"]
    out = blind.plan(_input(sc, "b"))
    assert seen[1] == pytest.approx((1.85, 5.55))  # "a": from lane 0 to lane 1's centre
    assert seen[0] is None  # the LV is in the target lane already
    assert blind.platoon.goal == 1 and out.trajectory[-1, 1] < 9.25 - 0.1  # goes beside "a"


def test_an_fv_that_loses_its_lv_keeps_its_slot_behind_its_predecessor():
    """LV, "a" (slot 1) and "b" (slot 2) in one lane at 15 m/s. With the LV in view, b's slot
    is 2 x (4.5 + 2 + 0.6 x 15) = 31 m behind the LV; with only "a" in view, it is the
    spacing of one slot, 4.5 + 2 + 9 = 15.5 m, behind a's prediction, at a's speed; with
    nobody in view, b keeps its own speed."""
    sc = make_scenario(
        vehicles=[
            {"id": "lv", "role": "LV", "lane": 0, "x": 60.0, "v": 15.0},
            {"id": "a", "role": "FV", "lane": 0, "x": 44.0, "v": 15.0},
            {"id": "b", "role": "FV", "lane": 0, "x": 20.0, "v": 14.0},
        ]
    )
    planner = make_planners(sc)["b"]
    planner.plan(_input(sc, "b"))  # the order: a, b
    assert planner.platoon.rank("a") == 1 and planner.platoon.rank("b") == 2
    n = sc.planner.horizon
    lv, a = _cruising(sc, 60.0, 1.85), _cruising(sc, 44.0, 1.85)
    det = {vid: Detection(vid, st[0], 4.5, 1.8, 1.0, "b") for vid, st in (("lv", lv), ("a", a))}
    z0 = np.array([20.0, 1.85, 0.0, 14.0])
    margins = np.full((1, n), 0.5)
    with_lv = Neighbours((det["lv"],), lv[None], margins, lv, (True,))
    slot_x, slot_v, _ = planner._slot_trajectory(z0, with_lv)
    assert slot_x == pytest.approx(lv[:, 0] - 31.0) and slot_v == pytest.approx(lv[:, 3])
    only_a = Neighbours((det["a"],), a[None], margins, None, (True,))
    slot_x, slot_v, _ = planner._slot_trajectory(z0, only_a)
    assert slot_x == pytest.approx(a[:, 0] - 15.5) and slot_v == pytest.approx(a[:, 3])
    alone = Neighbours((), np.zeros((0, n + 1, 4)), np.zeros((0, n)), None, ())
    slot_x, slot_v, _ = planner._slot_trajectory(z0, alone)
    assert slot_v == pytest.approx(np.full(n + 1, 14.0)) and slot_x[0] == pytest.approx(20.0)


def test_an_fv_never_aims_past_the_slot_behind_its_predecessor():
    """LV at 60 m, "a" (slot 1) 14.5 m short of its slot at 29.5 m, "b" (slot 2) at 5 m, all
    at 15 m/s in lane 0. b's slot from the LV is 31 m behind it (29 m), past "a"; the slot
    behind "a" is 15.5 m behind a's prediction (14 m): b takes that one, and says it is
    following. With "a" in the next lane b takes it too (it must end behind "a") but does
    not follow it; with "a" behind b (its slot order yet to be made) b keeps the LV's."""
    sc = make_scenario(
        vehicles=[
            {"id": "lv", "role": "LV", "lane": 0, "x": 60.0, "v": 15.0},
            {"id": "a", "role": "FV", "lane": 0, "x": 29.5, "v": 15.0},
            {"id": "b", "role": "FV", "lane": 0, "x": 5.0, "v": 15.0},
        ]
    )
    planner = make_planners(sc)["b"]
    planner.plan(_input(sc, "b"))  # the order: a, b
    n = sc.planner.horizon
    lv = _cruising(sc, 60.0, 1.85)
    z0 = np.array([5.0, 1.85, 0.0, 15.0])
    margins = np.full((2, n), 0.5)
    for x_a, y_a, nearer, following in (
        (29.5, 1.85, True, True),
        (29.5, 5.55, True, False),
        (0.0, 5.55, False, False),
    ):
        a = _cruising(sc, x_a, y_a)
        dets = tuple(Detection(i, st[0], 4.5, 1.8, 1.0, "b") for i, st in (("lv", lv), ("a", a)))
        nbrs = Neighbours(dets, np.stack([lv, a]), margins, lv, (True, True))
        slot_x, slot_v, flag = planner._slot_trajectory(z0, nbrs)
        expected = a[:, 0] - 15.5 if nearer else lv[:, 0] - 31.0
        assert slot_x == pytest.approx(expected) and slot_v == pytest.approx(15.0)
        assert flag is following


@pytest.mark.slow
def test_closing_on_a_predecessor_keeps_the_braking_rows_and_the_lane(monkeypatch):
    """Table I, six vehicles, the paper's noise, TCM, N = 30, a seed where fv4 and fv5 fall
    30 m behind their slots while merging and then close up at 18 m/s (no deadline, so it
    replays exactly): with the slot error closed at the following time constant every
    vehicle ends in its lane, and the constant is what this episode turns on (closed at the
    free 1 s it runs differently). When the test was written, the free 1 s made fv5's soft
    solutions slide it 0.6 m sideways and end out of its lane (``timeout``); with the
    dependency versions installed since, that run succeeds too, so only the difference is
    asserted."""
    sc = load_scenario("table1_6", {"planner.horizon": 30, "solver.deadline": None})
    closed, metrics = run_episode(sc, "tcm", seed=2995780640)
    assert metrics.success
    monkeypatch.setattr(rcmpc, "following_time_constant", lambda tau, v, b, horizon: tau)
    free, _ = run_episode(sc, "tcm", seed=2995780640)
    assert any(not np.allclose(closed.final[v], free.final[v]) for v in closed.final)


def test_a_missed_deadline_is_a_backup():
    sc = _two(4.5)
    sc = replace(sc, solver=replace(sc.solver, name="ipopt", deadline=1e-6))
    out = make_planners(sc)["fv"].plan(_input(sc, "fv"))
    assert out.status.outcome is Outcome.BACKUP_DEADLINE and out.backup
    assert out.status.detail == "deadline"  # past the call's deadline: IPOPT never started
    assert out.status.solver_failed and np.isfinite(out.trajectory).all()


def test_the_deadline_counts_from_the_start_of_the_planning_call(monkeypatch):
    """A fast path that fails after using up the call's 40 ms (on the chain's clock, set
    forward by the stand-in solve): no IPOPT fallback starts (its ``max_wall_time`` alone
    would allow 40 ms more), and the vehicle takes the backup."""
    from muacp.planning.sqp import FastMPC

    sc = _two(4.5)
    sc = replace(sc, solver=replace(sc.solver, deadline=0.04))
    planner = make_planners(sc)["fv"]
    now = [0.0]
    planner.chain.clock = lambda: now[0]
    real = FastMPC.solve

    def slow_failure(self, problem, guess, until=None):
        now[0] += 0.045
        return replace(real(self, problem, guess), success=False, status="slow")

    monkeypatch.setattr(FastMPC, "solve", slow_failure)
    out = planner.plan(_input(sc, "fv"))
    assert not out.status.fallback and out.status.detail == "deadline"
    assert out.status.outcome is Outcome.BACKUP_DEADLINE and out.backup
    # a stand-in solve of 5 ms leaves the fallback 30 ms: IPOPT starts (its status is its
    # own, whatever its real-time max_wall_time made of it)
    now[0] = 0.0

    def quick_failure(self, problem, guess, until=None):
        now[0] += 0.005
        return replace(real(self, problem, guess), success=False, status="slow")

    monkeypatch.setattr(FastMPC, "solve", quick_failure)
    out = planner.plan(_input(sc, "fv"))
    assert out.status.fallback and out.status.solver in ("ipopt", "reference")
    assert out.status.detail not in ("deadline", "slow")


def test_sem_hears_no_v2v_not_even_its_leaders_slot_order():
    """SEM has no V2V at all (SPEC 6), in its formation layer too: under noisy perception an
    SEM episode is the same whether every link is up or none is (its FVs once
    took the LV's broadcast slot order and the senders' exact states, and this episode
    parted at step 2); a cooperative method's episode is not (the check can fail)."""
    noisy = {
        "perception.model": "noise",
        "perception.confidence_model": "coupled",
        "solver.deadline": None,
        "steps": 12,
    }

    def finals(method: str, sigma: float) -> dict:
        sc = load_scenario("interaction_interleave", noisy | {"communication.sigma": sigma})
        episode, _ = run_episode(sc, method, seed=4088532484)
        return {vid: z.copy() for vid, z in episode.final.items()}

    linked, alone = finals("sem", 1.0), finals("sem", 0.0)
    assert all(np.array_equal(linked[v], alone[v]) for v in linked)
    heard, unheard = finals("tcm", 1.0), finals("tcm", 0.0)
    assert any(not np.array_equal(heard[v], unheard[v]) for v in heard)


def test_a_packed_fv_falls_back_at_the_stretch_rate_over_the_whole_horizon():
    """LV at 60 m, "a" at 58 m (lane 1), "b" at 55 m (lane 2), all at 15 m/s: slots 15.5 m
    apart (4.5 + 2 + 0.6 x 15), the merge configuration 14.75 m (time gap 0.55 s). b is
    24.5 m ahead of its place there, the farthest: T* = 24.5 / 9 s (the largest offset,
    ``formation.stretch_speed`` 0.6 x 15 m/s), so b's slot is b itself now and falls back
    at 9 m/s relative to the LV over the whole horizon (x = 55 + 6 t, v = 6), not at a rate
    that decays inside it; "a" is 12.75 m ahead of its place, so a's slot falls back at
    12.75 / T* = 4.68 m/s."""
    sc = make_scenario(
        vehicles=[
            {"id": "lv", "role": "LV", "lane": 0, "x": 60.0, "v": 15.0},
            {"id": "a", "role": "FV", "lane": 1, "x": 58.0, "v": 15.0},
            {"id": "b", "role": "FV", "lane": 2, "x": 55.0, "v": 15.0},
        ]
    )
    planner = make_planners(sc)["b"]
    planner.plan(_input(sc, "b"))
    assert planner.platoon.order == ("a", "b")
    n = sc.planner.horizon
    times = np.arange(n + 1) * sc.dt
    lv, a = _cruising(sc, 60.0, 1.85), _cruising(sc, 58.0, 5.55)
    dets = tuple(Detection(i, st[0], 4.5, 1.8, 1.0, "b") for i, st in (("lv", lv), ("a", a)))
    nbrs = Neighbours(dets, np.stack([lv, a]), np.full((2, n), 0.5), lv, (True, True))
    slot_x, slot_v, _ = planner._slot_trajectory(np.array([55.0, 9.25, 0.0, 15.0]), nbrs)
    assert slot_x == pytest.approx(55.0 + 6.0 * times)
    assert slot_v == pytest.approx(np.full(n + 1, 6.0))
    assert planner.platoon.slot_rate(1) == pytest.approx(-12.75 / (24.5 / 9.0))
