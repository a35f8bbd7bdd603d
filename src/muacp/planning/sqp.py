"""The fast path of the MPC: sequential quadratic programming with fixed separating planes.

The OBCA constraint of eq. (14) says that some separating plane keeps the two rectangles
``d`` apart. With the plane fixed, it is linear in the ego's corners: for the unit normal
``n_jk`` (pointing from neighbour ``j`` to the ego at step ``k``) and the neighbour's support
``h_jk = max_{p in P_j} n_jk . p``, every ego corner ``c_i`` must satisfy

    n_jk . (p_k + R(phi_k) c_i) >= h_jk + d_jk,                              (fixed plane)

which implies ``dist(P_k, P_j) >= d_jk`` (the full shapes, not circles). Each iteration takes
the planes at the current plan: the direction between the closest points of the two boxes,
which proves their true distance (the best separating axis of
:func:`muacp.planning.obca.separating_axes` when they overlap, and for the first, cheaper
linearization; :func:`muacp.planning.obca.separating_planes` is the NumPy reference). It
then solves the Gauss-Newton QP of eq. (16) in the inputs ``U`` (single shooting: the
states are the model's rollout, eq. 2 or 11, so every iterate is dynamically exact), with
the input, rate, heading, speed and road bounds of eq. (7)-(9) and the linearized plane
constraints, inside a trust region. Margins are soft, exactly as in the
IPOPT MPC (:mod:`muacp.planning.mpc`: eq. 14a with a slack ``sigma >= 0`` costing
``w (sigma + sigma^2)``, ``w`` far above any multiplier, so the plan keeps every margin
whenever it can): a soft row that the iterate violates gets its slack in the QP, so a noisy
box inside the margin still gets the plan that intrudes least instead of no plan. A step
is accepted when the exact merit (cost, the soft rows' penalties, and a heavy penalty on
violated hard rows) decreases, else the trust region shrinks. The plan is returned only
when it meets every hard constraint (inputs, rates, heading, speed, and the road / lane
corridor edges, hard here as the lane corridor asks; IPOPT keeps them soft) at the true rollout
within ``sqp_tolerance``, flagged ``:soft`` when it intrudes into a margin (measured against
the exact planes); anything else (QP failure, no progress, a hard violation) is a failure
and the caller falls back to IPOPT.

Built once per MPC spec: a CasADi function for the rollout and its sensitivity
``S = dZ/dU`` and two for the planes of all pairs (exact and separating axes, closed-form
and mapped over the pairs), called through CasADi's buffer interface, so nothing on the
step path converts matrices; with a C compiler, the whole linearization of an iterate as
one compiled function as well (:mod:`muacp.planning.iteration`), else it is assembled
from ``S`` with NumPy: the
plane constraint of corner ``i`` has gradient ``[n_x, n_y, n . R'(phi_k) c_i] S_k``, the
cost's Gauss-Newton Hessian is ``S^T Q_z S + Q_u + D^T Q_du D``. The QP (dense, ``2N``
inputs and a slack per relaxed pair) is solved by DAQP through its own interface
(:func:`muacp.planning.qp.solve_dense`).
"""

from __future__ import annotations

import functools
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import casadi as ca
import numpy as np

from muacp.config import SolverSettings
from muacp.planning.iteration import iteration_functions
from muacp.planning.planes import plane_function
from muacp.planning.problem import (
    MPCProblem,
    MPCSolution,
    MPCSpec,
    corner_row,
    horizon_cost,
    input_bounds,
    model_step,
    rate_bounds,
    soft_penalty,
    soft_penalty_qp,
    speed_caps,
    state_bounds,
)
from muacp.planning.qp import Buffered, solve_dense

PENALTY = 1.0e5
"""Weight of constraint violations in the merit function."""
EDGE_TOLERANCE = 0.05
"""How far a corner row of an accepted plan may reach beyond the road / corridor [m] (the
pre-collision check's tolerance)."""
ROW_SLACK = 0.1
"""Rows whose bound is this much beyond what the QP's box can reach are still kept [-]."""
LEAST_QP_TIME = 1.0e-6
"""The time limit DAQP gets once the deadline has passed while the QP's rows were built: it
stops at its first look at its clock [s]."""
DEADLINE = "deadline"
"""Status of a fast solve stopped at the planning call's deadline before it had a plan that
meets every hard constraint (a timed-out solve, :attr:`MPCSolution.timed_out`)."""


class Fixed(NamedTuple):
    """What stays fixed over one SQP solve: previous input, reference, active slots and
    the bounds of the rows after the planes (:meth:`FastMPC._bounds`)."""

    u_prev: np.ndarray
    zref: np.ndarray
    active: np.ndarray
    bounds: tuple[np.ndarray, np.ndarray]


@dataclass(frozen=True)
class QPFunctions:
    """What is built once per spec: the rollout with its sensitivity, the separating planes
    and the QP solver."""

    sensitivity: ca.Function
    planes: ca.Function
    axes: ca.Function
    corners: np.ndarray
    iteration: dict[bool, ca.Function | None]
    """The compiled linearization at the exact planes (True) and the separating axes
    (False), :func:`muacp.planning.iteration.iteration_functions`; None without a
    compiler."""


class Linearization(NamedTuple):
    """The problem at one iterate: objective (eq. 16) with gradient and Gauss-Newton
    Hessian in the inputs; constraint rows ``lo <= rows + jac dU (+ sign e) <= hi`` where
    ``column`` names the slack ``e`` of a soft row (-1: hard) and ``weight`` its
    penalty ``w (e + e^2)``; the exact penalty of the soft rows, the largest margin
    intrusion [m] and the largest hard violation at the iterate itself; ``keys`` names
    each row (a plane row by its pair and corner, a hard row by its place) and
    ``pair_keys`` each slack column's pair, so that a QP can start from the multipliers of
    the last one (``solver.qp_warm_start``); ``sens`` the sensitivity ``dZ/dU`` ``(4N, 2N)``
    of the states, so that the QP can also be stated stage by stage
    (:mod:`muacp.planning.hpipm`)."""

    cost: float
    grad: np.ndarray
    hess: np.ndarray
    rows: np.ndarray
    jac: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    column: np.ndarray
    sign: np.ndarray
    weight: np.ndarray
    penalty: float
    intrusion: float
    hard_viol: float
    states: np.ndarray
    keys: np.ndarray
    pair_keys: np.ndarray
    sens: np.ndarray

    @property
    def merit(self) -> float:
        """Objective, soft penalties, and a heavy penalty on hard violations."""
        return self.cost + self.penalty + PENALTY * self.hard_viol


class QPRecord(NamedTuple):
    """What the next QP of a solve can start from: the keys of this QP's rows and of its
    slacks' pairs (:class:`Linearization`), and DAQP's multipliers (the box's: inputs, then
    slacks; then the rows')."""

    keys: np.ndarray
    slack_keys: np.ndarray
    lam: np.ndarray


def _share_arguments(first: Buffered, second: Buffered) -> None:
    """Have ``second`` read ``first``'s argument arrays (two functions of the same inputs:
    the arguments are set once for both)."""
    for i, arg in enumerate(first.args):
        second.buffer.set_arg(i, memoryview(arg))
    second.args = first.args


def _read_only(a: np.ndarray) -> np.ndarray:
    """``a``, no longer writable (shared slices of it go into every linearization)."""
    a.setflags(write=False)
    return a


def _corner_min(gaps: np.ndarray) -> np.ndarray:
    """The least of each pair's four corner gaps, ``(..., 4) -> (...)``: ``gaps.min(-1)``
    (the same numbers: a minimum rounds nothing) in three elementwise calls."""
    return np.minimum(
        np.minimum(gaps[..., 0], gaps[..., 1]), np.minimum(gaps[..., 2], gaps[..., 3])
    )


def _matched(keys: np.ndarray, known: np.ndarray, values: np.ndarray) -> np.ndarray:
    """``values`` of the ``known`` keys at ``keys``, 0 where a key is new (keys unique)."""
    out = np.zeros(keys.size)
    if keys.size == 0 or known.size == 0:
        return out
    order = np.argsort(known)
    at = np.minimum(np.searchsorted(known[order], keys), known.size - 1)
    found = known[order][at] == keys
    out[found] = values[order][at][found]
    return out


def _dual_start(
    start: QPRecord | None, inputs: int, slack_keys: np.ndarray, keys: np.ndarray
) -> np.ndarray | None:
    """The multipliers a QP with these slacks and rows starts from: the last QP's, matched
    by key (the inputs' box by position); None without a last QP."""
    if start is None:
        return None
    box = inputs + start.slack_keys.size
    return np.concatenate(
        [
            start.lam[:inputs],
            _matched(slack_keys, start.slack_keys, start.lam[inputs:box]),
            _matched(keys, start.keys, start.lam[box:]),
        ]
    )


class DenseQP(NamedTuple):
    """The QP of one SQP step as DAQP gets it (:func:`dense_qp`): ``min 1/2 x'hx + g'x``
    s.t. ``lo <= a x <= hi`` (``bounds``) and the box; the variables are the step in the
    inputs, then a slack per relaxed pair. ``rows`` are the kept rows' indices in the
    :class:`Linearization`, ``slack_of`` each kept row's slack (-1: none), ``keys`` and
    ``slack_keys`` their keys (:class:`QPRecord`)."""

    h: np.ndarray
    g: np.ndarray
    a: np.ndarray
    bounds: tuple[np.ndarray, np.ndarray]
    box: tuple[np.ndarray, np.ndarray]
    rows: np.ndarray
    slack_of: np.ndarray
    keys: np.ndarray
    slack_keys: np.ndarray


def dense_qp(lin: Linearization, lbx: np.ndarray, ubx: np.ndarray) -> DenseQP:
    """The QP step in the inputs: ``min 1/2 x'Hx + g'x + 1/2 sum w (e + e^2)`` (eq. 16 and
    its penalties, halved as the Gauss-Newton ``H, g`` are) subject to the linearized rows
    and the trust box ``lbx <= x <= ubx``, where the soft rows that the iterate violates
    are relaxed by their slack ``e >= 0``. Rows that cannot bind inside the box (``|a|_1
    max|x|`` from the bound) are left out."""
    nu = lbx.size
    a, lba, uba = lin.jac, lin.lo - lin.rows, lin.hi - lin.rows
    reach = np.abs(a) @ np.maximum(np.abs(lbx), np.abs(ubx))
    reach += ROW_SLACK
    rows = np.flatnonzero((lba > -reach) | (uba < reach))
    a_k, lo_k, hi_k = a.take(rows, axis=0), lba.take(rows), uba.take(rows)
    col_k, sign_k = lin.column.take(rows), lin.sign.take(rows)
    # only soft rows violated at the iterate get their slack: the zero step (with that
    # violation as slack) is then feasible, and rows that hold now keep holding
    violated = (col_k >= 0) & ((lo_k > 0.0) | (hi_k < 0.0))
    keys = lin.keys.take(rows)
    if not violated.any():
        none = np.zeros(0, int)
        slack_of = np.full(rows.size, -1)
        return DenseQP(
            lin.hess, lin.grad, a_k, (lo_k, hi_k), (lbx, ubx), rows, slack_of, keys, none
        )
    mark = np.zeros(lin.weight.size, bool)
    mark[col_k[violated]] = True
    col_k = np.where((col_k >= 0) & mark[col_k], col_k, -1)
    used = np.flatnonzero(mark)
    soft_rows = np.flatnonzero(col_k >= 0)
    slot = (np.cumsum(mark) - 1)[col_k[soft_rows]]
    nv = nu + used.size
    # variables: the step, then one slack per relaxed pair (its rows share it)
    h = np.zeros((nv, nv))
    h[:nu, :nu] = lin.hess
    # the QP is eq. (16) halved (gradient S'W e, Hessian S'W S): so are the penalties
    h_slack, g_slack = soft_penalty_qp(lin.weight[used])
    h[np.arange(nu, nv), np.arange(nu, nv)] = h_slack
    a_full = np.zeros((len(lo_k), nv))
    a_full[:, :nu] = a_k
    a_full[soft_rows, nu + slot] = sign_k[soft_rows]
    slack_of = np.full(rows.size, -1)
    slack_of[soft_rows] = slot
    return DenseQP(
        h,
        np.concatenate([lin.grad, g_slack]),
        a_full,
        (lo_k, hi_k),
        (
            np.concatenate([lbx, np.zeros(used.size)]),
            np.concatenate([ubx, np.full(used.size, np.inf)]),
        ),
        rows,
        slack_of,
        keys,
        lin.pair_keys[used],
    )


@functools.lru_cache(maxsize=32)
def build_fast(spec: MPCSpec) -> QPFunctions:
    """The functions and the DAQP solver of ``spec``, built once per spec and process."""
    n, _m = spec.horizon, spec.slots
    step = model_step(spec)
    u = ca.SX.sym("U", 2 * n)
    z0 = ca.SX.sym("z0", 4)
    kappa = ca.SX.sym("kappa", n)  # read by a curved spec only
    zs, z = [], z0
    for k in range(n):
        z = step(z, u[2 * k : 2 * k + 2], k, kappa)
        zs.append(z)
    states = ca.vertcat(*zs)  # 4N, step-major
    inputs = [u, z0, kappa] if spec.curved else [u, z0]
    sensitivity = ca.Function("fast_rollout", inputs, [states, ca.densify(ca.jacobian(states, u))])
    half = np.array([spec.geometry.length / 2, spec.geometry.width / 2])
    corners = np.array([[1, 1], [1, -1], [-1, -1], [-1, 1]]) * half
    iteration = iteration_functions(spec, sensitivity, corners)
    return QPFunctions(
        sensitivity, plane_function(spec), plane_function(spec, False), corners, iteration
    )


class FastMPC:
    """The SQP fast path for one MPC spec.

    :param clock: the clock the deadline of :meth:`solve` is read on [s] (injectable so a
        missed deadline can be tested without timing anything)
    :param compiled: linearize with the compiled iteration
        (:mod:`muacp.planning.iteration`) where it was built; False: with NumPy
    """

    def __init__(
        self,
        spec: MPCSpec,
        settings: SolverSettings | None = None,
        clock: Callable[[], float] = time.perf_counter,
        compiled: bool = True,
    ) -> None:
        self.spec = spec
        self.settings = settings or SolverSettings()
        self.clock = clock
        self.fn = build_fast(spec)
        self._iteration = {
            exact: Buffered(fn) if compiled and fn is not None else None
            for exact, fn in self.fn.iteration.items()
        }
        if self._iteration[True] is not None and self._iteration[False] is not None:
            _share_arguments(self._iteration[True], self._iteration[False])
        self._sens = Buffered(self.fn.sensitivity)
        self._planes_fn = {True: Buffered(self.fn.planes), False: Buffered(self.fn.axes)}
        n, w = spec.horizon, spec.weights
        lo_u, hi_u = input_bounds(spec.limits)
        self._lbu, self._ubu = np.tile(lo_u, n), np.tile(hi_u, n)
        self._rate = np.tile(rate_bounds(spec.limits, spec.dt), n)
        self._state = state_bounds(spec.limits)
        self._wz = np.tile(w.q_z, n)  # per state entry, step-major
        self._wz_root = np.sqrt(self._wz)
        self._wu = np.tile(w.q_u, n)
        self._wdu = np.tile(w.q_du, n)
        self._wreg = np.tile(spec.regularizer_weights, n)  # the norm of eq. (17)
        diff = np.eye(2 * n) - np.eye(2 * n, k=-2)  # (D U)_k = u_k - u_{k-1}
        self._diff = diff
        self._h_const = np.diag(self._wu) + diff.T @ (self._wdu[:, None] * diff)
        self._radius = float(np.hypot(spec.geometry.length, spec.geometry.width) / 2)
        self._ego_half = np.array([spec.geometry.length / 2, spec.geometry.width / 2])
        # the rows after the planes are hard (column -1): the road / lane-corridor edges (an
        # upper and a lower row per step), then heading, speed and rates
        self._hard_columns = np.full(6 * n, -1)
        self._hard_keys = -1 - np.arange(6 * n)  # plane rows' keys are >= 0
        self._hard_zeros = np.zeros(6 * n)
        pairs = spec.slots * n
        self._pairs = pairs
        self._margin_weights = _read_only(np.full(pairs, w.margin_slack))
        self._corner_keys = _read_only(np.arange(4 * pairs).reshape(pairs, 4))  # 4 (j N + k) + i
        self._pair_columns = _read_only(np.repeat(np.arange(pairs), 4))  # the slack of each
        self._signs = _read_only(np.concatenate([np.ones(4 * pairs), np.zeros(6 * n)]))
        self._rows_fixed: tuple[Fixed, np.ndarray, np.ndarray, np.ndarray] | None = None
        lo_s, hi_s = self._state
        self._bounds_lo = np.concatenate(
            [
                np.full(n, -np.inf),
                np.zeros(n),
                np.full(n, lo_s[0]),
                np.full(n, lo_s[1]),
                -self._rate,
            ]
        )
        self._bounds_hi = np.concatenate(
            [np.zeros(n), np.full(n, np.inf), np.full(n, hi_s[0]), np.zeros(n), self._rate]
        )

    # -- pieces ----------------------------------------------------------------------------
    def _rollout(
        self, u: np.ndarray, z0: np.ndarray, kappa: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """States ``(N, 4)`` and sensitivity ``(4N, 2N)`` (``kappa``: the curvatures of a
        curved spec)."""
        z, jac = self._sens(u, z0) if kappa is None else self._sens(u, z0, kappa)
        n = self.spec.horizon
        return z.reshape(n, 4).copy(), jac.reshape(2 * n, 4 * n).T.copy()

    def _planes(
        self,
        states: np.ndarray,
        nb_poses: np.ndarray,
        nb_half: np.ndarray,
        margins: np.ndarray,
        exact: bool = True,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Unit normals ``(M, N, 2)`` and required support ``h + d`` ``(M, N)``: the planes
        that prove the distance (``exact``) or the cheaper separating axes."""
        m, n = self.spec.slots, self.spec.horizon
        # CasADi reads matrices column-major: a C-order (K, 3) array is the (3, K) matrix
        ego = np.tile(states[:, :3], (m, 1))  # pair j N + k
        halves = np.repeat(np.asarray(nb_half, float), n, axis=0)
        normals, support = self._planes_fn[exact](
            ego, nb_poses.reshape(-1, 3), halves, self._ego_half
        )
        return normals.reshape(m, n, 2).copy(), support.reshape(m, n) + margins

    def _objective(
        self,
        u: np.ndarray,
        rollout: tuple[np.ndarray, np.ndarray],
        fixed: Fixed,
        motion: tuple[float, np.ndarray, np.ndarray] | None,
    ) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
        """Eq. (16) (and eq. 17's regularizer) with its gradient and Gauss-Newton Hessian in
        the inputs, and the input differences ``du``."""
        states, sens = rollout
        err = (states - fixed.zref[1:]).reshape(-1)
        du = u.copy()  # (D U)_k - [u_prev, 0, ...]: u_k - u_{k-1}, u_{-1} = u_prev
        du[2:] -= u[:-2]
        du[:2] -= fixed.u_prev
        cost = horizon_cost(err, u, du, (self._wz, self._wu, self._wdu))
        grad = sens.T @ (self._wz * err) + self._wu * u + self._diff.T @ (self._wdu * du)
        hess = sens.T @ (self._wz[:, None] * sens) + self._h_const
        if motion is not None:  # eq. (17): alpha ||z_hat - z||^2_W, Gauss-Newton as well
            alpha, mismatch, jac_mismatch = motion
            weighted = self._wreg * mismatch
            cost += alpha * float(mismatch @ weighted)
            grad = grad + alpha * (jac_mismatch.T @ weighted)
            hess = hess + alpha * (jac_mismatch.T @ (self._wreg[:, None] * jac_mismatch))
        return cost, grad, hess, du

    def _plane_rows(
        self,
        u: np.ndarray,
        states: np.ndarray,
        s3: np.ndarray,
        planes: tuple[np.ndarray, np.ndarray],
        active: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The fixed-plane rows ``n . (p_k + R(phi_k) c_i) - required >= 0`` of the active
        slots: every pair's least corner gap ``(M_active, N)``, and the rows ``(4K,)`` of
        the ``K`` pairs that can bind with their Jacobian ``(K, 4, 2N)`` (``s3`` the sensitivity
        ``(N, 4, 2N)``) and the pairs' keys ``slot N + step`` ``(K,)``."""
        normals, required = planes
        c, s = np.cos(states[:, 2]), np.sin(states[:, 2])
        cx, cy = self.fn.corners[:, 0], self.fn.corners[:, 1]
        px = states[:, 0, None] + c[:, None] * cx - s[:, None] * cy  # (N, 4)
        py = states[:, 1, None] + s[:, None] * cx + c[:, None] * cy
        normals, required = normals[active], required[active]
        nx, ny = normals[..., 0, None], normals[..., 1, None]  # (M_active, N, 1)
        gaps = nx * px + ny * py - required[..., None]  # (M_active, N, 4)
        reach = (np.abs(s3[:, 0]) + np.abs(s3[:, 1]) + self._radius * np.abs(s3[:, 2])) @ (
            np.minimum(self.settings.sqp_trust, np.maximum(u - self._lbu, self._ubu - u))
        )
        least = _corner_min(gaps)
        pair, step = np.nonzero(least <= reach + ROW_SLACK)
        nx, ny = normals[pair, step, 0, None], normals[pair, step, 1, None]  # (K, 1)
        dphi = nx * (-s[step, None] * cx - c[step, None] * cy) + ny * (
            c[step, None] * cx - s[step, None] * cy
        )  # (K, 4): n . dp/dphi per corner
        # (K, 4, 2N): per corner [n_x, n_y, n . dp/dphi] times the sensitivity of x, y, phi
        # at the pair's step
        coef = np.empty((len(step), 4, 3))
        coef[..., 0], coef[..., 1], coef[..., 2] = nx, ny, dphi
        jac_gap = coef @ s3[step, :3]
        keys = np.flatnonzero(active)[pair] * self.spec.horizon + step
        return least, gaps[pair, step].reshape(-1), jac_gap, keys

    def _linearize(
        self,
        u: np.ndarray,
        rollout: tuple[np.ndarray, np.ndarray],
        fixed: Fixed,
        planes: tuple[np.ndarray, np.ndarray],
        motion: tuple[float, np.ndarray, np.ndarray] | None = None,
    ) -> Linearization:
        """The objective with its gradient and Gauss-Newton Hessian, the constraint rows
        with their Jacobian, bounds and slack columns, and the merit's parts, at inputs
        ``u`` (rolled out to ``states``, with sensitivity ``sens``), against the planes
        ``(normals, required)`` of :meth:`_planes`.

        Plane rows of a (neighbour, step k) pair enter only when the pair can bind inside
        the largest trust region: a step ``x`` with ``|x| <= x_max`` moves a corner's gap by
        at most ``(|S_x,k| + |S_y,k| + r |S_phi,k|) x_max`` (unit normal, ``r`` the ego's
        corner radius), so pairs with a larger gap are left out before their Jacobian is
        built (most of them, in traffic; the QP drops the same rows anyway).
        """
        n = self.spec.horizon
        states, sens = rollout
        cost, grad, hess, du = self._objective(u, rollout, fixed, motion)
        s3 = sens.reshape(n, 4, 2 * n)
        gaps, plane, jac_gap, pair_keys = self._plane_rows(u, states, s3, planes, fixed.active)
        # road / corridor edges, as the IPOPT MPC's corner rows: per step the corner row
        # that reaches furthest up against the upper edge, and furthest down against the
        # lower one
        up = np.where(states[:, 2] >= 0.0, 1.0, -1.0)
        half_l = self.spec.geometry.length / 2
        edges = [
            (corner_row(states[:, 1], states[:, 2], s, self.spec.geometry), s) for s in (up, -up)
        ]
        road = np.concatenate([y for y, _ in edges])
        road_jac = np.concatenate([s3[:, 1] + (s * half_l)[:, None] * s3[:, 2] for _, s in edges])
        hard = np.concatenate([road, states[:, 2], states[:, 3], du])
        hard_jac = np.concatenate([road_jac, s3[:, 2], s3[:, 3], self._diff])
        return self._assemble(
            (cost, grad, hess, states, sens),
            (gaps, plane, jac_gap.reshape(-1, 2 * n), pair_keys),
            (hard, hard_jac),
            fixed,
        )

    def _linearize_compiled(
        self, fn: Buffered, u: np.ndarray, fixed: Fixed, alpha: float = 0.0
    ) -> Linearization:
        """:meth:`_linearize` from one call of the compiled iteration
        (:mod:`muacp.planning.iteration`; its other inputs already set for the solve) at
        inputs ``u``: the same rows, keys and merit, to round-off. The Hessian's dense
        products ``S' Q_z S`` (and the regularizer's, with weight ``alpha``) are BLAS's,
        and so are the Jacobians of the plane rows that can bind (a few of the ``4 M N``)."""
        n, m = self.spec.horizon, self.spec.slots
        fn.args[0][:] = u
        states, sens, cost, grad, gaps, normals, dphi, reach, hard, hard_jac, *extra = fn.run()
        sens = sens.reshape(4 * n, 2 * n).copy()  # row by row (the function's S')
        root = sens * self._wz_root[:, None]
        hess = root.T @ root
        hess += self._h_const
        if alpha > 0.0:
            jm = extra[0].reshape(2 * n, 4 * n).T
            hess += alpha * (jm.T @ (self._wreg[:, None] * jm))
        gaps = gaps.reshape(m * n, 4)  # row j N + k: the pair's four corners
        least = _corner_min(gaps).reshape(m, n)
        active = self._active(fixed)
        if active is not None:
            least = least[fixed.active]
        pair, step = np.nonzero(least <= reach + ROW_SLACK)
        pair_keys = pair * n + step if active is None else active[pair] * n + step
        k = len(step)
        coef = np.empty((k, 4, 3))
        coef[..., :2] = normals.reshape(m * n, 1, 2)[pair_keys]
        coef[..., 2] = dphi.reshape(m * n, 4)[pair_keys]
        # the plane rows' Jacobian straight into the rows' (the hard rows' after it)
        jac = np.empty((4 * k + 6 * n, 2 * n))
        np.matmul(coef, sens.reshape(n, 4, 2 * n)[step, :3], out=jac[: 4 * k].reshape(k, 4, 2 * n))
        jac[4 * k :] = hard_jac.reshape(6 * n, 2 * n)
        return self._assemble(
            (float(cost[0]), grad.copy(), hess, states.reshape(n, 4).copy(), sens),
            (least, gaps[pair_keys].reshape(-1), jac, pair_keys),
            (hard, None),  # copied into the rows
            fixed,
        )

    def _active(self, fixed: Fixed) -> np.ndarray | None:
        """The indices of ``fixed``'s active slots, None when every slot is active."""
        return self._solve_rows(fixed)[0]

    def _solve_rows(self, fixed: Fixed) -> tuple[np.ndarray | None, np.ndarray, np.ndarray]:
        """What the rows of every linearization of a solve with ``fixed`` share: the active
        slots (:meth:`_active`) and the rows' bounds for every plane row and the hard rows
        after them (a linearization with ``4K`` plane rows takes the last ``4K + 6N``:
        plane rows ``0 <= row <= inf``), computed once a solve (read-only)."""
        cached = self._rows_fixed
        if cached is not None and cached[0] is fixed:
            return cached[1:]
        hard_lo, hard_hi = fixed.bounds
        active = np.flatnonzero(fixed.active)
        lo = _read_only(np.concatenate([np.zeros(4 * self._pairs), hard_lo]))
        hi = _read_only(np.concatenate([np.full(4 * self._pairs, np.inf), hard_hi]))
        self._rows_fixed = (fixed, None if active.size == self.spec.slots else active, lo, hi)
        return self._rows_fixed[1:]

    def _plane_columns(self, k4: int) -> tuple[np.ndarray, np.ndarray]:
        """The slack column and sign of ``k4`` plane rows (four a pair) and the hard rows after
        them (column -1, sign 0); the signs a read-only view."""
        column = np.concatenate([self._pair_columns[:k4], self._hard_columns])
        return column, self._signs[4 * self._pairs - k4 :]

    def _assemble(
        self,
        objective: tuple[float, np.ndarray, np.ndarray, np.ndarray, np.ndarray],
        planes: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
        hard_rows: tuple[np.ndarray, np.ndarray | None],
        fixed: Fixed,
    ) -> Linearization:
        """The :class:`Linearization` of the pieces: ``(cost, grad, hess, states, sens)``; the
        least corner gap of every active pair ``(M_active, N)``, the rows of the pairs that
        can bind with their Jacobian and the pairs' keys; the hard rows (road / corridor
        edges, heading, speed, rates) with their Jacobian (None: the Jacobian of the plane
        rows already holds the hard rows' after its own)."""
        n, w = self.spec.horizon, self.spec.weights
        cost, grad, hess, states, sens = objective
        least, plane, jac, pair_keys = planes
        k4 = len(plane)
        hard_lo, hard_hi = fixed.bounds
        rest = hard_rows[0]
        rows = np.concatenate([plane, rest])
        if hard_rows[1] is not None:
            jac = np.concatenate([jac, hard_rows[1]])
        # the bounds: the plane rows' (0, inf) and the hard rows', cut from the solve's arrays
        _active, lo_all, hi_all = self._solve_rows(fixed)
        lo, hi = lo_all[4 * self._pairs - k4 :], hi_all[4 * self._pairs - k4 :]
        # soft rows (eq. 14a, as in the IPOPT MPC): a slack column per near pair (its four
        # corners share it); -1 marks a hard row. The road / lane-corridor edges are hard
        # here: a plan that leaves the corridor is no plan of the fast path (IPOPT, its
        # fallback, keeps them soft with a weight above the margins')
        column, sign = self._plane_columns(k4)
        weight = self._margin_weights[: k4 // 4]
        # the merit's exact penalty, over every active pair and step
        intrusion = np.maximum(-least, 0.0)
        viol = np.maximum(hard_lo - rest, rest - hard_hi)
        # the corridor rows are nonlinear in the inputs: their violation is summed into the
        # merit (as the margins' are) and tolerated up to EDGE_TOLERANCE in a plan
        edge = np.maximum(viol[: 2 * n], 0.0)
        penalty = float(
            soft_penalty(w.margin_slack, intrusion, np.ndarray.sum) + PENALTY * edge.sum()
        )
        hard_viol = float(max(viol[2 * n :].max(initial=0.0), edge.max() - EDGE_TOLERANCE))
        return Linearization(
            cost,
            grad,
            hess,
            rows,
            jac,
            lo,
            hi,
            column,
            sign,
            weight,
            penalty,
            float(intrusion.max(initial=0.0)),
            hard_viol,
            states,
            np.concatenate([self._corner_keys[pair_keys].reshape(-1), self._hard_keys]),
            pair_keys,
            sens,
        )

    def _bounds(
        self, y_bounds: tuple[float, float], v_cap: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray]:
        """The bounds of the rows after the planes, in :meth:`_linearize`'s order: the road /
        corridor edges (an upper row per step, then a lower one), heading, speed, rates."""
        n = self.spec.horizon
        lo, hi = self._bounds_lo.copy(), self._bounds_hi.copy()
        lo[n : 2 * n] = float(y_bounds[0])
        hi[:n] = float(y_bounds[1])
        hi[3 * n : 4 * n] = speed_caps(self.spec.limits, v_cap, n)
        return lo, hi

    def _solve_qp(
        self,
        lin: Linearization,
        lbx,
        ubx,
        start: QPRecord | None = None,
        until: float | None = None,
    ) -> tuple[np.ndarray, bool, QPRecord]:
        """The QP step in the inputs (:func:`dense_qp`) by DAQP. With ``start`` (the last
        QP's record) DAQP starts from its multipliers, row by row; the record of this QP is
        returned with the step. DAQP stops at ``solver.qp_iterations`` and at the
        :attr:`clock` instant ``until`` (:meth:`_qp_limits`; a failed QP either way)."""
        qp = dense_qp(lin, lbx, ubx)
        x, ok, lam = solve_dense(
            qp.h,
            qp.g,
            qp.a,
            qp.bounds,
            qp.box,
            _dual_start(start, lbx.size, qp.slack_keys, qp.keys),
            self._qp_limits(until),
        )
        return x[: lbx.size], ok, QPRecord(qp.keys, qp.slack_keys, lam)

    def _qp_limits(self, until: float | None) -> tuple[int, float]:
        """DAQP's limits of a QP that starts now (its rows built): ``solver.qp_iterations``
        and the wall time left to ``until`` (at least :data:`LEAST_QP_TIME`: DAQP reads 0 as
        no limit; None: no time limit) [-, s]."""
        if until is None:
            return self.settings.qp_iterations, 0.0
        return self.settings.qp_iterations, max(until - self.clock(), LEAST_QP_TIME)

    # -- the solve ---------------------------------------------------------------------------
    def solve(
        self, problem: MPCProblem, u_guess: np.ndarray, until: float | None = None
    ) -> MPCSolution:
        """Solve from the input guess ``u_guess`` ``(N, 2)`` (clipped into eq. 8's range),
        stopping at the instant ``until`` of :attr:`clock` (the planning call's deadline;
        None: no such stop).

        With the motion regularizer (``problem.regularizer = (alpha_t, g_a, g_delta)``, the
        weight and the estimated response ratios), ``z_hat`` is the rollout of the inputs
        scaled by the ratios; the solution has no IPOPT warm-start data. Stopped at the
        deadline, the solve keeps its last accepted iterate when that was linearized at the
        exact planes and meets every hard constraint (as an iteration-capped solve does),
        else it fails with status :data:`DEADLINE`."""
        st, n = self.settings, self.spec.horizon
        z0 = np.asarray(problem.z0, float)
        fixed = Fixed(
            np.asarray(problem.u_prev, float),
            np.asarray(problem.zref, float),
            np.asarray(problem.active, bool),
            self._bounds(problem.y_bounds, problem.v_cap),
        )
        margins = np.asarray(problem.margins, float)
        u = np.clip(np.asarray(u_guess, float).reshape(-1), self._lbu, self._ubu)
        alpha = float(problem.regularizer[0]) if self.spec.regularizer else 0.0
        ratios = (
            np.tile(np.asarray(problem.regularizer[1:], float), n)
            if self.spec.regularizer
            else None
        )
        kappa = problem.curvatures(n) if self.spec.curved else None

        if self._iteration[True] is not None:
            self._set_iteration(problem, z0, fixed, margins, kappa, (alpha, ratios))

        def at(inputs: np.ndarray, exact: bool = True) -> Linearization:
            if self._iteration[exact] is not None:
                return self._linearize_compiled(self._iteration[exact], inputs, fixed, alpha)
            states, sens = self._rollout(inputs, z0, kappa)
            motion = None
            if alpha > 0.0:
                z_hat, s_hat = self._rollout(inputs * ratios, z0, kappa)
                motion = (alpha, (z_hat - states).reshape(-1), s_hat * ratios - sens)
            # the separating axes are cheaper and never less conservative
            planes = self._planes(states, problem.nb_poses, problem.nb_half, margins, exact)
            return self._linearize(inputs, (states, sens), fixed, planes, motion)

        u, lin, status, it = self._iterate(u, at, until)
        if lin is None:  # the deadline passed before any plan was accepted
            return MPCSolution(np.zeros((0, 4)), np.zeros((0, 2)), False, DEADLINE, it, np.nan)
        ok = lin.hard_viol <= st.sqp_tolerance and status != "qp_failed"
        if status == DEADLINE:  # an accepted plan: kept if it meets every hard constraint
            status = "feasible:deadline" if ok else DEADLINE
        if ok and status not in ("converged", "feasible:deadline"):
            status = "feasible"
        if ok and lin.intrusion > st.sqp_tolerance:
            status += ":soft"  # margins relaxed: the pre-collision check has the last word
        plan = np.vstack([z0[None], lin.states])
        return MPCSolution(plan, u.reshape(n, 2), bool(ok), status, it, lin.cost)

    def _set_iteration(
        self,
        problem: MPCProblem,
        z0: np.ndarray,
        fixed: Fixed,
        margins: np.ndarray,
        kappa: np.ndarray | None,
        motion: tuple[float, np.ndarray | None],
    ) -> None:
        """The compiled iterations' inputs that stay fixed over a solve (all but ``U``; in
        the order of :func:`muacp.planning.iteration.linearization_function`)."""
        m, n = self.spec.slots, self.spec.horizon
        # both functions read the same argument arrays (_share_arguments)
        args = iter(self._iteration[True].args[1:])
        next(args)[:] = z0
        if kappa is not None:
            next(args)[:] = kappa
        next(args)[:] = np.ravel(problem.nb_poses)
        next(args).reshape(m, n, 2)[:] = np.asarray(problem.nb_half, float)[:, None]  # per pair
        next(args)[:] = margins.reshape(-1)
        next(args)[:] = fixed.zref[1:].reshape(-1)
        next(args)[:] = fixed.u_prev
        next(args)[:] = self.settings.sqp_trust
        if self.spec.regularizer:
            next(args)[:] = motion[0]
            next(args)[:] = motion[1]

    def _iterate(
        self, u: np.ndarray, at: Callable[..., Linearization], until: float | None = None
    ) -> tuple[np.ndarray, Linearization | None, str, int]:
        """The trust-region SQP from inputs ``u``, ``at(u, exact)`` linearizing: the last
        accepted inputs, their linearization at the exact planes, a status, the
        iterations (the QPs solved). Past the :attr:`clock` instant ``until`` no QP starts
        and the step of a QP that ended past it is not evaluated (each QP gets DAQP's time
        limit of what is left), status :data:`DEADLINE`; the linearization is then None
        unless an iterate had been accepted (linearized at the exact planes)."""
        st = self.settings
        if until is not None and self.clock() >= until:
            return u, None, DEADLINE, 0
        # the first linearization uses the separating axes; every later iterate, and the
        # plan returned, the exact planes
        lin = at(u, exact=False)
        exact, record = False, None
        trust, status, it = st.sqp_trust, "max_iterations", 0
        for it in range(1, st.sqp_iterations + 1):  # noqa: B007 - the count is reported
            if until is not None and self.clock() >= until:
                status, it = DEADLINE, it - 1  # the QPs solved
                break
            lbx = np.maximum(self._lbu - u, -trust)
            ubx = np.minimum(self._ubu - u, trust)
            step, ok, last = self._solve_qp(lin, lbx, ubx, record, until)
            if until is not None and self.clock() >= until:  # its step is not evaluated
                status = DEADLINE
                break
            if ok and st.qp_warm_start:
                record = last
            if not ok:
                trust *= 0.5
                if trust < 1e-3:
                    status = "qp_failed"
                    break
                continue
            if exact and np.abs(step).max() < st.sqp_step_tol:
                status = "converged"
                break
            cand = u + step
            new = at(cand)
            if new.merit <= lin.merit + 1e-9 or new.hard_viol <= st.sqp_tolerance < lin.hard_viol:
                u, lin, exact = cand, new, True
                trust = min(2.0 * trust, st.sqp_trust)
            else:
                trust *= 0.5
                if trust < 1e-3:
                    status = "no_progress"
                    break
        if not exact:  # never return a plan checked against the conservative planes only
            if status == DEADLINE:
                return u, None, status, it
            lin = at(u)
        return u, lin, status, it
