"""The fast path's dense QP (:func:`muacp.planning.qp.solve_dense`, DAQP) against a hand
solution and SciPy's interior-point solver, and its answer when there is no solution."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import Bounds, LinearConstraint, minimize

from muacp.planning.qp import solve_dense

INF = np.inf


def test_a_hand_solved_qp():
    # min 1/2 |x|^2 + x1 + x2  s.t.  x1 + x2 >= 1, x in [-5, 5]^2: the unconstrained
    # minimum (-1, -1) violates the row; on x1 + x2 = 1 by symmetry x = (0.5, 0.5)
    x, ok, _lam = solve_dense(
        np.eye(2),
        np.ones(2),
        np.array([[1.0, 1.0]]),
        (np.array([1.0]), np.array([INF])),
        (np.full(2, -5.0), np.full(2, 5.0)),
    )
    assert ok
    np.testing.assert_allclose(x, [0.5, 0.5], atol=1e-12)


def test_box_bounds_bind_without_rows():
    x, ok, _lam = solve_dense(
        np.diag([1.0, 4.0]),
        np.array([-3.0, 8.0]),
        np.zeros((0, 2)),
        (np.zeros(0), np.zeros(0)),
        (np.array([-1.0, -1.0]), np.array([1.0, 1.0])),
    )
    # unconstrained (3, -2): each coordinate clipped to its bound (H is diagonal)
    assert ok
    np.testing.assert_allclose(x, [1.0, -1.0], atol=1e-12)


@pytest.mark.parametrize("seed", range(6))
def test_random_qps_match_scipy(seed):
    rng = np.random.default_rng(seed)
    n, m = 8, 12
    root = rng.normal(size=(n, n))
    h = root @ root.T + 0.5 * np.eye(n)
    g = rng.normal(size=n) * 3.0
    a = rng.normal(size=(m, n))
    centre = rng.normal(size=n) * 0.2  # a feasible point: every row holds there
    lo = a @ centre - rng.uniform(0.0, 1.0, m)
    hi = a @ centre + rng.uniform(0.0, 1.0, m)
    lo[:3], hi[3:6] = -INF, INF  # one-sided rows too
    box = (np.full(n, -1.0), np.full(n, 1.0))
    x, ok, _lam = solve_dense(h, g, a, (lo, hi), box)
    ref = minimize(
        lambda v: 0.5 * v @ h @ v + g @ v,
        centre,
        jac=lambda v: h @ v + g,
        hess=lambda v: h,
        method="trust-constr",
        constraints=[LinearConstraint(a, lo, hi)],
        bounds=Bounds(*box),
        options={"gtol": 1e-12, "xtol": 1e-14, "maxiter": 5000},
    )
    assert ok
    assert np.all(a @ x >= lo - 1e-9) and np.all(a @ x <= hi + 1e-9)
    assert np.all(x >= box[0] - 1e-12) and np.all(x <= box[1] + 1e-12)
    np.testing.assert_allclose(x, ref.x, atol=1e-5)


def test_an_infeasible_qp_is_reported():
    # x1 + x2 >= 3 cannot hold inside the unit box
    _, ok, _lam = solve_dense(
        np.eye(2),
        np.zeros(2),
        np.array([[1.0, 1.0]]),
        (np.array([3.0]), np.array([INF])),
        (np.full(2, -1.0), np.full(2, 1.0)),
    )
    assert not ok
