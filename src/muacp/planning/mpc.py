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
reference ``(N+1) x 4``, neighbour poses ``M x N x 3`` and half sizes ``M x 2``; the
problem itself (cost, penalties, bounds) is declared in :mod:`muacp.planning.problem`.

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
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from muacp.models.vehicle import MODELS
from muacp.planning.interrupts import interrupts_kept
from muacp.planning.obca import obca_terms
from muacp.planning.problem import (
    MPCProblem,
    MPCSolution,
    MPCSpec,
    corner_row,
    input_bounds,
    input_cost,
    model_step,
    motion_cost,
    rate_bounds,
    soft_penalty,
    speed_caps,
    state_bounds,
    tracking_cost,
)

__all__ = ["OBCAMPC", "MPCSolution", "MPCSpec", "WarmStart", "build_solver", "corner_row"]

SUCCESS_STATUSES = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


@dataclass(frozen=True)
class WarmStart:
    """IPOPT's initial point: a decision vector, with multipliers for a primal-dual start.

    :param x: initial guess of the decision vector
    :param lam_x: bound multipliers (None: primal warm start only)
    :param lam_g: constraint multipliers (None: primal warm start only)
    """

    x: np.ndarray
    lam_x: np.ndarray | None = None
    lam_g: np.ndarray | None = None


class WallClockStop(ca.Callback):
    """IPOPT's per-iteration hook (CasADi's ``iteration_callback``): asks IPOPT to stop
    (``User_Requested_Stop``, a missed deadline) once ``until``, a ``time.perf_counter()``
    instant, has passed, so that a fallback solve ends within the planning call's deadline
    whatever the steps before it took (``max_wall_time`` counts from the solve's own start).
    Shared with its solver; set ``until`` (and the ``clock`` it is read on) before each
    solve."""

    def __init__(self, sizes: dict[str, int]) -> None:
        ca.Callback.__init__(self)
        self.sizes = sizes
        self.until = float("inf")
        self.clock = time.perf_counter
        self.construct("wall_clock_stop", {})

    def get_n_in(self) -> int:
        return ca.nlpsol_n_out()

    def get_n_out(self) -> int:
        return 1

    def get_name_in(self, i: int) -> str:
        return ca.nlpsol_out(i)

    def get_name_out(self, i: int) -> str:
        return "stop"

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        name = ca.nlpsol_out(i)
        return ca.Sparsity.scalar() if name == "f" else ca.Sparsity.dense(self.sizes[name])

    def has_eval_buffer(self) -> bool:
        return True

    def eval_buffer(self, arg, res) -> int:
        """Writes 1 (stop) past ``until``, else 0; reads none of its inputs."""
        memoryview(res[0]).cast("d")[0] = 1.0 if self.clock() > self.until else 0.0
        return 0


@functools.lru_cache(maxsize=32)
def build_solver(spec: MPCSpec) -> tuple[ca.Function, WallClockStop]:
    """The IPOPT solver of ``spec`` and its deadline hook, built once per distinct spec and
    process."""
    n, m = spec.horizon, spec.slots
    step = model_step(spec)
    kappa = ca.SX.sym("kappa", n)  # a parameter of a curved spec only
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
    cost = tracking_cost(z[0], zref[:, 0], qz)
    g = []
    u_last = u_prev
    for s in range(1, n + 1):
        o = 4 + (s - 1) * spec.block_x
        block = w[o : o + spec.block_x]
        u, zs, slack = block[0:2], block[2:6], block[6]
        sigma, gam, mu = block[spec.sigma_slice], block[spec.gamma_slice], block[spec.mu_slice]
        g.append(zs - step(z[-1], u, s - 1, kappa))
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
        cost += tracking_cost(zs, zref[:, s], qz)
        cost += input_cost(u, u_last, qu, qdu)
        cost += soft_penalty(spec.weights.road_slack, slack)
        cost += soft_penalty(spec.weights.margin_slack, sigma, ca.sum1)
        if spec.regularizer:  # eq. (17): the motion the road will really give
            z_hat = step(z_hat, ca.vertcat(reg[1] * u[0], reg[2] * u[1]), s - 1, kappa)
            cost += reg[0] * motion_cost(z_hat, zs, ca.DM(spec.regularizer_weights))
        z.append(zs)
        u_last = u

    params = ca.vertcat(u_prev, ca.vec(zref), nb, nb_half, reg, *([kappa] if spec.curved else []))
    nlp = {"x": w, "p": params, "f": cost, "g": ca.vertcat(*g)}
    rows = nlp["g"].numel()
    stop = WallClockStop(
        {"x": w.numel(), "lam_x": w.numel(), "g": rows, "lam_g": rows, "lam_p": params.numel()}
    )
    opts = {
        "iteration_callback": stop,
        "print_time": False,
        "ipopt.print_level": 0,
        "ipopt.sb": "yes",
        "ipopt.max_iter": spec.max_iter,
        "ipopt.tol": spec.tol,
    }
    if spec.deadline is not None:  # a missed deadline is a failure: the backup is taken
        opts["ipopt.max_wall_time"] = spec.deadline
    if spec.solver != "reference":  # primal-dual warm start (also the fast path's fallback)
        opts.update(
            {
                "ipopt.warm_start_init_point": "yes",
                "ipopt.warm_start_bound_push": 1e-6,
                "ipopt.warm_start_mult_bound_push": 1e-6,
                "ipopt.mu_init": 1e-2,
            }
        )
    return ca.nlpsol("obca_mpc", "ipopt", nlp, opts), stop


class OBCAMPC:
    """A vehicle's MPC: built once (shared per spec), solved each step with warm start.

    :attr:`clock` is what the ``until`` of :meth:`solve` is read on (``time.perf_counter``
    unless the solver chain injects another)."""

    def __init__(self, spec: MPCSpec) -> None:
        self.spec = spec
        self.clock = time.perf_counter
        self._solver, self._stop = build_solver(spec)
        self._lbx, self._ubx = self._variable_bounds()
        self._lbg, self._ubg = self._constraint_bounds()

    def _variable_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        sp = self.spec
        lo = np.full(sp.block_x, -np.inf)
        hi = np.full(sp.block_x, np.inf)
        lo[0:2], hi[0:2] = input_bounds(sp.limits)
        lo[4:6], hi[4:6] = state_bounds(sp.limits)
        lo[6] = 0.0
        lo[7:] = 0.0
        return (
            np.concatenate([np.zeros(4), np.tile(lo, sp.horizon)]),
            np.concatenate([np.zeros(4), np.tile(hi, sp.horizon)]),
        )

    def _constraint_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        sp = self.spec
        rate = rate_bounds(sp.limits, sp.dt)
        lo = np.concatenate(
            [
                np.zeros(4),
                -rate,
                [0.0, 0.0, -np.inf, -np.inf],
                np.tile([-np.inf, 0.0, 0.0, -np.inf], sp.slots),
            ]
        )
        hi = np.concatenate(
            [
                np.zeros(4),
                rate,
                [np.inf, np.inf, 0.0, 0.0],
                np.tile([0.0, 0.0, 0.0, 1.0], sp.slots),
            ]
        )
        return np.tile(lo, sp.horizon), np.tile(hi, sp.horizon)

    def bounds(self, problem: MPCProblem) -> tuple[np.ndarray, ...]:
        """``lbx, ubx, lbg, ubg`` of one problem: ``z_0`` fixed, the speed cap, unused slots
        switched off, the road rows and the margins of eq. (14a)."""
        sp, n = self.spec, self.spec.horizon
        lbx, ubx = self._lbx.copy(), self._ubx.copy()
        lbx[0:4] = ubx[0:4] = problem.z0
        blocks_hi = ubx[4:].reshape(n, sp.block_x)
        if problem.v_cap is not None:
            blocks_hi[:, 5] = speed_caps(sp.limits, problem.v_cap, n)
        g0, m0 = sp.gamma_slice.start, sp.mu_slice.start
        active = problem.active
        for j in np.flatnonzero(~active):
            blocks_hi[:, sp.sigma_slice.start + j] = 0.0
            blocks_hi[:, g0 + 4 * j : g0 + 4 * j + 4] = 0.0
            blocks_hi[:, m0 + 4 * j : m0 + 4 * j + 4] = 0.0
        lbg, ubg = self._lbg.copy(), self._ubg.copy()
        glo, ghi = lbg.reshape(n, sp.block_g), ubg.reshape(n, sp.block_g)
        glo[:, 6:8], ghi[:, 8:10] = problem.y_bounds[0], problem.y_bounds[1]
        ghi[:, 10::4] = -(problem.margins * active[:, None]).T
        return lbx, ubx, lbg, ubg

    def solve(
        self, problem: MPCProblem, start: WarmStart, until: float | None = None
    ) -> MPCSolution:
        """Solve once from ``start`` (clipped into the bounds), stopping at the
        :attr:`clock` instant ``until`` (a missed deadline, None: no such stop); a
        failed evaluation is a status in the solution, never an exception."""
        p = problem
        lbx, ubx, lbg, ubg = self.bounds(p)
        params = np.concatenate(
            [
                p.u_prev,
                p.zref.reshape(-1),
                p.nb_poses.reshape(-1),
                p.nb_half.reshape(-1),
                p.regularizer,
                *([p.curvatures(self.spec.horizon)] if self.spec.curved else []),
            ]
        )
        args = {
            "x0": np.clip(start.x, lbx, ubx),
            "p": params,
            "lbx": lbx,
            "ubx": ubx,
            "lbg": lbg,
            "ubg": ubg,
        }
        if start.lam_x is not None and start.lam_g is not None:
            args["lam_x0"], args["lam_g0"] = start.lam_x, start.lam_g
        self._stop.until = float("inf") if until is None else until
        self._stop.clock = self.clock
        try:
            with interrupts_kept():  # Ctrl-C is KeyboardInterrupt, not a failed solve
                result = self._solver(**args)
        except RuntimeError as exc:  # a failed evaluation: a status, never an exception
            x = args["x0"]
            return self._solution(
                x,
                (False, f"Exception: {str(exc).splitlines()[0][:80]}", 0, float("nan")),
                np.zeros_like(x),
                np.zeros_like(lbg),
            )
        stats = self._solver.stats()
        status = str(stats.get("return_status", "unknown"))
        return self._solution(
            np.asarray(result["x"]).ravel(),
            (
                bool(stats.get("success", False)) or status in SUCCESS_STATUSES,
                status,
                int(stats.get("iter_count", 0)),
                float(result["f"]),
            ),
            np.asarray(result["lam_x"]).ravel(),
            np.asarray(result["lam_g"]).ravel(),
        )

    def _solution(
        self,
        x: np.ndarray,
        outcome: tuple[bool, str, int, float],
        lam_x: np.ndarray,
        lam_g: np.ndarray,
    ) -> MPCSolution:
        """The solution of decision vector ``x``; ``outcome`` is ``(success, status,
        iterations, cost)``."""
        blocks = x[4:].reshape(self.spec.horizon, self.spec.block_x)
        success, status, iterations, cost = outcome
        return MPCSolution(
            states=np.vstack([x[0:4], blocks[:, 2:6]]),
            inputs=blocks[:, 0:2].copy(),
            success=success,
            status=status,
            iterations=iterations,
            cost=cost,
            x=x,
            lam_x=lam_x,
            lam_g=lam_g,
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
