"""One problem declaration, two transcriptions: every solver's plan meets every constraint
of the problem (:func:`tests.helpers.assert_feasible`), on the same problems."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from tests.helpers import SOLVERS, assert_feasible, lane_change_problem, make_mpc_spec, solve

from muacp.models.prediction import constant_velocity

MARGIN = 0.8


def _traffic(n: int) -> list[np.ndarray]:
    """A slower car in the target lane ahead and a faster one behind."""
    return [
        constant_velocity(np.array([6.0, 1.85, 0.0, 14.0]), n, 0.05),
        constant_velocity(np.array([-9.0, 2.5, 0.0, 15.5]), n, 0.05),
    ]


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("model", ["exact", "small_angle"])
def test_lane_change_between_two_cars_is_feasible(solver, model):
    spec = make_mpc_spec(horizon=20, slots=3, model=model)
    problem = lane_change_problem(spec, _traffic(20), MARGIN)
    assert_feasible(solve(solver, spec, problem), problem, spec)


@pytest.mark.parametrize("solver", SOLVERS)
def test_free_lane_change_is_feasible(solver):
    spec = make_mpc_spec(horizon=15, slots=2)
    problem = lane_change_problem(spec, [], MARGIN)
    assert_feasible(solve(solver, spec, problem), problem, spec)


@pytest.mark.parametrize("solver", SOLVERS)
def test_speed_cap_is_kept(solver):
    """Behind traffic the speed is capped below the start speed's reach: the cap binds."""
    spec = make_mpc_spec(horizon=20, slots=2)
    problem = lane_change_problem(spec, [], MARGIN)
    cap = np.full(21, 15.0) - 0.2 * np.arange(21) * 0.05
    problem = replace(problem, v_cap=cap, zref=problem.zref + [0.0, 0.0, 0.0, 2.0])
    sol = solve(solver, spec, problem)
    assert_feasible(sol, problem, spec)
    assert np.any(sol.states[1:, 3] > cap[1:] - 1e-3)  # binding somewhere


@pytest.mark.parametrize("solver", SOLVERS)
def test_regularized_problem_is_feasible(solver):
    spec = replace(make_mpc_spec(horizon=20, slots=3), regularizer=True)
    problem = replace(
        lane_change_problem(spec, _traffic(20)[1:], MARGIN), regularizer=(50.0, 0.6, 0.7)
    )
    assert_feasible(solve(solver, spec, problem), problem, spec)
