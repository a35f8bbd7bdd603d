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
constraints, inside a trust region. A step is accepted when an exact merit (cost plus a
heavy penalty on violated constraints) decreases, else the trust region shrinks. The plan
is returned only when it meets every constraint at the true rollout, against the exact
planes, within ``tolerance``; anything else (QP failure, no progress, a violation) is a
failure and the caller falls back to IPOPT. Road edges and margins are hard here; IPOPT's
soft versions (eq. 14a with slack) take over exactly when they cannot be met.

Built once per MPC spec: a CasADi function for the rollout and its sensitivity
``S = dZ/dU``, one for the separating planes of all pairs, and the QP solver (DAQP, dense,
``2N`` variables). The linearization is assembled from ``S`` with NumPy: the plane
constraint of corner ``i`` has gradient ``[n_x, n_y, n . R'(phi_k) c_i] S_k``, the cost's
Gauss-Newton Hessian is ``S^T Q_z S + Q_u + D^T Q_du D``. Every call goes through CasADi's
buffer interface, so nothing on the step path converts matrices.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import casadi as ca
import numpy as np

from muacp.models.vehicle import MODELS
from muacp.planning.mpc import MPCSpec
from muacp.planning.obca import separating_axes

PENALTY = 1.0e5
"""Weight of constraint violations in the merit function."""
ROW_SLACK = 0.1
"""Rows whose bound is this much beyond what the QP's box can reach are still kept [-]."""


@dataclass(frozen=True)
class FastSettings:
    """Knobs of the fast path.

    :param iterations: most SQP iterations per solve [-]
    :param trust: initial trust region on every input [m/s^2 or rad]
    :param tolerance: largest constraint violation of an accepted plan [m]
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


def _box_corners(x, y, phi, hl, hw) -> list[tuple]:
    c, s = ca.cos(phi), ca.sin(phi)
    return [
        (x + c * a - s * b, y + s * a + c * b)
        for a, b in ((hl, hw), (hl, -hw), (-hl, -hw), (-hl, hw))
    ]


def _closest(point, a, b) -> tuple:
    """``(squared distance, closest point)`` from ``point`` to segment ``a b``."""
    ex, ey = b[0] - a[0], b[1] - a[1]
    t = ((point[0] - a[0]) * ex + (point[1] - a[1]) * ey) / (ex * ex + ey * ey)
    t = ca.fmin(ca.fmax(t, 0.0), 1.0)
    qx, qy = a[0] + t * ex, a[1] + t * ey
    return (point[0] - qx) ** 2 + (point[1] - qy) ** 2, (qx, qy)


def _select(better, new: tuple, old: tuple) -> tuple:
    return tuple(ca.if_else(better, n, o) for n, o in zip(new, old, strict=True))


def _plane_function(spec: MPCSpec) -> ca.Function:
    """The separating plane of every (neighbour, step) pair: unit normals ``(2, M N)`` from
    the neighbour towards the ego, and the neighbour's support ``max_{q in nb} n . q``.

    Apart, the normal is the direction between the two closest points (a corner of one box
    and an edge of the other, the best of 32 candidates): the plane that proves the true
    distance, so the fixed-plane constraint is no more conservative than the geometry. When
    the boxes touch or overlap, the normal is the best separating axis of
    :func:`muacp.planning.obca.separating_axes` (least penetration). One pair is built
    symbolically and mapped over the ``M N`` pairs (columns ``j N + k``)."""
    ego = ca.SX.sym("ego", 3)
    nb = ca.SX.sym("nb", 3)
    nb_half = ca.SX.sym("nb_half", 2)
    eh = (spec.geometry.length / 2, spec.geometry.width / 2)

    def support(x, y, phi, hl, hw, nx, ny):
        c, s = ca.cos(phi), ca.sin(phi)
        return nx * x + ny * y + hl * ca.fabs(nx * c + ny * s) + hw * ca.fabs(-nx * s + ny * c)

    ex, ey, ephi = ego[0], ego[1], ego[2]
    ox, oy, ophi = nb[0], nb[1], nb[2]
    hl, hw = nb_half[0], nb_half[1]
    sat = None  # (gap, nx, ny)
    for phi in (ephi, ophi):
        c, s = ca.cos(phi), ca.sin(phi)
        for ax, ay in ((c, s), (-s, c)):
            for nx, ny in ((ax, ay), (-ax, -ay)):
                gap = -support(ex, ey, ephi, eh[0], eh[1], -nx, -ny) - support(
                    ox, oy, ophi, hl, hw, nx, ny
                )
                cand = (gap, nx, ny)
                sat = cand if sat is None else _select(gap > sat[0], cand, sat)
    ego_c = _box_corners(ex, ey, ephi, eh[0], eh[1])
    nb_c = _box_corners(ox, oy, ophi, hl, hw)
    near = None  # (squared distance, dx, dy), d from the neighbour to the ego
    for corners, edges, sign in ((ego_c, nb_c, 1.0), (nb_c, ego_c, -1.0)):
        for p in corners:
            for i in range(4):
                d2, (qx, qy) = _closest(p, edges[i], edges[(i + 1) % 4])
                cand = (d2, sign * (p[0] - qx), sign * (p[1] - qy))
                near = cand if near is None else _select(d2 < near[0], cand, near)
    dist = ca.sqrt(near[0] + 1e-18)
    apart = sat[0] > 1e-6
    nx = ca.if_else(apart, near[1] / dist, sat[1])
    ny = ca.if_else(apart, near[2] / dist, sat[2])
    pair = ca.Function(
        "fast_plane",
        [ego, nb, nb_half],
        [ca.vertcat(nx, ny), support(ox, oy, ophi, hl, hw, nx, ny)],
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
    return QPFunctions(sensitivity, _plane_function(spec), corners)


class FastMPC:
    """The SQP fast path for one MPC spec (no motion regularizer: that stays with IPOPT)."""

    def __init__(self, spec: MPCSpec, settings: FastSettings | None = None) -> None:
        self.spec = spec
        self.settings = settings or FastSettings()
        self.fn = build_fast(spec)
        self._sens = Buffered(self.fn.sensitivity)
        self._planes_fn = Buffered(self.fn.planes)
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

    # -- pieces ----------------------------------------------------------------------------
    def _rollout(self, u: np.ndarray, z0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """States ``(N, 4)`` and sensitivity ``(4N, 2N)``."""
        z, jac = self._sens(u, z0)
        n = self.spec.horizon
        return z.reshape(n, 4).copy(), jac.reshape(2 * n, 4 * n).T.copy()

    def _planes(
        self, states: np.ndarray, nb_poses: np.ndarray, nb_half: np.ndarray, margins: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Unit normals ``(M, N, 2)`` and required support ``h + d`` ``(M, N)``."""
        m, n = self.spec.slots, self.spec.horizon
        # CasADi reads matrices column-major: a C-order (K, 3) array is the (3, K) matrix
        ego = np.tile(states[:, :3], (m, 1))  # pair j N + k
        halves = np.repeat(np.asarray(nb_half, float), n, axis=0)
        normals, support = self._planes_fn(ego, nb_poses.reshape(-1, 3), halves)
        return normals.reshape(m, n, 2).copy(), support.reshape(m, n) + margins

    def _linearize(self, u, states, sens, u_prev, zref, normals, required, bounds):
        """Cost, its gradient and Gauss-Newton Hessian, constraint values and Jacobian, and
        the largest constraint violation, at inputs ``u`` (rolled out to ``states``, with
        sensitivity ``sens``)."""
        n = self.spec.horizon
        err = (states - zref[1:]).reshape(-1)
        du = self._diff @ u - np.concatenate([u_prev, np.zeros(2 * n - 2)])
        cost = float(err @ (self._wz * err) + u @ (self._wu * u) + du @ (self._wdu * du))
        grad = sens.T @ (self._wz * err) + self._wu * u + self._diff.T @ (self._wdu * du)
        hess = sens.T @ (self._wz[:, None] * sens) + self._h_const
        # plane constraints: n . (p_k + R(phi_k) c_i) - required >= 0
        c, s = np.cos(states[:, 2]), np.sin(states[:, 2])
        cx, cy = self.fn.corners[:, 0], self.fn.corners[:, 1]
        px = states[:, 0, None] + c[:, None] * cx - s[:, None] * cy  # (N, 4)
        py = states[:, 1, None] + s[:, None] * cx + c[:, None] * cy
        dpx = -s[:, None] * cx - c[:, None] * cy  # d/dphi
        dpy = c[:, None] * cx - s[:, None] * cy
        nx, ny = normals[..., 0, None], normals[..., 1, None]  # (M, N, 1)
        gaps = nx * px + ny * py - required[..., None]  # (M, N, 4)
        dphi = nx * dpx + ny * dpy
        s3 = sens.reshape(n, 4, 2 * n)
        jac_gap = (
            nx[..., None] * s3[None, :, None, 0]
            + ny[..., None] * s3[None, :, None, 1]
            + dphi[..., None] * s3[None, :, None, 2]
        )  # (M, N, 4, 2N)
        rows = np.concatenate([gaps.reshape(-1), states[:, 1], states[:, 2], states[:, 3], du])
        jac = np.concatenate([jac_gap.reshape(-1, 2 * n), s3[:, 1], s3[:, 2], s3[:, 3], self._diff])
        lo, hi = bounds
        with np.errstate(invalid="ignore"):
            viol = np.nan_to_num(np.maximum(lo - rows, 0.0) + np.maximum(rows - hi, 0.0))
        return cost, grad, hess, rows, jac, float(viol.max(initial=0.0)), states

    def _bounds(
        self, y_bounds: tuple[float, float], v_cap: np.ndarray | None, active: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        lim, n = self.spec.limits, self.spec.horizon
        corner_lo = np.repeat(np.where(np.asarray(active, bool), 0.0, -np.inf), 4 * n)
        v_hi = np.full(n, lim.v_max) if v_cap is None else np.minimum(lim.v_max, v_cap[1:])
        lo = np.concatenate(
            [corner_lo, np.full(n, y_bounds[0]), np.full(n, -lim.phi_max), np.zeros(n), -self._rate]
        )
        hi = np.concatenate(
            [
                np.full(corner_lo.size, np.inf),
                np.full(n, y_bounds[1]),
                np.full(n, lim.phi_max),
                v_hi,
                self._rate,
            ]
        )
        return lo, hi

    def _qp(self, rows: int) -> tuple[Buffered, dict[str, int]]:
        size = -(-rows // ROW_BUCKET) * ROW_BUCKET
        if size not in self._qps:
            fn = qp_solver(2 * self.spec.horizon, size)
            self._qps[size] = (Buffered(fn), {name: fn.index_in(name) for name in fn.name_in()})
        return self._qps[size]

    def _solve_qp(self, h, g, a, lba, uba, lbx, ubx) -> tuple[np.ndarray, bool]:
        """Solve ``min 1/2 x'hx + g'x, lba <= a x <= uba, lbx <= x <= ubx``; rows that
        cannot bind inside the box (``|a|_1 max|x| `` from the bound) are left out."""
        reach = np.abs(a) @ np.maximum(np.abs(lbx), np.abs(ubx))
        keep = (lba > -reach - ROW_SLACK) | (uba < reach + ROW_SLACK)
        a_k, lo_k, hi_k = a[keep], lba[keep], uba[keep]
        buf, index = self._qp(len(lo_k))
        k, size = len(lo_k), buf.args[index["lba"]].size
        # write into the solver's own argument arrays; x0 and multipliers stay zero
        a_arg = buf.args[index["a"]].reshape(a.shape[1], size)  # column-major (size, 2N)
        a_arg[:, :k], a_arg[:, k:] = a_k.T, 0.0
        for name, value, fill in (("lba", lo_k, -np.inf), ("uba", hi_k, np.inf)):
            buf.args[index[name]][:k], buf.args[index[name]][k:] = value, fill
        for name, value in (("h", h), ("g", g), ("lbx", lbx), ("ubx", ubx)):
            buf.args[index[name]][:] = np.ravel(value)
        x = buf.run()[0].copy()
        # the solver's own flag is not kept on the buffer path: check the answer instead
        ax, tol = a @ x, 1e-6
        ok = bool(
            np.all(np.isfinite(x))
            and np.all(ax >= lba - tol)
            and np.all(ax <= uba + tol)
            and np.all(x >= lbx - tol)
            and np.all(x <= ubx + tol)
        )
        return x, ok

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
    ) -> FastSolution:
        """Solve from the input guess ``u_guess`` ``(N, 2)``; same arguments as
        :meth:`muacp.planning.mpc.OBCAMPC.solve` otherwise."""
        st, n = self.settings, self.spec.horizon
        z0 = np.asarray(z0, float)
        u_prev = np.asarray(u_prev, float)
        zref = np.asarray(zref, float)
        margins = np.asarray(margins, float)
        bounds = self._bounds(y_bounds, v_cap, active)
        u = np.clip(np.asarray(u_guess, float).reshape(-1), self._lbu, self._ubu)

        def at(inputs: np.ndarray, exact: bool = True) -> tuple:
            states, sens = self._rollout(inputs, z0)
            if exact:
                normals, required = self._planes(states, nb_poses, nb_half, margins)
            else:  # the cheaper separating-axis planes: never less conservative
                half = np.array([self.spec.geometry.length / 2, self.spec.geometry.width / 2])
                normals, _, support = separating_axes(states[:, :3], half, nb_poses, nb_half)
                required = support + margins
            return self._linearize(inputs, states, sens, u_prev, zref, normals, required, bounds)

        # the first linearization uses the separating axes; every later iterate, and the
        # plan returned, the exact planes
        cost, grad, hess, rows, jac, viol, states = at(u, exact=False)
        exact = False
        merit = cost + PENALTY * viol
        trust, status, it = st.trust, "max_iterations", 0
        for it in range(1, st.iterations + 1):  # noqa: B007 - the count is reported
            lbx = np.maximum(self._lbu - u, -trust)
            ubx = np.minimum(self._ubu - u, trust)
            step, ok = self._solve_qp(hess, grad, jac, bounds[0] - rows, bounds[1] - rows, lbx, ubx)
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
            merit_c = new[0] + PENALTY * new[5]
            if merit_c <= merit + 1e-9 or new[5] <= st.tolerance < viol:
                u, merit, exact = cand, merit_c, True
                cost, grad, hess, rows, jac, viol, states = new
                trust = min(2.0 * trust, st.trust)
            else:
                trust *= 0.5
                if trust < 1e-3:
                    status = "no_progress"
                    break
        if not exact:  # never return a plan checked against the conservative planes only
            cost, _, _, _, _, viol, states = at(u)
        ok = viol <= st.tolerance and status != "qp_failed"
        if ok and status != "converged":
            status = "feasible"
        plan = np.vstack([z0[None], states])
        return FastSolution(plan, u.reshape(n, 2), bool(ok), status, it, cost)
