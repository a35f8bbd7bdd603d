"""The fast path: same plans as IPOPT on small problems, every constraint met at the true
rollout, and the fallback to IPOPT when it cannot be trusted."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from tests.helpers import ipopt_start, lane_change_problem, make_mpc_spec

from muacp.models.footprint import corners_of, polygon
from muacp.models.prediction import constant_velocity
from muacp.models.vehicle import MODELS
from muacp.planning.factory import make_planners
from muacp.planning.interface import Outcome, PlannerInput
from muacp.planning.mpc import OBCAMPC
from muacp.planning.obca import separating_axes, separating_planes
from muacp.planning.sqp import FastMPC
from muacp.sensing import Detection
from muacp.simulation.simulator import initial_state

MARGIN = 0.8
HALF = np.array([2.25, 0.9])


def _problem(spec, nbs):
    return lane_change_problem(spec, nbs, MARGIN)


def _reference_solve(spec, p):
    mpc = OBCAMPC(replace(spec, solver="reference"))
    return mpc.solve(p, ipopt_start(mpc, p))


def test_separating_axes_bound_the_distance():
    rng = np.random.default_rng(5)
    ego = np.column_stack([rng.uniform(-5, 5, 30), rng.uniform(-3, 3, 30), rng.uniform(-1, 1, 30)])
    nb = np.column_stack([rng.uniform(-5, 5, 30), rng.uniform(-3, 3, 30), rng.uniform(-1, 1, 30)])
    normal, gap, support = separating_axes(ego, HALF, nb[None], HALF[None])
    for k in range(30):
        d = polygon(*ego[k], 4.5, 1.8).distance(polygon(*nb[k], 4.5, 1.8))
        assert np.linalg.norm(normal[0, k]) == pytest.approx(1.0)
        if gap[0, k] > 0:
            assert gap[0, k] <= d + 1e-9  # a lower bound on the true distance
        corners = polygon(*nb[k], 4.5, 1.8).exterior.coords
        assert support[0, k] == pytest.approx(max(normal[0, k] @ np.array(c) for c in corners))


@pytest.mark.parametrize("model", ["exact", "small_angle"])
def test_fast_path_reaches_the_reference_plan(model):
    spec = make_mpc_spec(horizon=20, slots=3, model=model)
    nbs = [
        constant_velocity(np.array([6.0, 1.85, 0.0, 14.0]), 20, 0.05),
        constant_velocity(np.array([-9.0, 2.5, 0.0, 15.5]), 20, 0.05),
    ]
    p = _problem(spec, nbs)
    ref = _reference_solve(spec, p)
    fast = FastMPC(spec).solve(p, np.zeros((20, 2)))
    assert ref.success and fast.success, (ref.status, fast.status)
    np.testing.assert_allclose(fast.inputs, ref.inputs, atol=0.02)
    np.testing.assert_allclose(fast.states, ref.states, atol=0.05)
    # constraint checks on the fast plan itself: dynamics, limits, Shapely margins
    lim, step = spec.limits, MODELS[model]
    z, u = fast.states, fast.inputs
    for s in range(20):
        assert z[s + 1] == pytest.approx(step(z[s], u[s], spec.geometry, spec.dt), abs=1e-9)
    du = np.diff(np.vstack([np.zeros(2), u]), axis=0)
    assert np.all(np.abs(du[:, 0]) <= lim.da_max + 1e-6)
    assert np.all(np.abs(du[:, 1]) <= lim.ddelta_max * spec.dt + 1e-6)
    for nb in nbs:
        for s in range(1, 21):
            gap = polygon(*z[s, :3], 4.5, 1.8).distance(polygon(*nb[s, :3], 4.5, 1.8))
            assert gap >= MARGIN - 1e-3, (s, gap)


def test_fast_path_with_the_motion_regularizer_reaches_the_ipopt_plan():
    """Eq. (17) on the fast path: with the response ratios of a slippery road the plan is
    IPOPT's regularized one, and not the plain plan."""
    spec = replace(make_mpc_spec(horizon=20, slots=3), regularizer=True)
    nbs = [constant_velocity(np.array([-9.0, 2.5, 0.0, 15.5]), 20, 0.05)]
    p = _problem(spec, nbs)
    motion = (500.0, 0.6, 0.7)
    ref = _reference_solve(spec, replace(p, regularizer=motion))
    fast = FastMPC(spec).solve(replace(p, regularizer=motion), np.zeros((20, 2)))
    plain = FastMPC(spec).solve(p, np.zeros((20, 2)))
    assert ref.success and fast.success and plain.success
    gap_ref = np.abs(fast.inputs - ref.inputs).max()
    gap_plain = np.abs(plain.inputs - ref.inputs).max()
    assert gap_ref < 0.005 and gap_plain > 0.02, (gap_ref, gap_plain)


def _penalized_objective(spec, p, states, inputs, nbs):
    """Eq. (16) plus the exact penalties of the soft margins and road edges, as the IPOPT
    MPC states them, from the plan alone (Shapely distances)."""
    w, n = spec.weights, spec.horizon
    err = states[1:] - p.zref[1:]
    du = np.diff(np.vstack([p.u_prev, inputs]), axis=0)
    cost = np.sum(err**2 * w.q_z) + np.sum(inputs**2 * w.q_u) + np.sum(du**2 * w.q_du)
    for nb in nbs:
        for s in range(1, n + 1):
            gap = polygon(*states[s, :3], 4.5, 1.8).distance(polygon(*nb[s, :3], 4.5, 1.8))
            assert gap > 0, "apart boxes only: Shapely gives no penetration depth"
            sigma = max(MARGIN - gap, 0.0)
            cost += w.margin_slack * (sigma + sigma**2)
    lo, hi = p.y_bounds  # centre bounds: the edges are half a width further out
    ys = corners_of(states[1:], 4.5, 1.8)[..., 1]
    edge = np.maximum(np.maximum(lo - 0.9 - ys.min(axis=1), ys.max(axis=1) - hi - 0.9), 0.0)
    return cost + w.road_slack * np.sum(edge + edge**2)


@pytest.mark.parametrize("start", [[2.0, 3.2, 0.0, 15.0], [-2.0, 3.5, 0.0, 16.0]])
def test_fast_path_relaxes_an_impossible_margin_as_ipopt_does(start):
    """A neighbour too close for the 0.8 m margin: like the IPOPT MPC (eq. 14a with slack)
    the fast path returns the plan that intrudes least, flagged ``:soft``; its penalized
    objective is no worse than IPOPT's, and every hard limit still holds."""
    spec = make_mpc_spec(horizon=15, slots=2)
    nbs = [constant_velocity(np.array(start), 15, 0.05)]
    p = _problem(spec, nbs)
    fast = FastMPC(spec).solve(p, np.zeros((15, 2)))
    ref = _reference_solve(spec, p)
    assert fast.success and fast.status.endswith(":soft") and ref.success
    ours = _penalized_objective(spec, p, fast.states, fast.inputs, nbs)
    theirs = _penalized_objective(spec, p, ref.states, ref.inputs, nbs)
    assert ours <= 1.01 * theirs
    lim, du = spec.limits, np.diff(np.vstack([np.zeros(2), fast.inputs]), axis=0)
    assert np.all(np.abs(fast.states[1:, 2]) <= lim.phi_max + 1e-6)
    assert np.all(np.abs(du[:, 0]) <= lim.da_max + 1e-6)
    assert np.all(np.abs(du[:, 1]) <= lim.ddelta_max * spec.dt + 1e-6)


def test_fast_path_refuses_a_hard_limit_it_cannot_meet():
    """Starting beyond the heading bound, no input meets eq. (8) at the next step: that is
    not relaxed, the fast path says it failed."""
    spec = make_mpc_spec(horizon=15, slots=2)
    p = _problem(spec, [constant_velocity(np.array([20.0, 1.85, 0.0, 15.0]), 15, 0.05)])
    p = replace(p, z0=np.array([0.0, 5.55, 0.9, 15.0]))
    assert not FastMPC(spec).solve(p, np.zeros((15, 2))).success


def test_planner_falls_back_to_ipopt(scenario):
    """The FV's heading is beyond the bound: the fast path fails, IPOPT answers."""
    sc = scenario
    assert sc.solver.name == "fast"
    fv = make_planners(sc)["fv"]
    ego = initial_state(sc, "fv") + np.array([0.0, 0.0, 0.9, 0.0])
    lv = Detection("lv", initial_state(sc, "lv"), 4.5, 1.8, 1.0, "fv")
    out = fv.plan(PlannerInput(0, ego, np.zeros(2), (lv,), ()))
    assert out.status.fallback and out.status.solver in ("ipopt", "reference")
    normal = make_planners(sc)["fv"].plan(
        PlannerInput(0, initial_state(sc, "fv"), np.zeros(2), (lv,), ())
    )
    assert normal.status.solver == "fast" and not normal.status.fallback
    assert normal.status.outcome is Outcome.OK
    assert normal.solve_time_s > 0


def test_planes_prove_the_shapely_distance():
    """Apart, the gap along the plane's normal is the true distance (Shapely); both the
    closed-form CasADi planes of the fast path and the NumPy corner-to-edge reference give
    it."""
    spec = make_mpc_spec(horizon=12, slots=3)
    fast = FastMPC(spec)
    rng = np.random.default_rng(2)
    ego = np.column_stack(
        [rng.uniform(-8, 8, 12), rng.uniform(-4, 4, 12), rng.uniform(-1, 1, 12), np.ones(12)]
    )
    nb = rng.uniform([-8, -4, -1], [8, 4, 1], (3, 12, 3))
    nb_half = np.array([[2.4, 1.0], [2.25, 0.9], [3.0, 1.2]])
    n_ca, req = fast._planes(ego, nb, nb_half, np.zeros((3, 12)))
    n_np, sup_np = separating_planes(ego[:, :3], HALF, nb, nb_half)
    np.testing.assert_allclose(n_ca, n_np, atol=1e-9)
    np.testing.assert_allclose(req, sup_np, atol=1e-9)
    # the cheaper closed-form axes of the first linearization: the NumPy separating axes
    n_ax, req_ax = fast._planes(ego, nb, nb_half, np.zeros((3, 12)), exact=False)
    n_sat, _, sup_sat = separating_axes(ego[:, :3], HALF, nb, nb_half)
    np.testing.assert_allclose(n_ax, n_sat, atol=1e-9)
    np.testing.assert_allclose(req_ax, sup_sat, atol=1e-9)
    checked = 0
    for j in range(3):
        for k in range(12):
            pe = polygon(*ego[k, :3], 4.5, 1.8)
            po = polygon(*nb[j, k], 2 * nb_half[j, 0], 2 * nb_half[j, 1])
            gap = min(n_np[j, k] @ c for c in np.array(pe.exterior.coords)) - sup_np[j, k]
            if pe.distance(po) > 0:
                assert gap == pytest.approx(pe.distance(po), abs=1e-9)
                checked += 1
            else:
                assert gap <= 1e-9
    assert checked > 10


@pytest.mark.parametrize("solver", ["fast", "ipopt"])
def test_road_edges_hold_the_corners_not_only_the_centre(solver):
    """Heading for the bottom edge at 0.12 rad and pulled towards y = 0 by the reference:
    the plan may bring the car up to the edge but no corner beyond it (the rows bound
    ``y -+ (L/2) phi``, conservatively). A centre-only bound (y >= 0.9) would let a corner
    out by about (L/2) |sin(phi)|."""
    spec = make_mpc_spec(horizon=20, slots=2)
    p = _problem(spec, [])
    zref = np.column_stack(
        [15.0 * 0.05 * np.arange(21), np.zeros(21), np.zeros(21), np.full(21, 15.0)]
    )
    p = replace(p, z0=np.array([0.0, 2.2, -0.12, 15.0]), zref=zref)
    if solver == "fast":
        sol = FastMPC(spec).solve(p, np.zeros((20, 2)))
    else:
        sol = _reference_solve(spec, p)
    assert sol.success
    lowest = corners_of(sol.states, 4.5, 1.8)[..., 1].min(axis=1)
    assert lowest.min() >= -0.005  # the road slack's share, at 2e5 per metre
    binding = lowest < 0.05  # the reference pulls the car onto the edge
    assert binding.sum() >= 5
    # while it still turns, the corner, not the centre, is what the edge holds: the centre
    # stays more than 10 cm inside the centre-only bound y = 0.9
    assert np.any(sol.states[binding, 1] - 0.9 > 0.1)


@pytest.mark.parametrize("start", [[2.0, 3.2, 0.0, 15.0], [-2.0, 3.5, 0.0, 16.0]])
def test_warm_started_qps_give_the_cold_plan(start, monkeypatch):
    """``solver.qp_warm_start``: every QP after a solve's first starts from the last one's
    multipliers (matched by row), and the plan is as good as the cold one: here, with soft
    margins, where most rows bind, the penalized objective (slack weight ``margin_slack``
    1e5 against tracking weights of 0.1-100) is flat along some inputs, and a warm-started
    QP stops at another point of its optimum within DAQP's tolerances (the same QP
    objective to round-off), so the plans agree to the SQP's step tolerance (1e-4), not to
    round-off."""
    from muacp.config import SolverSettings
    from muacp.planning import sqp

    spec = make_mpc_spec(horizon=15, slots=2)
    nbs = [constant_velocity(np.array(start), 15, 0.05)]
    p = _problem(spec, nbs)
    starts = []
    inner = sqp.solve_dense

    def spy(h, g, a, bounds, box, dual_start=None, limits=None):
        starts.append(dual_start)
        if dual_start is not None:
            assert dual_start.shape == (h.shape[0] + a.shape[0],)
        return inner(h, g, a, bounds, box, dual_start, limits)

    monkeypatch.setattr(sqp, "solve_dense", spy)
    cold = FastMPC(spec, SolverSettings(qp_warm_start=False)).solve(p, np.zeros((15, 2)))
    assert all(s is None for s in starts)
    starts.clear()
    warm = FastMPC(spec, SolverSettings(qp_warm_start=True)).solve(p, np.zeros((15, 2)))
    assert starts[0] is None and len(starts) > 1
    assert all(s is not None for s in starts[1:])
    assert any(np.any(s != 0) for s in starts[1:])  # binding rows carried over
    assert warm.success and cold.success and warm.status == cold.status
    assert warm.status.endswith(":soft")
    np.testing.assert_allclose(warm.inputs, cold.inputs, atol=1e-3)
    ours = _penalized_objective(spec, p, warm.states, warm.inputs, nbs)
    theirs = _penalized_objective(spec, p, cold.states, cold.inputs, nbs)
    assert ours == pytest.approx(theirs, rel=1e-6)
