"""One SQP iteration of the fast path as one compiled CasADi function.

:mod:`muacp.planning.sqp` linearizes the problem at every iterate: the rollout of eq. (2)
(or eq. 11) with its sensitivity ``S = dZ/dU``, the separating planes of eq. (14) for every
(neighbour, step) pair, the cost of eq. (16) (and eq. 17's regularizer) with its gradient
condensed onto the inputs, ``g = S' Q_z e + Q_u U + D' Q_du D U``, the gap of every corner
to its pair's plane with the coefficients of its Jacobian ``[n_x, n_y, n . R'(phi_k) c_i]``
(times ``S_k``), the reach of each step inside the trust region, and the hard rows of
eq. (7)-(9) (road / corridor edges, heading, speed, rates) with their Jacobian. This module
states all of that once, as a CasADi MX function over the same symbolic model, cost and
planes (the rollout and :func:`muacp.planning.planes.pair_function` are embedded, not
restated), and has CasADi generate its C code, compiled by
:func:`muacp.planning.compiled.compiled` (built once, cached by hash). An iteration is then
one call of this function, the choice of the plane rows that can bind, two dense products
(the Gauss-Newton Hessian ``S' Q_z S + Q_u + D' Q_du D`` and the chosen rows' Jacobian,
NumPy's BLAS: CasADi's generated ``mtimes`` is a plain sparse loop, several times slower
on these dense ``2N x 4N`` products) and the QP.

Without a compiler :func:`iteration_functions` gives None and the fast path keeps its
NumPy linearization (the same numbers to round-off: the sums run in another order).
"""

from __future__ import annotations

import hashlib

import casadi as ca
import numpy as np

from muacp.planning.compiled import compiled_together
from muacp.planning.planes import pair_function
from muacp.planning.problem import MPCSpec, input_bounds

OUTPUTS = ("states", "sens", "cost", "grad", "gaps", "normals", "dphi", "reach", "hard", "hard_jac")
"""The function's outputs, in order (see :func:`linearization_function`)."""


def _rows(mat: ca.MX, start: int, every: int) -> ca.MX:
    """Rows ``start, start + every, ...`` of ``mat``."""
    return mat[start::every, :]


def _tracking_cost(
    spec: MPCSpec, u: ca.MX, zs: ca.MX, sens: ca.MX, zref: ca.MX, du: ca.MX, diff: np.ndarray
) -> tuple[ca.MX, ca.MX]:
    """Eq. (16): tracking, inputs and their differences, and the gradient condensed onto the
    inputs (the Hessian's dense product is BLAS's, outside: see the module docstring)."""
    n, w = spec.horizon, spec.weights
    wz = ca.DM(np.tile(w.q_z, n))
    wu, wdu = ca.DM(np.tile(w.q_u, n)), ca.DM(np.tile(w.q_du, n))
    err = zs - zref
    cost = ca.dot(wz * err, err) + ca.dot(wu * u, u) + ca.dot(wdu * du, du)
    grad = ca.mtimes(sens.T, wz * err) + wu * u + ca.mtimes(ca.DM(diff.T), wdu * du)
    return cost, grad


def _hard_rows(
    spec: MPCSpec, x: ca.MX, s_t: list[ca.MX], du: ca.MX, diff: np.ndarray
) -> tuple[ca.MX, ca.MX]:
    """The hard rows and their Jacobian, transposed: road / corridor edges (the corner that
    reaches furthest up, then down), heading, speed, rates."""
    n = spec.horizon
    half_l = spec.geometry.length / 2
    up = ca.if_else(x[2, :] >= 0.0, 1.0, -1.0) * half_l  # (1, N)
    hard = ca.vertcat(
        (x[1, :] + up * x[2, :]).T, (x[1, :] - up * x[2, :]).T, x[2, :].T, x[3, :].T, du
    )
    up_cols = ca.repmat(up, 2 * n, 1)
    hard_jac = ca.horzcat(
        s_t[1] + up_cols * s_t[2], s_t[1] - up_cols * s_t[2], s_t[2], s_t[3], ca.DM(diff.T)
    )
    return hard, hard_jac


def linearization_function(
    spec: MPCSpec, sensitivity: ca.Function, corners: np.ndarray, exact: bool = True
) -> ca.Function:
    """The linearization of the fast path at an iterate, as one MX function (uncompiled).

    Inputs: the inputs ``U`` ``(2N,)``, the initial state ``z0`` ``(4,)``, on a curved spec
    the curvatures ``(N,)``; the neighbour poses ``(3, M N)`` and half extents ``(2, M N)``
    (columns ``j N + k``), the margins ``(M N,)``; the reference ``z_ref`` of steps
    ``1..N`` ``(4N,)``, the previous input ``(2,)``, the trust radius; with the regularizer
    its weight ``alpha`` and the response ratios ``(2N,)`` (tiled per step).

    Outputs (:data:`OUTPUTS`): the states ``(4N,)`` (step-major) and their sensitivity,
    transposed, ``(2N, 4N)``; the cost of eq. (16) (and 17) and its gradient ``(2N,)``; the gaps of
    every corner against its pair's plane less the required support ``(4, M N)``, the
    planes' unit normals ``(2, M N)`` and each corner's ``n . dp/dphi`` ``(4, M N)``; the
    reach of a pair at each step inside the trust region ``(N,)``; the hard rows ``(6N,)``
    (upper and lower road edge rows, heading, speed, input differences) and their
    Jacobian, transposed, ``(2N, 6N)``; with the regularizer the Jacobian of the mismatch
    ``z_hat - z`` ``(4N, 2N)``. ``exact``: the planes that prove the
    distance, else the separating axes (:func:`muacp.planning.planes.pair_function`)."""
    n, m = spec.horizon, spec.slots
    u = ca.MX.sym("U", 2 * n)
    z0 = ca.MX.sym("z0", 4)
    kappa = ca.MX.sym("kappa", n)
    nb = ca.MX.sym("nb", 3, m * n)
    nb_half = ca.MX.sym("nb_half", 2, m * n)
    margins = ca.MX.sym("margins", m * n)
    zref = ca.MX.sym("zref", 4 * n)
    u_prev = ca.MX.sym("u_prev", 2)
    trust = ca.MX.sym("trust")
    alpha = ca.MX.sym("alpha")
    ratios = ca.MX.sym("ratios", 2 * n)
    curv = [kappa] if spec.curved else []
    zs, sens = sensitivity(u, z0, *curv)
    x = ca.reshape(zs, 4, n)  # column k: the state of step k + 1
    diff = np.eye(2 * n) - np.eye(2 * n, k=-2)
    du = u - ca.vertcat(u_prev, u[: 2 * n - 2])
    cost, grad = _tracking_cost(spec, u, zs, sens, zref, du, diff)
    inputs = [u, z0, *curv, nb, nb_half, margins, zref, u_prev, trust]
    extra = []
    if spec.regularizer:  # eq. (17): alpha ||z_hat - z||^2_W, Gauss-Newton as well
        z_hat, s_hat = sensitivity(u * ratios, z0, *curv)
        wreg = ca.DM(np.tile(spec.regularizer_weights, n))
        mismatch = z_hat - zs
        jm = s_hat * ca.repmat(ratios.T, 4 * n, 1) - sens
        cost += alpha * ca.dot(wreg * mismatch, mismatch)
        grad += alpha * ca.mtimes(jm.T, wreg * mismatch)
        inputs += [alpha, ratios]
        extra = [jm]
    # the planes of every pair (column j N + k: slot j, step k + 1)
    half = np.array([spec.geometry.length / 2, spec.geometry.width / 2])
    planes = pair_function(exact).map(f"pairs_{m * n}", "serial", m * n, [3], [])
    normals, support = planes(ca.repmat(x[:3, :], 1, m), nb, nb_half, ca.DM(half))
    required = support + margins.T  # (1, M N)
    nx, ny = normals[0, :], normals[1, :]
    c, s = ca.repmat(ca.cos(x[2, :]), 1, m), ca.repmat(ca.sin(x[2, :]), 1, m)  # (1, M N)
    px, py = ca.repmat(x[0, :], 1, m), ca.repmat(x[1, :], 1, m)
    gaps, dphi = [], []
    for cx, cy in corners:
        gaps.append(nx * (px + c * cx - s * cy) + ny * (py + s * cx + c * cy) - required)
        dphi.append(nx * (-s * cx - c * cy) + ny * (c * cx - s * cy))  # n . dp/dphi
    # the sensitivity of x, y, phi, v at each step, transposed (2N, N)
    s_t = [_rows(sens, d, 4).T for d in range(4)]
    # how far a step inside the trust box can move a corner's gap, per step
    lo_u, hi_u = (np.tile(b, n) for b in input_bounds(spec.limits))
    box = ca.fmin(trust, ca.fmax(u - ca.DM(lo_u), ca.DM(hi_u) - u))
    radius = float(np.hypot(spec.geometry.length, spec.geometry.width) / 2)
    reach = ca.mtimes((ca.fabs(s_t[0]) + ca.fabs(s_t[1]) + radius * ca.fabs(s_t[2])).T, box)
    hard, hard_jac = _hard_rows(spec, x, s_t, du, diff)
    # the sensitivity transposed: CasADi's column-major buffer is then S row by row
    outputs = [zs, sens.T, cost, grad, ca.vertcat(*gaps), normals, ca.vertcat(*dphi), reach]
    outputs += [hard, hard_jac, *extra]
    digest = hashlib.sha256(repr((spec, exact)).encode()).hexdigest()[:12]
    return ca.Function(f"fast_iteration_{digest}", inputs, outputs)


def iteration_functions(
    spec: MPCSpec, sensitivity: ca.Function, corners: np.ndarray
) -> dict[bool, ca.Function | None]:
    """:func:`linearization_function` at the exact planes (True) and the separating axes
    (False), compiled to C into one library (:func:`muacp.planning.compiled.compiled_together`:
    the rollout they share is compiled once); None each where they cannot be (no compiler,
    ``MUACP_COMPILE=0``, a failed build): the fast path then linearizes with NumPy."""
    fns = [linearization_function(spec, sensitivity, corners, exact) for exact in (True, False)]
    digest = hashlib.sha256(repr(spec).encode()).hexdigest()[:12]
    built = compiled_together(f"fast_iterations_{digest}", fns)
    return {
        exact: None if b is fn else b
        for exact, fn, b in zip((True, False), fns, built, strict=True)
    }
