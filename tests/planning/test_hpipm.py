"""The fast path's QP stated stage by stage (:mod:`muacp.planning.hpipm`): the same
condensed objective, and HPIPM's step equal to DAQP's on the condensed QP."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from tests.helpers import lane_change_problem, make_mpc_spec

from muacp.models.prediction import constant_velocity
from muacp.planning.hpipm import NX, HpipmQP, stage_qp, structure
from muacp.planning.qp import solve_dense
from muacp.planning.sqp import FastMPC, Fixed, dense_qp

pytestmark = pytest.mark.skipif(not ca.has_conic("hpipm"), reason="CasADi without HPIPM")


def _qp():
    """A linearization at zero inputs behind a slower car in the ego's lane (its margin is
    violated along the horizon: the QP relaxes it) and beside one in the target lane."""
    spec = make_mpc_spec(horizon=10, slots=2)
    n = spec.horizon
    nbs = [
        constant_velocity(np.array([6.0, 5.55, 0.0, 12.0]), n, spec.dt),
        constant_velocity(np.array([2.0, 1.9, 0.0, 15.0]), n, spec.dt),
    ]
    p = lane_change_problem(spec, nbs, 0.8)
    fast = FastMPC(spec, compiled=False)
    fixed = Fixed(
        np.asarray(p.u_prev, float),
        np.asarray(p.zref, float),
        np.asarray(p.active, bool),
        fast._bounds(p.y_bounds, p.v_cap),
    )
    u = np.zeros(2 * n)
    states, sens = fast._rollout(u, p.z0)
    planes = fast._planes(states, p.nb_poses, p.nb_half, np.asarray(p.margins, float))
    lin = fast._linearize(u, (states, sens), fixed, planes)
    trust = 0.5
    lbx, ubx = np.maximum(fast._lbu - u, -trust), np.minimum(fast._ubu - u, trust)
    return spec, lin, fixed, dense_qp(lin, lbx, ubx)


def test_the_stage_qp_condenses_to_the_dense_one():
    spec, lin, fixed, qp = _qp()
    assert qp.slack_keys.size > 0  # slacks are in it
    st = stage_qp(spec, lin, fixed, qp)
    n = spec.horizon
    _nx, nu, _ng = structure(spec)
    width = NX + nu[0]
    # the stage variables of an input step dU (dynamics met, slacks 0)
    t = np.zeros((st.q.size, 2 * n))
    s = lin.sens.reshape(n, 4, 2 * n)
    for k in range(n + 1):
        o = k * width
        if k > 0:
            t[o : o + 4] = s[k - 1]
            t[o + 4 : o + 6, 2 * (k - 1) : 2 * k] = np.eye(2)
        if k < n:
            t[o + NX : o + NX + 2, 2 * k : 2 * k + 2] = np.eye(2)
    np.testing.assert_allclose(t.T @ st.h @ t, lin.hess, rtol=1e-9, atol=1e-8)
    np.testing.assert_allclose(t.T @ st.q, lin.grad, rtol=1e-9, atol=1e-8)
    dyn = np.concatenate(
        [
            np.arange(k * (NX + 4 * spec.slots + 6), k * (NX + 4 * spec.slots + 6) + NX)
            for k in range(n)
        ]
    )
    assert np.abs(st.a[dyn] @ t).max() < 1e-9  # dU's stage variables meet the dynamics


def test_hpipm_finds_daqps_step():
    spec, lin, fixed, qp = _qp()
    x, ok, _lam = solve_dense(qp.h, qp.g, qp.a, qp.bounds, qp.box)
    st = stage_qp(spec, lin, fixed, qp)
    hpipm = HpipmQP(spec)
    v, ok_h = hpipm.solve(hpipm.arguments(st))
    assert ok and ok_h
    np.testing.assert_allclose(v[st.inputs], x[: 2 * spec.horizon], atol=1e-5)
