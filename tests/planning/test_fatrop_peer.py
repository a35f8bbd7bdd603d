"""The fatrop peer of the benchmark: the IPOPT MPC's problem stated stage by stage, mapped
back onto its decision vector, and a plan that meets every constraint."""

from __future__ import annotations

from dataclasses import replace

import casadi as ca
import numpy as np
import pytest
from tests.helpers import assert_feasible, ipopt_start, lane_change_problem, make_mpc_spec

from muacp.models.prediction import constant_velocity
from muacp.planning.fatrop_peer import FatropMPC, layout, stage_sizes
from muacp.planning.mpc import OBCAMPC

pytestmark = pytest.mark.skipif(not ca.has_nlpsol("fatrop"), reason="CasADi without fatrop")


def _spec(n=12, m=2):
    return replace(make_mpc_spec(horizon=n, slots=m), solver="reference")


def test_the_layout_is_a_permutation_with_the_copies_beside_it():
    spec = _spec()
    nx, nu, ng = stage_sizes(spec)
    where, copies, sources, rows = layout(spec)
    n_stage = sum(nx) + sum(nu)
    assert n_stage == where.size + 2 * copies.size  # every variable once, plus u_{k-1}
    taken = np.concatenate([where, copies, copies + 1])
    assert np.array_equal(np.sort(taken), np.arange(n_stage))
    n_rows = sum(ng) + sum(nx[1:])
    assert rows.size == n_rows - 2 * spec.horizon  # all but the copies' gap rows
    assert np.unique(rows).size == rows.size and rows.max() < n_rows
    # a decision vector's inputs reach the copies of the next stage
    x = np.arange(where.size, dtype=float)
    v = FatropMPC(spec).to_stages(x, np.array([-1.0, -2.0]))
    assert np.array_equal(v[where], x)
    assert np.array_equal(v[copies[0] : copies[0] + 2], [-1.0, -2.0])
    b = 4 + 2 * spec.block_x  # block of step 3: u_2
    assert np.array_equal(v[copies[3] : copies[3] + 2], x[b : b + 2])


@pytest.mark.slow
def test_fatrop_meets_every_constraint_and_finds_ipopts_plan():
    spec = _spec(15, 2)
    nbs = [
        constant_velocity(np.array([6.0, 1.85, 0.0, 14.0]), 15, 0.05),
        constant_velocity(np.array([-9.0, 2.5, 0.0, 15.5]), 15, 0.05),
    ]
    p = lane_change_problem(spec, nbs, 0.8)
    ipopt = OBCAMPC(spec)
    start = ipopt_start(ipopt, p)
    ref = ipopt.solve(p, start)
    sol = FatropMPC(spec).solve(p, start)
    assert_feasible(sol, p, spec)  # dynamics, bounds, rates, road, Shapely margins
    assert ref.success
    np.testing.assert_allclose(sol.inputs, ref.inputs, atol=5e-3)
    assert sol.cost == pytest.approx(ref.cost, abs=1e-2 * max(1.0, abs(ref.cost)))
