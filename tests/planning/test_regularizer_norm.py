"""The motion regularizer of eq. (17): its three norms (``planner.regularizer_norm``) in both
solvers, and ``alpha_t`` scaled to the scenario's reference heavy rain."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from tests.helpers import SOLVERS, make_mpc_spec, make_scenario, solve

from muacp.config import REGULARIZER_NORMS, PlannerSettings, Weights
from muacp.models.vehicle import MODELS
from muacp.planning.factory import make_planners
from muacp.planning.interface import PlannerInput
from muacp.planning.problem import MPCProblem, regularizer_weights
from muacp.scenario import ScenarioError, load_scenario
from muacp.simulation.simulator import initial_state

ALPHA, G_A, G_DELTA = 20.0, 0.6, 0.7
"""The regularizer of the tiny problem: weight and response ratios of a slippery road."""


def test_the_three_norms_by_hand():
    q_z = Weights().q_z
    assert regularizer_weights("unweighted", q_z) == (1.0, 1.0, 1.0, 1.0)
    assert regularizer_weights("q_weighted", q_z) == tuple(float(q) for q in q_z)
    assert regularizer_weights("lateral", q_z) == (0.0, 1.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="^regularizer_norm:"):
        regularizer_weights("l1", q_z)


def _tiny(norm: str):
    """Four steps at 15 m/s asked to speed up and move 0.4 m to the left; no neighbour."""
    spec = replace(
        make_mpc_spec(horizon=4, slots=1),
        regularizer=True,
        regularizer_weights=regularizer_weights(norm, Weights().q_z),
    )
    z0 = np.array([0.0, 1.85, 0.0, 15.0])
    s = np.arange(5)
    zref = np.column_stack([16.0 * 0.05 * s, 1.85 + 0.1 * s, np.zeros(5), 15.0 + 0.5 * s])
    zref[0] = z0  # IPOPT also counts step 0, the SQP does not: make it 0 in both
    problem = MPCProblem(
        z0=z0,
        u_prev=np.zeros(2),
        zref=zref,
        nb_poses=np.tile([-1e3, 0.0, 0.0], (1, 4, 1)),
        nb_half=np.full((1, 2), 0.5),
        margins=np.zeros((1, 4)),
        active=np.zeros(1, dtype=bool),
        y_bounds=(-50.0, 50.0),
        regularizer=(ALPHA, G_A, G_DELTA),
    )
    return spec, problem


def _hand_cost(spec, problem, inputs: np.ndarray, w: tuple[float, ...]) -> tuple[float, float]:
    """Eq. (16) plus ``alpha ||z_hat - z||^2_W``, rolled out step by step with the model
    (``z_hat`` with the inputs scaled by the ratios), and the regularizer's share."""
    step, q = MODELS[spec.model], spec.weights
    z = z_hat = problem.z0
    last, cost, reg = problem.u_prev, 0.0, 0.0
    for k, u in enumerate(inputs):
        z = step(z, u, spec.geometry, spec.dt)
        z_hat = step(z_hat, np.array([G_A * u[0], G_DELTA * u[1]]), spec.geometry, spec.dt)
        cost += np.dot(q.q_z, (z - problem.zref[k + 1]) ** 2)
        cost += np.dot(q.q_u, u**2) + np.dot(q.q_du, (u - last) ** 2)
        reg += ALPHA * np.dot(w, (z_hat - z) ** 2)
        last = u
    return float(cost + reg), float(reg)


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("norm", REGULARIZER_NORMS)
def test_each_norm_gives_the_hand_computed_cost(solver, norm):
    spec, problem = _tiny(norm)
    sol = solve(solver, spec, problem)
    assert sol.success, sol.status
    total, reg = _hand_cost(spec, problem, sol.inputs, spec.regularizer_weights)
    assert reg > 1e-4  # the regularizer does count at the solution
    if sol.x is not None:  # IPOPT's objective also has its road slacks' exact penalty (the
        # slacks sit within its bound tolerance of 0, about -1e-8: -0.008 in all here)
        slack = sol.x[4:].reshape(spec.horizon, spec.block_x)[:, 6]
        total += spec.weights.road_slack * float(np.sum(slack + slack**2))
    assert sol.cost == pytest.approx(total, rel=1e-6)


@pytest.mark.parametrize("norm", REGULARIZER_NORMS)
def test_both_solvers_plan_the_same_with_each_norm(norm):
    spec, problem = _tiny(norm)
    fast, ipopt = solve("fast", spec, problem), solve("ipopt", spec, problem)
    np.testing.assert_allclose(fast.inputs, ipopt.inputs, atol=2e-3)


def test_the_norms_give_different_plans():
    plans = {norm: solve("fast", *_tiny(norm)).inputs for norm in REGULARIZER_NORMS}
    assert np.abs(plans["unweighted"] - plans["q_weighted"]).max() > 1e-3
    assert np.abs(plans["unweighted"] - plans["lateral"]).max() > 1e-3


def test_norm_is_a_validated_planner_setting():
    assert PlannerSettings().regularizer_norm == "unweighted"
    with pytest.raises(ValueError, match="^regularizer_norm:"):
        PlannerSettings(regularizer_norm="huber")
    with pytest.raises(ScenarioError, match="planner.regularizer_norm"):
        load_scenario("rain_3", {"planner.regularizer_norm": "huber"})
    sc = load_scenario("rain_3", {"planner.regularizer_norm": "lateral"})
    (planner, *_) = make_planners(sc, "muacp").values()
    assert planner.spec.regularizer_weights == (0.0, 1.0, 0.0, 0.0)


def _alpha_t(scenario, rain: float) -> float:
    """The ``alpha_t`` the FV's MUACP planner puts into its problem at rain rate ``rain``."""
    planner = make_planners(scenario, "muacp")["fv"]
    seen = []
    solve_once = planner.chain.solve

    def spy(problem, *args):
        seen.append(problem.regularizer[0])
        return solve_once(problem, *args)

    planner.chain.solve = spy
    inp = PlannerInput(0, initial_state(scenario, "fv"), np.zeros(2), (), (), rain_rate=rain)
    planner.plan(inp)
    return seen[0]


def test_alpha_t_is_alpha_at_the_reference_heavy_rain():
    """SPEC 4: ``alpha_t = alpha r_t / rain_ref``, ``weather.rain_ref`` by default (was
    ``alpha`` per mm/h); ``planner.alpha_rain`` still overrides it."""
    from muacp.uncertainty.settings import Schedule, WeatherSettings

    wet = make_scenario(weather=WeatherSettings(rain=Schedule.constant(40.0), rain_ref=50.0))
    assert _alpha_t(wet, 50.0) == pytest.approx(0.1)
    assert _alpha_t(wet, 40.0) == pytest.approx(0.08)
    assert _alpha_t(wet, 0.0) == 0.0
    fixed = replace(wet, planner=PlannerSettings(alpha_rain=40.0))
    assert _alpha_t(fixed, 40.0) == pytest.approx(0.1)
    (rain3, *_) = make_planners(load_scenario("rain_3"), "muacp").values()
    assert rain3.setup.alpha_rain == 50.0
