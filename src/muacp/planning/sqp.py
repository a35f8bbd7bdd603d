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
constraints, inside a trust region. Margins and road edges are soft, exactly as in the
IPOPT MPC (:mod:`muacp.planning.mpc`: eq. 14a with a slack ``sigma >= 0`` costing
``w (sigma + sigma^2)``, ``w`` far above any multiplier, so the plan keeps every margin
whenever it can): a soft row that the iterate violates gets its slack in the QP, so a noisy
box inside the margin still gets the plan that intrudes least instead of no plan. A step
is accepted when the exact merit (cost, the soft rows' penalties, and a heavy penalty on
violated hard rows) decreases, else the trust region shrinks. The plan is returned only
when it meets every hard constraint (inputs, rates, heading, speed) at the true rollout
within ``tolerance``, flagged ``:soft`` when it intrudes into a margin (measured against
the exact planes); anything else (QP failure, no progress, a hard violation) is a failure
and the caller falls back to IPOPT.

Built once per MPC spec: a CasADi function for the rollout and its sensitivity
``S = dZ/dU``, two for the planes of all pairs (exact and separating axes, closed-form
and mapped over the pairs), and the QP solver (DAQP, dense,
``2N`` variables). The linearization is assembled from ``S`` with NumPy: the plane
constraint of corner ``i`` has gradient ``[n_x, n_y, n . R'(phi_k) c_i] S_k``, the cost's
Gauss-Newton Hessian is ``S^T Q_z S + Q_u + D^T Q_du D``. Every call goes through CasADi's
buffer interface, so nothing on the step path converts matrices.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import NamedTuple

import casadi as ca
import numpy as np

from muacp.models.vehicle import MODELS
from muacp.planning.mpc import MPCSpec, corner_row

PENALTY = 1.0e5
"""Weight of constraint violations in the merit function."""
ROW_SLACK = 0.1
"""Rows whose bound is this much beyond what the QP's box can reach are still kept [-]."""


@dataclass(frozen=True)
class FastSettings:
    """Knobs of the fast path.

    :param iterations: most SQP iterations per solve [-]
    :param trust: initial trust region on every input [m/s^2 or rad]
    :param tolerance: largest hard-constraint violation of an accepted plan; a margin
        intrusion beyond it marks the plan ``:soft`` [m, rad, m/s]
    :param step_tol: stop when no input moves more than this [-]
    """

    iterations: int = 6
    trust: float = 1.0
    tolerance: float = 1e-3
    step_tol: float = 1e-4


@dataclass(frozen=True)
class FastSolution:
    """One fast solve: the plan (driving frame), whether it is accepted, and how it went."""

    states: np.ndarray
    inputs: np.ndarray
    success: bool
    status: str
    iterations: int
    cost: float


class Buffered:
    """Calls a CasADi function on NumPy arrays in place (no DM conversion on the step path).

    Dense matrix results come back column-major, as CasADi stores them.
    """

    def __init__(self, fn: ca.Function) -> None:
        self.fn = fn
        self.buffer, self._eval = fn.buffer()
        self.args = [np.zeros(fn.nnz_in(i)) for i in range(fn.n_in())]
        self.res = [np.zeros(fn.nnz_out(i)) for i in range(fn.n_out())]
        for i, a in enumerate(self.args):
            self.buffer.set_arg(i, memoryview(a))
        for i, r in enumerate(self.res):
            self.buffer.set_res(i, memoryview(r))

    def __call__(self, *args: np.ndarray) -> list[np.ndarray]:
        for slot, value in zip(self.args, args, strict=True):
            slot[:] = np.ravel(value)
        return self.run()

    def run(self) -> list[np.ndarray]:
        """Evaluate on the arguments already in :attr:`args`."""
        self._eval()
        return self.res


@dataclass(frozen=True)
class QPFunctions:
    """What is built once per spec: the rollout with its sensitivity, the separating planes
    and the QP solver."""

    sensitivity: ca.Function
    planes: ca.Function
    axes: ca.Function
    corners: np.ndarray


@functools.lru_cache(maxsize=64)
def qp_solver(variables: int, rows: int) -> ca.Function:
    """A dense DAQP solver for ``variables`` unknowns and ``rows`` constraint rows."""
    return ca.conic(
        "fast_qp",
        "daqp",
        {"h": ca.Sparsity.dense(variables, variables), "a": ca.Sparsity.dense(rows, variables)},
        {"error_on_fail": False, "print_time": False},
    )


ROW_BUCKET = 64
"""QP solvers are built for row counts in multiples of this, the spare rows left free."""
SLACK_BUCKET = 8
"""... and for slack counts in multiples of this, the spare slacks fixed at 0."""


class Linearization(NamedTuple):
    """The problem at one iterate: objective (eq. 16) with gradient and Gauss-Newton
    Hessian in the inputs; constraint rows ``lo <= rows + jac dU (+ sign e) <= hi`` where
    ``column`` names the slack ``e`` of a soft row (-1: hard) and ``weight`` its
    penalty ``w (e + e^2)``; the exact penalty of the soft rows, the largest margin
    intrusion [m] and the largest hard violation at the iterate itself."""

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

    @property
    def merit(self) -> float:
        """Objective, soft penalties, and a heavy penalty on hard violations."""
        return self.cost + self.penalty + PENALTY * self.hard_viol


CORNER_SIGNS = ((1.0, 1.0), (1.0, -1.0), (-1.0, -1.0), (-1.0, 1.0))
"""Corners of a box as signs of its half length and half width."""


def _signed(value):
    """``+1`` where ``value >= 0``, else ``-1`` (CasADi's ``sign`` is 0 at 0)."""
    return ca.if_else(value >= 0, 1.0, -1.0)


def _best(candidates: list[tuple], better) -> tuple:
    """The candidate tuple that wins the pairwise test ``better(new, old)``, scanned in
    order (the first of equals wins)."""
    best = candidates[0]
    for cand in candidates[1:]:
        wins = better(cand, best)
        best = tuple(ca.if_else(wins, n, o) for n, o in zip(cand, best, strict=True))
    return best


def _plane_function(spec: MPCSpec, exact: bool = True) -> ca.Function:
    """The separating plane of every (neighbour, step) pair: unit normals ``(2, M N)`` from
    the neighbour towards the ego, and the neighbour's support ``max_{q in nb} n . q``.

    The separating-axis test in closed form: along an edge normal ``a`` of either box the
    gap is ``|a . (p_ego - p_nb)|`` less both boxes' extents along ``a``; of the four edge
    normals the one with the largest gap (:func:`muacp.planning.obca.separating_axes`).
    With ``exact``, boxes that are apart take instead the direction between their two
    closest points, the plane that proves the true distance, so the fixed-plane
    constraint is no more conservative than the geometry: the closest points of two
    disjoint rectangles are a corner of one and the nearest point of the other, found by
    clamping the corner into the other box's frame (8 candidates).
    :func:`muacp.planning.obca.separating_planes` is the NumPy reference (corner-to-edge
    search). One pair is built symbolically and mapped over the ``M N`` pairs (columns
    ``j N + k``)."""
    ego = ca.SX.sym("ego", 3)
    nb = ca.SX.sym("nb", 3)
    nb_half = ca.SX.sym("nb_half", 2)
    el, ew = spec.geometry.length / 2, spec.geometry.width / 2
    bl, bw = nb_half[0], nb_half[1]
    ce, se = ca.cos(ego[2]), ca.sin(ego[2])
    cb, sb = ca.cos(nb[2]), ca.sin(nb[2])
    dx, dy = ego[0] - nb[0], ego[1] - nb[1]
    cos_d, sin_d = ca.fabs(ce * cb + se * sb), ca.fabs(se * cb - ce * sb)
    along = (  # (projection of the offset, axis x, axis y, own half extent, other's extent)
        (ce * dx + se * dy, ce, se, el, bl * cos_d + bw * sin_d),
        (-se * dx + ce * dy, -se, ce, ew, bl * sin_d + bw * cos_d),
        (cb * dx + sb * dy, cb, sb, bl, el * cos_d + ew * sin_d),
        (-sb * dx + cb * dy, -sb, cb, bw, el * sin_d + ew * cos_d),
    )
    sat = [
        (ca.fabs(p) - own - other, _signed(p) * ax, _signed(p) * ay)
        for p, ax, ay, own, other in along
    ]
    gap, nx, ny = _best(sat, lambda new, old: new[0] > old[0])
    if exact:
        near = []  # (squared distance, offset x, offset y), offset from the neighbour
        for (ox, oy, c, s), (qc, qs), (ha, hb), (qa, qb), sign in (
            ((dx, dy, ce, se), (cb, sb), (el, ew), (bl, bw), 1.0),  # ego corners, nb box
            ((-dx, -dy, cb, sb), (ce, se), (bl, bw), (el, ew), -1.0),  # nb corners, ego box
        ):
            for a, b in CORNER_SIGNS:
                wx = ox + c * a * ha - s * b * hb  # corner relative to the other box
                wy = oy + s * a * ha + c * b * hb
                lx, ly = qc * wx + qs * wy, -qs * wx + qc * wy  # in the other box's frame
                rx = lx - ca.fmin(ca.fmax(lx, -qa), qa)
                ry = ly - ca.fmin(ca.fmax(ly, -qb), qb)
                near.append(
                    (rx * rx + ry * ry, sign * (qc * rx - qs * ry), sign * (qs * rx + qc * ry))
                )
        d2, ox, oy = _best(near, lambda new, old: new[0] < old[0])
        dist = ca.sqrt(d2 + 1e-18)
        apart = ca.logic_and(gap > 1e-6, d2 > 1e-18)
        nx, ny = ca.if_else(apart, ox / dist, nx), ca.if_else(apart, oy / dist, ny)
    support = (
        nx * nb[0] + ny * nb[1] + bl * ca.fabs(nx * cb + ny * sb) + bw * ca.fabs(ny * cb - nx * sb)
    )
    pair = ca.Function(
        "fast_plane" if exact else "fast_axis", [ego, nb, nb_half], [ca.vertcat(nx, ny), support]
    )
    return pair.map(spec.slots * spec.horizon)


@functools.lru_cache(maxsize=32)
def build_fast(spec: MPCSpec) -> QPFunctions:
    """The functions and the DAQP solver of ``spec``, built once per spec and process."""
    n, _m = spec.horizon, spec.slots
    step = MODELS[spec.model]
    u = ca.SX.sym("U", 2 * n)
    z0 = ca.SX.sym("z0", 4)
    zs, z = [], z0
    for k in range(n):
        z = step(z, u[2 * k : 2 * k + 2], spec.geometry, spec.dt)
        zs.append(z)
    states = ca.vertcat(*zs)  # 4N, step-major
    sensitivity = ca.Function("fast_rollout", [u, z0], [states, ca.densify(ca.jacobian(states, u))])
    half = np.array([spec.geometry.length / 2, spec.geometry.width / 2])
    corners = np.array([[1, 1], [1, -1], [-1, -1], [-1, 1]]) * half
    return QPFunctions(sensitivity, _plane_function(spec), _plane_function(spec, False), corners)


class FastMPC:
    """The SQP fast path for one MPC spec."""

    def __init__(self, spec: MPCSpec, settings: FastSettings | None = None) -> None:
        self.spec = spec
        self.settings = settings or FastSettings()
        self.fn = build_fast(spec)
        self._sens = Buffered(self.fn.sensitivity)
        self._planes_fn = {True: Buffered(self.fn.planes), False: Buffered(self.fn.axes)}
        self._qps: dict[int, tuple[Buffered, dict[str, int]]] = {}
        lim, n = spec.limits, spec.horizon
        w = spec.weights
        self._lbu = np.tile([lim.a_min, -lim.delta_max], n)
        self._ubu = np.tile([lim.a_max, lim.delta_max], n)
        self._rate = np.tile([lim.da_max, lim.ddelta_max * spec.dt], n)
        self._wz = np.tile(w.q_z, n)  # per state entry, step-major
        self._wu = np.tile(w.q_u, n)
        self._wdu = np.tile(w.q_du, n)
        diff = np.eye(2 * n) - np.eye(2 * n, k=-2)  # (D U)_k = u_k - u_{k-1}
        self._diff = diff
        self._h_const = np.diag(self._wu) + diff.T @ (self._wdu[:, None] * diff)
        self._radius = float(np.hypot(spec.geometry.length, spec.geometry.width) / 2)
        # slack columns of the rows after the planes: the road edges', then the hard rows
        # (heading, speed, rates: -1)
        self._soft_road = (
            np.concatenate([np.arange(n), np.full(4 * n, -1)]),
            np.full(n, w.road_slack),
        )

    # -- pieces ----------------------------------------------------------------------------
    def _rollout(self, u: np.ndarray, z0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """States ``(N, 4)`` and sensitivity ``(4N, 2N)``."""
        z, jac = self._sens(u, z0)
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
        normals, support = self._planes_fn[exact](ego, nb_poses.reshape(-1, 3), halves)
        return normals.reshape(m, n, 2).copy(), support.reshape(m, n) + margins

    def _linearize(
        self, u, states, sens, u_prev, zref, normals, required, active, bounds, motion=None
    ) -> Linearization:
        """The objective with its gradient and Gauss-Newton Hessian, the constraint rows
        with their Jacobian, bounds and slack columns, and the merit's parts, at inputs
        ``u`` (rolled out to ``states``, with sensitivity ``sens``).

        Plane rows of a (neighbour, step k) pair enter only when the pair can bind inside
        the largest trust region: a step ``x`` with ``|x| <= x_max`` moves a corner's gap by
        at most ``(|S_x,k| + |S_y,k| + r |S_phi,k|) x_max`` (unit normal, ``r`` the ego's
        corner radius), so pairs with a larger gap are left out before their Jacobian is
        built (most of them, in traffic; the QP drops the same rows anyway).
        """
        n, w = self.spec.horizon, self.spec.weights
        err = (states - zref[1:]).reshape(-1)
        du = self._diff @ u - np.concatenate([u_prev, np.zeros(2 * n - 2)])
        cost = float(err @ (self._wz * err) + u @ (self._wu * u) + du @ (self._wdu * du))
        grad = sens.T @ (self._wz * err) + self._wu * u + self._diff.T @ (self._wdu * du)
        hess = sens.T @ (self._wz[:, None] * sens) + self._h_const
        if motion is not None:  # eq. (17): alpha ||z_hat - z||^2, Gauss-Newton as well
            alpha, mismatch, jac_mismatch = motion
            cost += alpha * float(mismatch @ mismatch)
            grad = grad + alpha * (jac_mismatch.T @ mismatch)
            hess = hess + alpha * (jac_mismatch.T @ jac_mismatch)
        # plane constraints: n . (p_k + R(phi_k) c_i) - required >= 0, active slots only
        c, s = np.cos(states[:, 2]), np.sin(states[:, 2])
        cx, cy = self.fn.corners[:, 0], self.fn.corners[:, 1]
        px = states[:, 0, None] + c[:, None] * cx - s[:, None] * cy  # (N, 4)
        py = states[:, 1, None] + s[:, None] * cx + c[:, None] * cy
        normals, required = normals[active], required[active]
        nx, ny = normals[..., 0, None], normals[..., 1, None]  # (M_active, N, 1)
        gaps = nx * px + ny * py - required[..., None]  # (M_active, N, 4)
        s3 = sens.reshape(n, 4, 2 * n)
        reach = (np.abs(s3[:, 0]) + np.abs(s3[:, 1]) + self._radius * np.abs(s3[:, 2])) @ (
            np.minimum(self.settings.trust, np.maximum(u - self._lbu, self._ubu - u))
        )
        pair, step = np.nonzero(gaps.min(axis=-1) <= reach + ROW_SLACK)
        nx, ny = normals[pair, step, 0, None], normals[pair, step, 1, None]  # (K, 1)
        dphi = nx * (-s[step, None] * cx - c[step, None] * cy) + ny * (
            c[step, None] * cx - s[step, None] * cy
        )  # (K, 4): n . dp/dphi per corner
        sk = s3[step]  # (K, 4, 2N): the sensitivity of x, y, phi, v at each pair's step
        jac_gap = (nx * sk[:, 0] + ny * sk[:, 1])[:, None] + dphi[:, :, None] * sk[:, None, 2]
        k = len(pair)
        plane = gaps[pair, step].reshape(-1)
        # road edges, as the IPOPT MPC's corner rows: one row per step, for the edge the
        # centre is nearer, the one of its two rows that reaches furthest towards it
        (y_lo, y_hi), hard_lo, hard_hi = bounds
        upper = states[:, 1] > 0.5 * (y_lo + y_hi)
        edge_sign = np.where(upper, -1.0, 1.0)  # -1 upper edge, +1 lower edge
        side = -edge_sign * np.where(states[:, 2] >= 0.0, 1.0, -1.0)
        y = corner_row(states[:, 1], states[:, 2], side, self.spec.geometry)
        road_jac = s3[:, 1] + (side * self.spec.geometry.length / 2)[:, None] * s3[:, 2]
        rows = np.concatenate([plane, y, states[:, 2], states[:, 3], du])
        jac = np.concatenate([jac_gap.reshape(-1, 2 * n), road_jac, s3[:, 2], s3[:, 3], self._diff])
        lo = np.concatenate([np.zeros(4 * k), np.where(upper, -np.inf, y_lo), hard_lo])
        hi = np.concatenate([np.full(4 * k, np.inf), np.where(upper, y_hi, np.inf), hard_hi])
        # soft rows (eq. 14a and the road edges, as in the IPOPT MPC): slack column per
        # near pair (its four corners share it) and per road row; -1 marks a hard row
        road_column, road_weight = self._soft_road
        column = np.concatenate([np.repeat(np.arange(k), 4), k + road_column])
        # a road row's slack pushes it back inside from its edge
        sign = np.concatenate([np.ones(4 * k), edge_sign, np.zeros(4 * n)])
        weight = np.concatenate([np.full(k, w.margin_slack), road_weight])
        # the merit's exact penalties, over every active pair and step
        intrusion = np.maximum(-gaps.min(axis=-1, initial=np.inf), 0.0)
        edge = np.maximum(np.maximum(y_lo - y, y - y_hi), 0.0)
        penalty = float(
            w.margin_slack * np.sum(intrusion + intrusion**2)
            + w.road_slack * np.sum(edge + edge**2)
        )
        rest = rows[4 * k + n :]
        hard_viol = float(np.max(np.maximum(hard_lo - rest, rest - hard_hi), initial=0.0))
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
        )

    def _bounds(
        self, y_bounds: tuple[float, float], v_cap: np.ndarray | None
    ) -> tuple[tuple[float, float], np.ndarray, np.ndarray]:
        """The road edges (soft), and the bounds of the hard rows: heading, speed, rates."""
        lim, n = self.spec.limits, self.spec.horizon
        v_hi = np.full(n, lim.v_max) if v_cap is None else np.minimum(lim.v_max, v_cap[1:])
        lo = np.concatenate([np.full(n, -lim.phi_max), np.zeros(n), -self._rate])
        hi = np.concatenate([np.full(n, lim.phi_max), v_hi, self._rate])
        return (float(y_bounds[0]), float(y_bounds[1])), lo, hi

    def _qp(self, slacks: int, rows: int) -> tuple[Buffered, dict[str, int]]:
        key = (-(-slacks // SLACK_BUCKET) * SLACK_BUCKET, -(-rows // ROW_BUCKET) * ROW_BUCKET)
        if key not in self._qps:
            fn = qp_solver(2 * self.spec.horizon + key[0], key[1])
            self._qps[key] = (Buffered(fn), {name: fn.index_in(name) for name in fn.name_in()})
        return self._qps[key]

    def _solve_qp(self, lin: Linearization, lbx, ubx) -> tuple[np.ndarray, bool]:
        """The QP step in the inputs: ``min 1/2 x'Hx + g'x + 1/2 sum w (e + e^2)`` (eq. 16
        and its penalties, halved as the Gauss-Newton ``H, g`` are) subject to
        the linearized rows and the trust box ``lbx <= x <= ubx``, where the soft rows
        that the iterate violates are relaxed by their slack ``e >= 0``. Rows that cannot
        bind inside the box (``|a|_1 max|x|`` from the bound) are left out."""
        nu = lbx.size
        a, lba, uba = lin.jac, lin.lo - lin.rows, lin.hi - lin.rows
        reach = np.abs(a) @ np.maximum(np.abs(lbx), np.abs(ubx))
        keep = (lba > -reach - ROW_SLACK) | (uba < reach + ROW_SLACK)
        a_k, lo_k, hi_k = a[keep], lba[keep], uba[keep]
        col_k, sign_k = lin.column[keep], lin.sign[keep]
        # only soft rows violated at the iterate get their slack: the zero step (with that
        # violation as slack) is then feasible, and rows that hold now keep holding
        violated = (col_k >= 0) & ((lo_k > 0.0) | (hi_k < 0.0))
        if violated.any():
            mark = np.zeros(lin.weight.size, bool)
            mark[col_k[violated]] = True
            col_k = np.where((col_k >= 0) & mark[col_k], col_k, -1)
            used = np.flatnonzero(mark)
            slot = (np.cumsum(mark) - 1)[col_k[col_k >= 0]]
        else:
            col_k = np.full(col_k.size, -1)
            used = slot = np.zeros(0, int)
        buf, index = self._qp(len(used), len(lo_k))
        k, size = len(lo_k), buf.args[index["lba"]].size
        nv = buf.args[index["g"]].size
        pad = nv - nu - len(used)
        # write into the solver's own argument arrays; x0 and multipliers stay zero
        a_arg = buf.args[index["a"]].reshape(nv, size)  # column-major (size, variables)
        a_arg[:] = 0.0
        a_arg[:nu, :k] = a_k.T
        soft_rows = np.nonzero(col_k >= 0)[0]
        a_arg[nu + slot, soft_rows] = sign_k[soft_rows]
        for name, value, fill in (("lba", lo_k, -np.inf), ("uba", hi_k, np.inf)):
            buf.args[index[name]][:k], buf.args[index[name]][k:] = value, fill
        wt = lin.weight[used]
        h_arg = buf.args[index["h"]].reshape(nv, nv)
        h_arg[:] = 0.0
        h_arg[:nu, :nu] = lin.hess
        # the QP is eq. (16) halved (gradient S'W e, Hessian S'W S): so are the penalties
        h_arg[range(nu, nv), range(nu, nv)] = np.concatenate([wt, np.ones(pad)])
        buf.args[index["g"]][:] = np.concatenate([lin.grad, 0.5 * wt, np.zeros(pad)])
        buf.args[index["lbx"]][:] = np.concatenate([lbx, np.zeros(nv - nu)])
        buf.args[index["ubx"]][:] = np.concatenate([ubx, np.full(len(used), np.inf), np.zeros(pad)])
        x = buf.run()[0].copy()
        # the solver's own flag is not kept on the buffer path: check the answer instead
        step, slack = x[:nu], np.zeros(len(lo_k))
        slack[soft_rows] = sign_k[soft_rows] * x[nu + slot]
        ax, tol = a_k @ step + slack, 1e-6
        ok = bool(
            np.all(np.isfinite(x))
            and np.all(ax >= lo_k - tol)
            and np.all(ax <= hi_k + tol)
            and np.all(step >= lbx - tol)
            and np.all(step <= ubx + tol)
            and np.all(x[nu : nu + len(used)] >= -tol)
        )
        # rows left out hold by construction: |a x| <= reach < their distance to a bound
        return step, ok

    # -- the solve ---------------------------------------------------------------------------
    def solve(
        self,
        z0: np.ndarray,
        u_prev: np.ndarray,
        zref: np.ndarray,
        nb_poses: np.ndarray,
        nb_half: np.ndarray,
        margins: np.ndarray,
        active: np.ndarray,
        y_bounds: tuple[float, float],
        u_guess: np.ndarray,
        v_cap: np.ndarray | None = None,
        regularizer: tuple[float, float, float] = (0.0, 1.0, 1.0),
    ) -> FastSolution:
        """Solve from the input guess ``u_guess`` ``(N, 2)``; same arguments as
        :meth:`muacp.planning.mpc.OBCAMPC.solve` otherwise (``regularizer``:
        ``(alpha_t, g_a, g_delta)``, the motion regularizer's weight and the estimated
        response ratios; ``z_hat`` is the rollout of the inputs scaled by the ratios)."""
        st, n = self.settings, self.spec.horizon
        z0 = np.asarray(z0, float)
        u_prev = np.asarray(u_prev, float)
        zref = np.asarray(zref, float)
        margins = np.asarray(margins, float)
        bounds = self._bounds(y_bounds, v_cap)
        active = np.asarray(active, bool)
        u = np.clip(np.asarray(u_guess, float).reshape(-1), self._lbu, self._ubu)

        alpha = float(regularizer[0]) if self.spec.regularizer else 0.0
        ratios = np.tile(np.asarray(regularizer[1:], float), n)

        def at(inputs: np.ndarray, exact: bool = True) -> Linearization:
            states, sens = self._rollout(inputs, z0)
            motion = None
            if alpha > 0.0:
                z_hat, s_hat = self._rollout(inputs * ratios, z0)
                motion = (alpha, (z_hat - states).reshape(-1), s_hat * ratios - sens)
            # the separating axes are cheaper and never less conservative
            normals, required = self._planes(states, nb_poses, nb_half, margins, exact)
            return self._linearize(
                inputs, states, sens, u_prev, zref, normals, required, active, bounds, motion
            )

        # the first linearization uses the separating axes; every later iterate, and the
        # plan returned, the exact planes
        lin = at(u, exact=False)
        exact = False
        trust, status, it = st.trust, "max_iterations", 0
        for it in range(1, st.iterations + 1):  # noqa: B007 - the count is reported
            lbx = np.maximum(self._lbu - u, -trust)
            ubx = np.minimum(self._ubu - u, trust)
            step, ok = self._solve_qp(lin, lbx, ubx)
            if not ok:
                trust *= 0.5
                if trust < 1e-3:
                    status = "qp_failed"
                    break
                continue
            if exact and np.abs(step).max() < st.step_tol:
                status = "converged"
                break
            cand = u + step
            new = at(cand)
            if new.merit <= lin.merit + 1e-9 or new.hard_viol <= st.tolerance < lin.hard_viol:
                u, lin, exact = cand, new, True
                trust = min(2.0 * trust, st.trust)
            else:
                trust *= 0.5
                if trust < 1e-3:
                    status = "no_progress"
                    break
        if not exact:  # never return a plan checked against the conservative planes only
            lin = at(u)
        ok = lin.hard_viol <= st.tolerance and status != "qp_failed"
        if ok and status != "converged":
            status = "feasible"
        if ok and lin.intrusion > st.tolerance:
            status += ":soft"  # margins relaxed: the pre-collision check has the last word
        plan = np.vstack([z0[None], lin.states])
        return FastSolution(plan, u.reshape(n, 2), bool(ok), status, it, lin.cost)
