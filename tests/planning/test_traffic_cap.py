"""Behind uncontrolled traffic the reference and the MPC's speed bound follow the IDM."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from tests.helpers import make_scenario

from muacp.config import TrafficSettings
from muacp.models.limits import Limits
from muacp.models.prediction import idm_acceleration
from muacp.planning.factory import make_planners
from muacp.planning.interface import Outcome, PlannerInput
from muacp.planning.reference import following_speed
from muacp.sensing import Detection


def test_following_speed_by_hand():
    lim, dt = Limits(), 0.05
    v = following_speed(15.0, 0.0, 15.0, 10.0, 8.0, 21, dt, lim)
    a1 = np.clip(idm_acceleration(15.0, 15.0, 10.0, 8.0, lim), -lim.da_max, lim.da_max)
    assert v[1] == pytest.approx(15.0 + a1 * dt)
    accel = np.diff(v) / dt
    assert np.all(np.abs(np.diff(accel)) <= lim.da_max + 1e-9)  # rate limit of eq. (9)
    assert np.all(accel >= lim.a_min - 1e-9) and v[-1] < 14.0
    free = following_speed(15.0, 0.0, 15.0, 500.0, 15.0, 21, dt, lim)
    assert np.all(free > 14.99)  # a far leader at the same speed costs nothing


def _input(planner_id, ego, others):
    dets = tuple(
        Detection(i, np.array(z, float), 4.5, 1.8, 1.0, planner_id) for i, z in others.items()
    )
    return PlannerInput(0, np.array(ego, float), np.zeros(2), dets, (), 0.0)


def test_planner_slows_behind_traffic_not_behind_its_fleet():
    sc = make_scenario(
        [
            {"id": "lv", "role": "LV", "lane": 0, "x": 20.0, "v": 15.0},
            {"id": "fv", "role": "FV", "lane": 1, "x": 0.0, "v": 15.0},
        ],
        traffic=TrafficSettings(vehicles=1),
    )
    # no wall-clock deadline: a cold first solve on a loaded machine must not turn the plan
    # into the backup (this test is about the speed bound, not about time)
    sc = replace(sc, solver=replace(sc.solver, deadline=None))
    ego = [20.0, sc.road.lane_centre(0), 0.0, 15.0]
    # 35.5 m bumper gap: more than the closing rows ask (0.3 s * 15 + (15^2 - 8^2) / 8 m)
    ahead = [60.0, sc.road.lane_centre(0), 0.0, 8.0]
    lv = make_planners(sc)["lv"]
    out = lv.plan(_input("lv", ego, {"hw0": ahead}))
    cap = following_speed(
        15.0, 0.0, 15.0, 60.0 - 20.0 - 4.5, 8.0, sc.planner.horizon + 1, sc.dt, sc.limits
    )
    assert out.status.outcome is Outcome.OK
    assert np.all(out.trajectory[1:, 3] <= cap[1:] + 0.05 + 1e-6)  # the bound held
    assert out.trajectory[-1, 3] < 14.0
    fresh = make_planners(replace(sc, traffic=TrafficSettings()))["lv"]
    coop = fresh.plan(_input("lv", ego, {"fv": ahead}))  # same box, but a fleet member
    assert coop.trajectory[-1, 3] > cap[-1] + 0.5


def _cold_problem_behind(gap: float, lead_v: float):
    """The ego alone in its lane at 15 m/s, ``gap`` [m] behind a car at ``lead_v``: the
    first problem of a vehicle (no last plan), with the planner's speed cap."""
    from tests.helpers import lane_change_problem, make_mpc_spec

    from muacp.planning.rcmpc import CAP_TOLERANCE

    spec = make_mpc_spec(horizon=30)
    n = spec.horizon
    base = lane_change_problem(spec, [], 0.5)
    z0 = np.array([0.0, 1.85, 0.0, 15.0])
    zref = base.zref.copy()
    zref[:, 1], zref[:, 2] = 1.85, 0.0
    cap = following_speed(15.0, 0.0, 15.0, gap, lead_v, n + 1, spec.dt, spec.limits)
    problem = replace(base, z0=z0, zref=zref, y_bounds=(0.9, 2.8), v_cap=cap + CAP_TOLERANCE)
    return spec, problem, cap


def test_capped_guess_meets_the_cap_within_the_input_limits():
    from muacp.planning.chain import capped_guess
    from muacp.planning.problem import speed_caps

    spec, problem, cap = _cold_problem_behind(8.0, 9.0)
    n, lim, dt = spec.horizon, spec.limits, spec.dt
    held = np.repeat(problem.u_prev[None], n, axis=0)
    caps = speed_caps(lim, problem.v_cap, n)
    assert (15.0 - caps).max() > 1.0  # the held input (a = 0) breaks the cap by 4 m/s
    guess = capped_guess(held, problem, spec)
    v = 15.0 + dt * np.cumsum(guess[:, 0])
    assert np.all(v <= caps + 1e-9)
    a = np.concatenate([[0.0], guess[:, 0]])
    assert np.all(np.abs(np.diff(a)) <= lim.da_max + 1e-12)  # eq. (9)
    assert np.all((guess[:, 0] >= lim.a_min) & (guess[:, 0] <= lim.a_max))  # eq. (8)
    assert np.array_equal(guess[:, 1], held[:, 1])  # steering untouched
    # never brakes harder than the IDM cap itself (its accelerations meet it already)
    assert np.all(guess[:, 0] >= np.diff(cap) / dt - 1e-9)
    # a guess that keeps under the cap is the guess itself
    slow = np.column_stack([np.full(n, -4.0), np.full(n, 0.01)])
    assert capped_guess(slow, problem, spec) is slow
    free = replace(problem, v_cap=np.full(n + 1, 30.0))
    assert capped_guess(held, free, spec) is held


def test_a_first_solve_behind_a_slower_car_is_the_fast_paths():
    """Without a last plan the fast path started from the held input, which breaks the
    speed cap behind a slower car on nearly every step by more than one QP's trust region
    can repair: every QP failed (``max_iterations``) and IPOPT, cold, answered, often past
    the deadline (``mixed_6``'s first step). From the capped guess it plans."""
    from muacp.config import SolverSettings
    from muacp.planning.chain import SolverChain

    spec, problem, cap = _cold_problem_behind(8.0, 9.0)
    chain = SolverChain(spec, SolverSettings(deadline=None))
    result = chain.solve(problem, (False,) * spec.slots)
    assert result.solver == "fast" and not result.fallback
    sol = result.solution
    assert sol.success and sol.iterations <= 4
    assert np.all(sol.states[1:, 3] <= cap[1:] + 0.05 + 1e-6)


def test_a_car_ahead_that_appears_does_not_fail_the_fast_path():
    """The last plan, made before the car ahead was known (a track confirmed this step),
    cruises at 15 m/s: shifted, it breaks the new speed cap as the held input does
    (``mixed_6`` with anonymous boxes: five vehicles' fast paths failed at step 1)."""
    from muacp.config import SolverSettings
    from muacp.planning.chain import SolverChain
    from muacp.planning.problem import MPCSolution

    spec, problem, cap = _cold_problem_behind(8.0, 9.0)
    n = spec.horizon
    chain = SolverChain(spec, SolverSettings(deadline=None))
    cruise = np.zeros((n + 1, 4))
    cruise[:, 3] = 15.0
    chain.remember(MPCSolution(cruise, np.zeros((n, 2)), True, "converged", 2, 1.0), False)
    result = chain.solve(problem, (True,) + (False,) * (spec.slots - 1))
    assert result.solver == "fast" and not result.fallback
    assert result.solution.success
    assert np.all(result.solution.states[1:, 3] <= cap[1:] + 0.05 + 1e-6)


def _following_speed_by_clip_command(v0, a0, v_des, gap, lead_v, n1, dt, limits):
    """The cap's rollout with the limits of eq. (8)-(9) applied by ``clip_command`` (the
    reference the scalar loop of ``following_speed`` must match bit for bit)."""
    from muacp.models.limits import clip_command

    v = np.empty(n1)
    v[0] = v0
    a = a0
    for k in range(1, n1):
        wanted = idm_acceleration(v[k - 1], v_des, gap, lead_v, limits)
        a = float(clip_command(np.array([wanted, 0.0]), limits, np.array([a, 0.0]), dt)[0])
        v[k] = max(v[k - 1] + a * dt, 0.0)
        gap += (lead_v - 0.5 * (v[k] + v[k - 1])) * dt
    return v


def test_following_speed_is_clip_commands_rollout_bit_for_bit():
    rng = np.random.default_rng(7)
    for _ in range(2000):
        lim = Limits(
            a_min=-rng.uniform(2.0, 9.0),
            a_max=rng.uniform(1.0, 4.0),
            da_max=rng.uniform(0.05, 1.0),
        )
        args = (
            rng.uniform(0.0, 30.0),  # v0
            rng.uniform(lim.a_min - 1.0, lim.a_max + 1.0),  # a0, outside the range too
            rng.uniform(0.0, 35.0),  # v_des
            rng.choice([rng.uniform(-2.0, 80.0), np.inf]),  # gap
            rng.uniform(0.0, 30.0),  # lead_v
            int(rng.integers(2, 40)),
            float(rng.choice([0.05, 0.1])),
            lim,
        )
        assert np.array_equal(following_speed(*args), _following_speed_by_clip_command(*args))
