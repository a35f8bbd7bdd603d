"""The MPC of one vehicle: eq. (16) subject to eq. (7)-(9), (2)/(11) and OBCA eq. (14).

Built once with CasADi and IPOPT, solved every step. Decision vector, in blocks per step
so that a warm start is a shift of whole blocks::

    w = [z_0 | u_0 z_1 e_1 sigma_1 gamma_1 mu_1 | ... | u_{N-1} z_N e_N sigma_N gamma_N mu_N]

with ``e_s >= 0`` the slack of the soft road-edge bounds, ``sigma_s >= 0`` (``M``) the slacks of
the margins and ``gamma_s, mu_s`` the OBCA duals of the ``M`` neighbour slots (``4 M`` each).
``z_0`` is fixed through its bounds. Constraints,
also in blocks per step ``s = 1..N``: dynamics (4), input rate eq. (9) (2), road edges (4:
``y -+ (L/2) phi`` against each edge, which keeps the corners on the road,
:func:`corner_row`),
and per slot eq. (14a) with the margin ``d`` as its upper bound ``-d``, eq. (14b-c) with ``s``
eliminated (2), eq. (14d) as ``||A_j^T mu||^2 <= 1`` (1). Parameters: previous input, the
reference ``(N+1) x 4``, neighbour poses ``M x N x 3`` and half sizes ``M x 2``.

Cost, eq. (16): ``sum_s ||z_s - z_ref_s||^2_Qz + sum_s ||u_s||^2_Qu + ||u_s - u_{s-1}||^2_Qdu``
plus ``w_e (e_s + e_s^2)`` for the road slack and ``w_sigma (sigma + sigma^2)`` for the margin
slacks. Both are exact penalties: with weights above the constraints' multipliers the solution
is that of the hard constraints whenever one exists, and the problem stays feasible when
neighbours' predictions leave no room (two plans made against each other's previous plans can
be inconsistent); the pre-collision check then sees the shortfall and takes the backup. An
unused slot has its slack and duals fixed to 0 by bounds and margin 0, so it is switched off
without rebuilding.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import casadi as ca
import numpy as np

from muacp.config import Weights
from muacp.models.limits import Limits
from muacp.models.vehicle import MODELS, VehicleGeometry
from muacp.planning.obca import obca_terms

SUCCESS_STATUSES = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


def corner_row(y, phi, side, geometry: VehicleGeometry):
    """A road-edge row, linear in the state: ``y + side (L/2) phi`` (``side`` +-1), bounded
    by the centre's bounds at heading 0 (``y_lo <= . <= y_hi``, the edges less half the
    width). The two rows per edge hold the footprint's corners, not only its centre, on the
    road: the outermost corner reaches ``(L/2)|sin(phi)| - (W/2)(1 - cos(phi))`` beyond
    ``y -+ W/2``, no more than ``(L/2)|phi|``, for any ``|phi| < pi/2`` (conservative by
    ``(L/2)(|phi| - |sin phi|) + (W/2)(1 - cos phi)``: 3 cm at 0.25 rad, 24 cm at the 0.6 rad
    heading limit, for a 4.5 m x 1.8 m car); linear rows cost IPOPT no curvature."""
    return y + side * (geometry.length / 2) * phi


@dataclass(frozen=True)
class MPCSpec:
    """Everything fixed when an MPC is built; equal specs share one compiled solver.

    :param horizon: ``N`` [steps]
    :param slots: neighbour slots ``M`` [-]
    :param dt: step [s]
    :param geometry: the ego's geometry
    :param limits: actuator and state limits
    :param weights: cost weights
    :param model: ``exact`` or ``small_angle`` dynamics
    :param max_iter: IPOPT iteration limit
    :param tol: IPOPT tolerance
    :param regularizer: include the motion regularizer ``alpha ||z_hat - z||^2`` (eq. 17)
    :param solver: ``fast`` or ``ipopt`` (IPOPT warm-started in primal and dual variables; for
        ``fast`` the fallback of :mod:`muacp.planning.sqp`) or
        ``reference`` (plain IPOPT, primal warm start only), the benchmark's baseline
    """

    horizon: int
    slots: int
    dt: float
    geometry: VehicleGeometry
    limits: Limits
    weights: Weights
    model: str = "exact"
    max_iter: int = 150
    tol: float = 1e-6
    regularizer: bool = False
    solver: str = "fast"

    @property
    def block_x(self) -> int:
        """Decision variables per step block: ``u (2), z (4), e (1), sigma, gamma, mu``."""
        return 7 + 9 * self.slots

    @property
    def sigma_slice(self) -> slice:
        """Margin slacks of the ``M`` slots inside a step block."""
        return slice(7, 7 + self.slots)

    @property
    def gamma_slice(self) -> slice:
        """Ego duals ``gamma`` (4 per slot) inside a step block."""
        return slice(7 + self.slots, 7 + 5 * self.slots)

    @property
    def mu_slice(self) -> slice:
        """Neighbour duals ``mu`` (4 per slot) inside a step block."""
        return slice(7 + 5 * self.slots, 7 + 9 * self.slots)

    @property
    def block_g(self) -> int:
        """Constraints per step block."""
        return 10 + 4 * self.slots


@dataclass(frozen=True)
class MPCSolution:
    """One solve.

    :param states: ``(N+1, 4)`` planned states (driving frame)
    :param inputs: ``(N, 2)`` planned inputs
    :param success: IPOPT reported convergence
    :param status: IPOPT's return status
    :param iterations: IPOPT iterations
    :param cost: objective value
    :param x: full decision vector, for the next warm start
    :param lam_x: bound multipliers
    :param lam_g: constraint multipliers
    """

    states: np.ndarray
    inputs: np.ndarray
    success: bool
    status: str
    iterations: int
    cost: float
    x: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray


@functools.lru_cache(maxsize=32)
def build_solver(spec: MPCSpec) -> ca.Function:
    """The IPOPT solver of ``spec``, built once per distinct spec and process."""
    n, m = spec.horizon, spec.slots
    step = MODELS[spec.model]
    qz, qu, qdu = (ca.DM(spec.weights.q_z), ca.DM(spec.weights.q_u), ca.DM(spec.weights.q_du))
    half = (spec.geometry.length / 2, spec.geometry.width / 2)

    w = ca.SX.sym("w", 4 + n * spec.block_x)
    u_prev = ca.SX.sym("u_prev", 2)
    zref = ca.SX.sym("zref", 4, n + 1)
    nb = ca.SX.sym("nb", 3 * m * n)
    nb_half = ca.SX.sym("nb_half", 2 * m)
    reg = ca.SX.sym("reg", 3)  # alpha_t, estimated response ratios of a and delta

    z = [w[0:4]]
    z_hat = w[0:4]
    cost = ca.dot(qz, (z[0] - zref[:, 0]) ** 2)
    g = []
    u_last = u_prev
    for s in range(1, n + 1):
        o = 4 + (s - 1) * spec.block_x
        block = w[o : o + spec.block_x]
        u, zs, slack = block[0:2], block[2:6], block[6]
        sigma, gam, mu = block[spec.sigma_slice], block[spec.gamma_slice], block[spec.mu_slice]
        g.append(zs - step(z[-1], u, spec.geometry, spec.dt))
        g.append(u - u_last)
        g.append(
            ca.vertcat(  # road edges: y -+ (L/2) phi above the lower one, below the upper
                *(corner_row(zs[1], zs[2], a, spec.geometry) + slack for a in (1, -1)),
                *(corner_row(zs[1], zs[2], a, spec.geometry) - slack for a in (1, -1)),
            )
        )
        for j in range(m):
            q = 3 * (j * n + (s - 1))
            terms = obca_terms(
                (zs[0], zs[1], zs[2]),
                half,
                (nb[q], nb[q + 1], nb[q + 2]),
                (nb_half[2 * j], nb_half[2 * j + 1]),
                gam[4 * j : 4 * j + 4],
                mu[4 * j : 4 * j + 4],
            )
            g.append(ca.vertcat(terms[0] - sigma[j], *terms[1:]))
        cost += ca.dot(qz, (zs - zref[:, s]) ** 2)
        cost += ca.dot(qu, u**2) + ca.dot(qdu, (u - u_last) ** 2)
        cost += spec.weights.road_slack * (slack + slack**2)
        cost += spec.weights.margin_slack * (ca.sum1(sigma) + ca.sumsqr(sigma))
        if spec.regularizer:  # eq. (17): the motion the road will really give
            z_hat = step(z_hat, ca.vertcat(reg[1] * u[0], reg[2] * u[1]), spec.geometry, spec.dt)
            cost += reg[0] * ca.sumsqr(z_hat - zs)
        z.append(zs)
        u_last = u

    params = ca.vertcat(u_prev, ca.vec(zref), nb, nb_half, reg)
    nlp = {"x": w, "p": params, "f": cost, "g": ca.vertcat(*g)}
    opts = {
        "print_time": False,
        "ipopt.print_level": 0,
        "ipopt.sb": "yes",
        "ipopt.max_iter": spec.max_iter,
        "ipopt.tol": spec.tol,
    }
    if spec.solver != "reference":  # primal-dual warm start (also the fast path's fallback)
        opts.update(
            {
                "ipopt.warm_start_init_point": "yes",
                "ipopt.warm_start_bound_push": 1e-6,
                "ipopt.warm_start_mult_bound_push": 1e-6,
                "ipopt.mu_init": 1e-2,
            }
        )
    return ca.nlpsol("obca_mpc", "ipopt", nlp, opts)


class OBCAMPC:
    """A vehicle's MPC: built once (shared per spec), solved each step with warm start."""

    def __init__(self, spec: MPCSpec) -> None:
        self.spec = spec
        self._solver = build_solver(spec)
        self._lbx, self._ubx = self._variable_bounds()
        self._lbg, self._ubg = self._constraint_bounds()

    def _variable_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        sp, lim = self.spec, self.spec.limits
        lo = np.full(sp.block_x, -np.inf)
        hi = np.full(sp.block_x, np.inf)
        lo[0:2], hi[0:2] = (lim.a_min, -lim.delta_max), (lim.a_max, lim.delta_max)
        lo[4:6], hi[4:6] = (-lim.phi_max, 0.0), (lim.phi_max, lim.v_max)
        lo[6] = 0.0
        lo[7:] = 0.0
        return (
            np.concatenate([np.zeros(4), np.tile(lo, sp.horizon)]),
            np.concatenate([np.zeros(4), np.tile(hi, sp.horizon)]),
        )

    def _constraint_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        sp, lim = self.spec, self.spec.limits
        dd = lim.ddelta_max * sp.dt
        lo = np.concatenate(
            [
                np.zeros(4),
                [-lim.da_max, -dd],
                [0.0, 0.0, -np.inf, -np.inf],
                np.tile([-np.inf, 0.0, 0.0, -np.inf], sp.slots),
            ]
        )
        hi = np.concatenate(
            [
                np.zeros(4),
                [lim.da_max, dd],
                [np.inf, np.inf, 0.0, 0.0],
                np.tile([0.0, 0.0, 0.0, 1.0], sp.slots),
            ]
        )
        return np.tile(lo, sp.horizon), np.tile(hi, sp.horizon)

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
        x0: np.ndarray,
        lam_x0: np.ndarray | None = None,
        lam_g0: np.ndarray | None = None,
        regularizer: tuple[float, float, float] = (0.0, 1.0, 1.0),
        v_cap: np.ndarray | None = None,
    ) -> MPCSolution:
        """Solve once.

        :param z0: current state (driving frame)
        :param u_prev: previous input ``u_{t-1}``
        :param zref: ``(N+1, 4)`` reference
        :param nb_poses: ``(M, N, 3)`` neighbour poses for steps ``1..N``
        :param nb_half: ``(M, 2)`` neighbour half sizes [m]
        :param margins: ``(M, N)`` safety margins ``d_kj,t`` [m]
        :param active: ``(M,)`` which slots hold a neighbour
        :param y_bounds: bounds on the centre's lateral position at heading 0 (the road
            edges less half the width); with a heading, on the corners (:func:`corner_row`)
            [m]
        :param x0: initial guess of the decision vector
        :param regularizer: ``(alpha_t, g_a, g_delta)`` of the motion regularizer
        :param v_cap: ``(N+1,)`` upper bounds on the speed over the horizon [m/s] (step 0
            unused), tighter than ``v_max`` behind uncooperative traffic
        """
        sp = self.spec
        n = sp.horizon
        lbx, ubx = self._lbx.copy(), self._ubx.copy()
        lbx[0:4] = ubx[0:4] = z0
        blocks_hi = ubx[4:].reshape(n, sp.block_x)
        if v_cap is not None:
            blocks_hi[:, 5] = np.minimum(blocks_hi[:, 5], np.asarray(v_cap, float)[1:])
        g0, m0 = sp.gamma_slice.start, sp.mu_slice.start
        for j in np.flatnonzero(~active):
            blocks_hi[:, sp.sigma_slice.start + j] = 0.0
            blocks_hi[:, g0 + 4 * j : g0 + 4 * j + 4] = 0.0
            blocks_hi[:, m0 + 4 * j : m0 + 4 * j + 4] = 0.0
        lbg, ubg = self._lbg.copy(), self._ubg.copy()
        glo, ghi = lbg.reshape(n, sp.block_g), ubg.reshape(n, sp.block_g)
        glo[:, 6:8], ghi[:, 8:10] = y_bounds[0], y_bounds[1]
        ghi[:, 10::4] = -(margins * active[:, None]).T
        params = np.concatenate(
            [u_prev, zref.reshape(-1), nb_poses.reshape(-1), nb_half.reshape(-1), regularizer]
        )
        args = {
            "x0": np.clip(x0, lbx, ubx),
            "p": params,
            "lbx": lbx,
            "ubx": ubx,
            "lbg": lbg,
            "ubg": ubg,
        }
        if lam_x0 is not None and lam_g0 is not None:
            args["lam_x0"], args["lam_g0"] = lam_x0, lam_g0
        try:
            result = self._solver(**args)
        except RuntimeError as exc:  # a failed evaluation: a status, never an exception
            x = args["x0"]
            blocks = x[4:].reshape(n, sp.block_x)
            return MPCSolution(
                states=np.vstack([x[0:4], blocks[:, 2:6]]),
                inputs=blocks[:, 0:2].copy(),
                success=False,
                status=f"Exception: {str(exc).splitlines()[0][:80]}",
                iterations=0,
                cost=float("nan"),
                x=x,
                lam_x=np.zeros_like(x),
                lam_g=np.zeros_like(lbg),
            )
        stats = self._solver.stats()
        x = np.asarray(result["x"]).ravel()
        blocks = x[4:].reshape(n, sp.block_x)
        status = str(stats.get("return_status", "unknown"))
        return MPCSolution(
            states=np.vstack([x[0:4], blocks[:, 2:6]]),
            inputs=blocks[:, 0:2].copy(),
            success=bool(stats.get("success", False)) or status in SUCCESS_STATUSES,
            status=status,
            iterations=int(stats.get("iter_count", 0)),
            cost=float(result["f"]),
            x=x,
            lam_x=np.asarray(result["lam_x"]).ravel(),
            lam_g=np.asarray(result["lam_g"]).ravel(),
        )

    def pack(
        self, states: np.ndarray, inputs: np.ndarray, gamma: np.ndarray, mu: np.ndarray
    ) -> np.ndarray:
        """A decision vector from states, inputs and duals (``(N, M, 4)``), zero slacks."""
        n, m = self.spec.horizon, self.spec.slots
        blocks = np.concatenate(
            [inputs, states[1:], np.zeros((n, 1 + m)), gamma.reshape(n, -1), mu.reshape(n, -1)],
            axis=1,
        )
        return np.concatenate([states[0], blocks.ravel()])

    def unpack_duals(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The OBCA duals ``gamma, mu`` ``(N, M, 4)`` of a decision vector."""
        sp = self.spec
        n, m = sp.horizon, sp.slots
        blocks = x[4:].reshape(n, sp.block_x)
        return (blocks[:, sp.gamma_slice].reshape(n, m, 4), blocks[:, sp.mu_slice].reshape(n, m, 4))

    def with_duals(self, x: np.ndarray, gamma: np.ndarray, mu: np.ndarray) -> np.ndarray:
        """A copy of decision vector ``x`` with its OBCA duals replaced."""
        sp = self.spec
        x = x.copy()
        blocks = x[4:].reshape(sp.horizon, sp.block_x)
        blocks[:, sp.gamma_slice] = gamma.reshape(sp.horizon, -1)
        blocks[:, sp.mu_slice] = mu.reshape(sp.horizon, -1)
        return x

    def margin_slack(self, solution: MPCSolution) -> np.ndarray:
        """How far ``(N, M)`` each margin of eq. (14a) was relaxed in a solution [m-ish]."""
        sp = self.spec
        return solution.x[4:].reshape(sp.horizon, sp.block_x)[:, sp.sigma_slice]

    def shift(
        self, solution: MPCSolution, z0: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Warm start for the next step: every block moved one step earlier, last repeated.

        Primal and dual values are shifted alike; the new last state is the old last state
        propagated with the last input.
        """
        sp = self.spec
        n = sp.horizon
        step = MODELS[sp.model]
        bx = solution.x[4:].reshape(n, sp.block_x)
        new = np.vstack([bx[1:], bx[-1:]])
        new[-1, 2:6] = step(bx[-1, 2:6], bx[-1, 0:2], sp.geometry, sp.dt)
        x = np.concatenate([z0, new.ravel()])
        lx = solution.lam_x[4:].reshape(n, sp.block_x)
        lam_x = np.concatenate([np.zeros(4), np.vstack([lx[1:], lx[-1:]]).ravel()])
        lg = solution.lam_g.reshape(n, sp.block_g)
        lam_g = np.vstack([lg[1:], lg[-1:]]).ravel()
        return x, lam_x, lam_g
