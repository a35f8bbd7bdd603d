"""The planning call ends on time: every solver of the chain stops at ``solver.deadline``
(the fast path between and inside its QPs, IPOPT at its iteration hook), and a missed
deadline is the backup plan, ``backup:deadline``. Time is injected (a scripted clock), so
nothing here is timed."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from tests.helpers import assert_feasible, lane_change_problem, make_mpc_spec, make_scenario

from muacp.config import SolverSettings
from muacp.models.prediction import constant_velocity
from muacp.planning.factory import make_planners
from muacp.planning.interface import Outcome, PlannerInput
from muacp.planning.neighbours import Neighbours
from muacp.planning.qp import solve_dense
from muacp.planning.safety import OVERLAP
from muacp.planning.sqp import DEADLINE, FastMPC
from muacp.sensing import Detection
from muacp.simulation.simulator import initial_state


class ScriptedClock:
    """Reads ``times`` in order, then the last one for ever [s]; counts its reads."""

    def __init__(self, *times: float) -> None:
        self.times, self.reads = list(times), 0

    def __call__(self) -> float:
        self.reads += 1
        return self.times[min(self.reads, len(self.times)) - 1]


class Ticking:
    """Every read is ``tick`` seconds after the last: no budget is ever enough."""

    def __init__(self, tick: float = 1.0) -> None:
        self.now, self.tick = 0.0, tick

    def __call__(self) -> float:
        self.now += self.tick
        return self.now


class Manual:
    """A clock that reads what it was last set to [s]."""

    def __init__(self, now: float = 0.0) -> None:
        self.now = now

    def __call__(self) -> float:
        return self.now

    def set(self, now: float) -> None:
        self.now = now


def _counting_qps(fast: FastMPC, monkeypatch, after=None) -> list[int]:
    """Counts the QPs of ``fast``; ``after()`` runs after each."""
    calls: list[int] = []
    solve_qp = fast._solve_qp

    def counted(*args, **kwargs):
        calls.append(1)
        result = solve_qp(*args, **kwargs)
        if after is not None:
            after()
        return result

    monkeypatch.setattr(fast, "_solve_qp", counted)
    return calls


def _problem(spec):
    near = constant_velocity(np.array([7.0, 1.85, 0.0, 14.0]), spec.horizon, spec.dt)
    return lane_change_problem(spec, [near], 0.8)


def test_fast_path_past_its_deadline_starts_no_qp_and_times_out(monkeypatch):
    spec = make_mpc_spec(horizon=20, slots=2)
    fast = FastMPC(spec, clock=ScriptedClock(0.0, 2.0))  # past `until` at the first QP
    calls = _counting_qps(fast, monkeypatch)
    sol = fast.solve(_problem(spec), np.zeros((20, 2)), until=1.0)
    assert not sol.success and sol.status == DEADLINE and sol.timed_out
    assert calls == []
    # the same solve without a deadline solves, with QPs
    free = FastMPC(spec).solve(_problem(spec), np.zeros((20, 2)))
    assert free.success and free.iterations >= 1


def _after_qps(clock: Manual, qps: int, now: float = 5.0):
    """Sets ``clock`` to ``now`` once ``qps`` QPs have been solved."""
    done = []

    def tick() -> None:
        done.append(1)
        if len(done) >= qps:
            clock.set(now)

    return tick


def test_fast_path_keeps_its_accepted_plan_at_the_deadline(monkeypatch):
    """Stopped in its second QP, the solve returns the iterate the first QP's step gave
    (checked at the exact planes): a plan that meets every hard constraint, flagged
    ``feasible:deadline``; the second QP's step is not evaluated."""
    spec = make_mpc_spec(horizon=20, slots=2)
    clock = Manual()
    fast = FastMPC(spec, clock=clock)
    calls = _counting_qps(fast, monkeypatch, after=_after_qps(clock, 2))
    problem = lane_change_problem(spec, [], 0.8)
    sol = fast.solve(problem, np.zeros((20, 2)), until=1.0)
    assert len(calls) == 2 and sol.iterations == 2
    assert sol.success and sol.status == "feasible:deadline" and not sol.timed_out
    assert_feasible(sol, problem, spec)
    assert np.abs(sol.inputs).max() > 0.0  # the first step was taken: not the zero guess
    # stopped in its first QP, no step was ever accepted: a timed-out solve
    clock = Manual()
    first = FastMPC(spec, clock=clock)
    _counting_qps(first, monkeypatch, after=_after_qps(clock, 1))
    stopped = first.solve(problem, np.zeros((20, 2)), until=1.0)
    assert not stopped.success and stopped.status == DEADLINE and stopped.timed_out
    # the same solve with time to spare runs to its own end
    free = FastMPC(spec).solve(problem, np.zeros((20, 2)), until=None)
    assert free.success and free.iterations > 2 and "deadline" not in free.status


def test_a_timed_out_plan_that_breaks_a_hard_constraint_is_not_kept(monkeypatch):
    """The accepted iterate at the deadline is checked at its true rollout like any plan:
    here the first QP's step is accepted (as above) and its rollout made to break a hard row by
    0.3 m (a linearization error the QP could not see), so the solve fails with status
    ``deadline``, a timed-out solve (the backup, no fallback); the same iterate within
    ``solver.sqp_tolerance`` is kept."""
    spec = make_mpc_spec(horizon=20, slots=2)
    problem = lane_change_problem(spec, [], 0.8)
    for excess, kept in ((0.3, False), (0.0, True)):
        clock = Manual()
        fast = FastMPC(spec, clock=clock)
        _counting_qps(fast, monkeypatch, after=_after_qps(clock, 2))
        iterate, seen = fast._iterate, []

        def breaking(*args, _iterate=iterate, _excess=excess, _seen=seen, **kwargs):
            u, lin, status, it = _iterate(*args, **kwargs)
            _seen.append((lin, status))
            return u, lin._replace(hard_viol=lin.hard_viol + _excess), status, it

        monkeypatch.setattr(fast, "_iterate", breaking)
        sol = fast.solve(problem, np.zeros((20, 2)), until=1.0)
        ((lin, status),) = seen
        assert status == DEADLINE and lin.hard_viol <= fast.settings.sqp_tolerance
        assert sol.success is kept and sol.timed_out is not kept
        assert sol.status == ("feasible:deadline" if kept else DEADLINE)


def _planner_input(scenario, ego: str) -> PlannerInput:
    dets = tuple(
        Detection(v.id, initial_state(scenario, v.id), 4.5, 1.8, 1.0, ego)
        for v in scenario.vehicles
        if v.id != ego
    )
    return PlannerInput(0, initial_state(scenario, ego), np.zeros(2), dets)


@pytest.mark.parametrize("solver", ["fast", "ipopt"])
def test_an_impossible_budget_is_the_backup_and_no_solver_runs_past_it(scenario, solver):
    sc = replace(scenario, solver=SolverSettings(name=solver, deadline=0.05))
    planner = make_planners(sc)["fv"]
    planner.chain.clock = Ticking(1.0)  # a second passes at every look at the clock
    out = planner.plan(_planner_input(sc, "fv"))
    assert out.status.outcome is Outcome.BACKUP_DEADLINE and out.backup
    assert out.status.solver_failed and not out.status.fallback
    assert out.status.detail == DEADLINE  # stopped before any solver ran to its end
    assert out.control[0] <= 0.0  # the backup brakes


def test_ipopt_reads_the_deadline_on_the_chains_clock(scenario):
    """The call's budget is spent while IPOPT iterates: its iteration hook stops it."""
    sc = replace(scenario, solver=SolverSettings(name="ipopt", deadline=0.05))
    planner = make_planners(sc)["fv"]
    clock = ScriptedClock(0.0, 0.0, 10.0)  # call start, the chain's look, then IPOPT's
    planner.chain.clock = clock
    out = planner.plan(_planner_input(sc, "fv"))
    assert out.status.outcome is Outcome.BACKUP_DEADLINE
    assert out.status.detail == "User_Requested_Stop" and out.iterations <= 1
    assert clock.reads >= 3


def test_the_same_call_with_time_to_spare_plans(scenario):
    sc = replace(scenario, solver=SolverSettings(name="fast", deadline=0.05))
    planner = make_planners(sc)["fv"]
    planner.chain.clock = ScriptedClock(0.0)  # time stands still: the budget is never spent
    out = planner.plan(_planner_input(sc, "fv"))
    assert out.status.outcome is Outcome.OK and out.status.solver == "fast"


def test_daqp_iteration_and_time_limits_fail_the_qp():
    rng = np.random.default_rng(3)
    n, m = 40, 400
    root = rng.normal(size=(n, n))
    h = root @ root.T + np.eye(n)
    g = 10.0 * rng.normal(size=n)
    a = rng.normal(size=(m, n))
    bounds = (np.full(m, -np.inf), rng.uniform(0.0, 1.0, m))
    box = (np.full(n, -np.inf), np.full(n, np.inf))
    x, ok, _ = solve_dense(h, g, a, bounds, box)
    assert ok and np.all(a @ x <= bounds[1] + 1e-6)
    _, ok_capped, _ = solve_dense(h, g, a, bounds, box, limits=(2, 0.0))
    assert not ok_capped
    # a time limit no QP of more than a few iterations meets (DAQP looks at its clock
    # every few iterations; this QP takes 68 from cold)
    _, ok_timed, _ = solve_dense(h, g, a, bounds, box, limits=(10_000, 1e-9))
    assert not ok_timed
    x_free, ok_free, _ = solve_dense(h, g, a, bounds, box, limits=(10_000, 0.0))  # 0: none
    assert ok_free and np.allclose(x_free, x)


def _pile_up(vehicles: int, spacing: float = 1.0, steps: int = 2):
    """An LV and ``vehicles - 1`` FVs in three lanes, ``spacing`` apart along the road (4.5 m
    bodies: below 4.5 m every vehicle overlaps its lane's next one)."""
    rows = [{"id": "v0", "role": "LV", "lane": 0, "x": spacing * vehicles, "v": 15.0}]
    rows += [
        {"id": f"v{i}", "role": "FV", "lane": i % 3, "x": spacing * (vehicles - i), "v": 15.0}
        for i in range(1, vehicles)
    ]
    return make_scenario(vehicles=rows, steps=steps)


def _counting_solves(planners, monkeypatch) -> list[str]:
    calls: list[str] = []
    for vid, planner in planners.items():
        solve = planner.chain.solve

        def counted(*args, _vid=vid, _solve=solve, **kwargs):
            calls.append(_vid)
            return _solve(*args, **kwargs)

        monkeypatch.setattr(planner.chain, "solve", counted)
    return calls


def test_overlaps_is_exact_at_the_touching_distance():
    """Two 4.5 m x 1.8 m bodies one behind the other touch at a centre distance of 4.5 m
    (and, the other turned by 90 degrees, at (4.5 + 1.8) / 2 = 3.15 m); only a body ahead or
    level counts."""
    sc = make_scenario()
    safety = make_planners(sc)["fv"].safety
    z0 = np.array([0.0, 0.0, 0.0, 10.0])

    def nbrs(x: float, phi: float = 0.0) -> Neighbours:
        pred = np.tile([x, 0.0, phi, 10.0], (31, 1))[None]
        det = Detection("n", np.array([x, 0.0, phi, 10.0]), 4.5, 1.8, 1.0, "fv")
        return Neighbours((det,), pred, np.zeros((1, 30)), None)

    assert safety.overlaps(z0, nbrs(4.49)) and not safety.overlaps(z0, nbrs(4.51))
    assert safety.overlaps(z0, nbrs(3.14, np.pi / 2))
    assert not safety.overlaps(z0, nbrs(3.16, np.pi / 2))
    assert safety.overlaps(z0, nbrs(0.0))  # level with the ego
    assert not safety.overlaps(z0, nbrs(-4.49))  # from behind: braking would not end it
    assert not safety.overlaps(z0, Neighbours((), np.zeros((0, 31, 4)), np.zeros((0, 30)), None))


def test_an_overlapping_start_takes_the_backup_before_any_solver(monkeypatch):
    """Bodies 3 m apart in a lane overlap: every planner with a body overlapping ahead takes
    the backup at once (no solve), ``backup:collision`` with detail ``overlap``; each lane's
    first vehicle, overlapped only from behind, solves; 12 m apart, every one solves."""
    sc = _pile_up(12, spacing=1.0, steps=1)  # 3 m apart in each lane
    planners = make_planners(sc)
    calls = _counting_solves(planners, monkeypatch)
    firsts = {"v0", "v1", "v2"}  # the first of lanes 0, 1 and 2
    for vid in planners:
        out = planners[vid].plan(_planner_input(sc, vid))
        if vid in firsts:
            assert out.status.detail != OVERLAP
            continue
        assert out.status.outcome is Outcome.BACKUP_COLLISION and out.backup
        assert out.status.detail == OVERLAP and out.status.solver == ""
        assert out.control[0] <= 0.0  # the backup brakes
    assert sorted(calls) == sorted(firsts)
    spread = _pile_up(6, spacing=4.0, steps=1)  # 12 m apart in each lane
    planners = make_planners(spread)
    calls = _counting_solves(planners, monkeypatch)
    outs = [planners[vid].plan(_planner_input(spread, vid)) for vid in planners]
    assert sorted(calls) == sorted(planners)
    assert all(o.status.detail != OVERLAP for o in outs)


@pytest.mark.slow
def test_a_piled_up_start_of_200_vehicles_ends_with_backups_recorded(monkeypatch):
    """200 bodies 1 m apart in three lanes (each overlapping its lane's next): the 2-step
    episode ends with every call but those of the lanes' first vehicles the backup,
    recorded as ``backup:collision`` with detail ``overlap``, and no solver ran for them (a
    solve there took six QPs of about 120 ms each)."""
    from muacp.simulation.simulator import Simulator

    sc = _pile_up(200)
    planners = make_planners(sc)
    calls = _counting_solves(planners, monkeypatch)
    ep = Simulator(sc).run(planners, "muacp")
    assert len(ep.records) == 2
    firsts = {"v0", "v1", "v2"}
    assert sorted(calls) == sorted([*firsts, *firsts])  # one solve a step each
    for record in ep.records:
        for vid, v in zip(ep.ids, record.vehicles, strict=True):
            if vid not in firsts:
                assert v.output.backup and v.output.status.outcome is Outcome.BACKUP_COLLISION
                assert v.output.status.detail == OVERLAP


def test_an_ipopt_iterate_cut_at_the_deadline_is_where_the_next_call_starts():
    """After a backup, the chain keeps an IPOPT iterate stopped at a limit (its shifted
    decision vector warm-starts the next fallback, its inputs the next fast solve), and
    forgets a solve that failed for any other reason, or a fast-path plan."""
    from muacp.planning.chain import SolverChain
    from muacp.planning.problem import MPCSolution

    chain = SolverChain(make_mpc_spec(), SolverSettings())
    n = chain.spec.horizon
    states, inputs = np.zeros((n + 1, 4)), np.full((n, 2), 0.3)
    x = np.ones(7)

    def sol(status, x=x):
        return MPCSolution(states, inputs, False, status, 5, 1.0, x, x, x)

    chain.remember(sol("User_Requested_Stop"), backup=True)  # cut at the deadline
    assert chain._last is not None and chain._last_inputs is inputs
    chain.remember(sol("Infeasible_Problem_Detected"), backup=True)
    assert chain._last is None and chain._last_inputs is None
    chain.remember(sol("User_Requested_Stop", x=np.full(7, np.nan)), backup=True)
    assert chain._last is None and chain._last_inputs is None  # nothing to start from
    chain.remember(sol("deadline", x=None), backup=True)  # the fast path's own cut
    assert chain._last is None and chain._last_inputs is None
    ok = MPCSolution(states, inputs, True, "converged", 3, 1.0)
    chain.remember(ok, backup=False)  # a fast plan: its inputs, no IPOPT vector
    assert chain._last is None and chain._last_inputs is inputs


def test_a_cold_fallback_cut_at_the_deadline_does_not_leave_the_vehicle_braking(monkeypatch):
    """``mixed_6`` (seed 0) with the fast path's first guess the held input (no capped
    guess): four vehicles' fast paths fail at the start among the humans, and IPOPT, cold,
    needs more than one call's 45 ms. Continuing from the cut iterate, the fast path takes
    over again after one backup each; started cold every call, the backup went on for up
    to 63 steps (fv5). Timing-free: the deadline is replaced by a budget of IPOPT
    iterations the cold solve cannot finish in one call."""
    from muacp.experiments.running.run import run_episode
    from muacp.planning import chain
    from muacp.scenario import load_scenario

    monkeypatch.setattr(chain, "capped_guess", lambda held, *_args: held)

    sc = load_scenario("mixed_6", {"steps": 40, "solver.deadline": None, "solver.max_iter": 15})
    episode, metrics = run_episode(sc, "muacp", seed=0)
    backups = {}
    for record in episode.records:
        for v in record.vehicles:
            backups[v.id] = backups.get(v.id, 0) + v.output.backup
    assert not metrics.collision
    assert 0 < max(backups.values()) <= 3, backups
