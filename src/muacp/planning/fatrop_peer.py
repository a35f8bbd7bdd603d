"""The OBCA MPC of :mod:`muacp.planning.mpc` stated stage by stage for fatrop, the benchmark's
structure-exploiting interior-point peer.

fatrop (Vanroye, De Schutter, Decré, "FATROP: A Fast Constrained Optimal Control Problem
Solver for Robot Trajectory Optimization and Control", IROS 2023; bundled with CasADi as an
``nlpsol`` plugin) solves optimal control problems whose variables come stage by stage,
``x_0 u_0 x_1 u_1 ... x_N u_N``, and whose constraints are, per stage, the gap-closing
dynamics ``x_{k+1} = F_k(x_k, u_k)`` followed by that stage's path constraints in ``x_k,
u_k`` only. The IPOPT MPC's layout is not of that form: its rate rows ``u_s - u_{s-1}``
reach back a stage, and its automatic structure detection reads the OBCA dual equalities
(14b-c) as dynamics. Here the same problem (eq. 16 subject to eq. 7-9, 2/11 and 14, with
the same soft road edges and margins) is stated with

- states ``x_k = (z_k, u_{k-1})`` (the last input as a state, so the rate row of eq. 9 is a
  path constraint of one stage; ``u_{-1}`` is the previous input);
- controls ``u_k = (u_k, e_k, sigma_k, gamma_k, mu_k)`` (no input at the last stage, no
  slacks or duals at the first, where ``z_0`` is fixed);
- per stage the dynamics of eq. (2)/(11) and ``u_{k-1}``'s copy, then the rate rows, the
  road-edge rows and eq. (14a-d) per slot,

and :class:`FatropMPC` maps it onto :class:`muacp.planning.mpc.OBCAMPC`'s decision vector,
bounds and warm starts, so that the solver chain drives it as it drives plain IPOPT
(``solver.name: reference``: primal warm start from the shifted last solution).
"""

from __future__ import annotations

import functools

import casadi as ca
import numpy as np

from muacp.planning.interrupts import interrupts_kept
from muacp.planning.mpc import OBCAMPC, WarmStart
from muacp.planning.obca import obca_terms
from muacp.planning.problem import (
    MPCProblem,
    MPCSolution,
    MPCSpec,
    corner_row,
    input_cost,
    model_step,
    soft_penalty,
    tracking_cost,
)

NX = 6
"""States per stage: ``z_k`` and the last input ``u_{k-1}``."""


def stage_sizes(spec: MPCSpec) -> tuple[list[int], list[int], list[int]]:
    """fatrop's ``nx, nu, ng`` per stage ``k = 0..N`` for ``spec``."""
    n, m = spec.horizon, spec.slots
    duals = 1 + 9 * m  # e, sigma, gamma, mu
    nu = [2] + [2 + duals] * (n - 1) + [duals]
    ng = [2] + [6 + 4 * m] * (n - 1) + [4 + 4 * m]
    return [NX] * (n + 1), nu, ng


def layout(spec: MPCSpec) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Where the stage-wise problem keeps the IPOPT MPC's variables and rows: the stage
    vector's index of every entry of :class:`~muacp.planning.mpc.OBCAMPC`'s decision vector
    ``(4 + N block_x,)``; the stage vector's index of each copy ``u_{k-1}`` and the decision
    vector's index of ``u_{k-1}`` (-1: the previous input) ``(N + 1,)`` each; the stage
    rows' index of every IPOPT row ``(N block_g,)`` (the other stage rows are the copies'
    gap-closing rows, equalities at 0)."""
    n, m = spec.horizon, spec.slots
    nx, nu, ng = stage_sizes(spec)
    offset = np.concatenate([[0], np.cumsum(np.add(nx, nu))])  # stage k starts at offset[k]
    where = np.empty(4 + n * spec.block_x, int)
    where[0:4] = np.arange(4)
    copies, sources = offset[:-1] + 4, np.full(n + 1, -1)
    for s in range(1, n + 1):
        b = 4 + (s - 1) * spec.block_x
        where[b : b + 2] = offset[s - 1] + NX + np.arange(2)  # u_{s-1}: a control of stage s-1
        where[b + 2 : b + 6] = offset[s] + np.arange(4)  # z_s
        first = offset[s] + NX + (2 if s < n else 0)  # e_s, sigma_s, gamma_s, mu_s
        where[b + 6 : b + spec.block_x] = first + np.arange(1 + 9 * m)
        sources[s] = b
    rows = np.empty(n * spec.block_g, int)
    start = 0
    row_of = []  # per stage: (first gap row, first path row)
    for k in range(n + 1):
        gap = nx[k + 1] if k < n else 0
        row_of.append((start, start + gap))
        start += gap + ng[k]
    for s in range(1, n + 1):
        g = (s - 1) * spec.block_g
        rows[g : g + 4] = row_of[s - 1][0] + np.arange(4)  # z_s's dynamics: stage s-1
        rows[g + 4 : g + 6] = row_of[s - 1][1] + np.arange(2)  # u_{s-1} - u_{s-2}: stage s-1
        path = row_of[s][1] + (2 if s < n else 0)  # road and OBCA rows of stage s
        rows[g + 6 : g + spec.block_g] = path + np.arange(4 + 4 * m)
    return where, copies, sources, rows


@functools.lru_cache(maxsize=8)
def build_fatrop(spec: MPCSpec) -> ca.Function:
    """fatrop's solver of ``spec`` stated stage by stage (see the module docstring), with the
    IPOPT MPC's parameter vector."""
    if spec.regularizer:
        raise ValueError("the fatrop peer states no motion regularizer")
    n, m = spec.horizon, spec.slots
    step = model_step(spec)
    nx, nu, ng = stage_sizes(spec)
    qz, qu, qdu = (ca.DM(spec.weights.q_z), ca.DM(spec.weights.q_u), ca.DM(spec.weights.q_du))
    half = (spec.geometry.length / 2, spec.geometry.width / 2)
    u_prev = ca.SX.sym("u_prev", 2)
    zref = ca.SX.sym("zref", 4, n + 1)
    nb = ca.SX.sym("nb", 3 * m * n)
    nb_half = ca.SX.sym("nb_half", 2 * m)
    reg = ca.SX.sym("reg", 3)
    kappa = ca.SX.sym("kappa", n)
    xs = [ca.SX.sym(f"x{k}", nx[k]) for k in range(n + 1)]
    us = [ca.SX.sym(f"u{k}", nu[k]) for k in range(n + 1)]
    cost, g = 0, []
    for k in range(n + 1):
        z, u_last = xs[k][0:4], xs[k][4:6]
        cost += tracking_cost(z, zref[:, k], qz)
        ctrl = us[k]
        if k < n:
            u, rest = ctrl[0:2], ctrl[2:]
            g.append(xs[k + 1] - ca.vertcat(step(z, u, k, kappa), u))  # gap-closing
            g.append(u - u_last)  # eq. (9)
            cost += input_cost(u, u_last, qu, qdu)
        else:
            rest = ctrl
        if k == 0:
            continue
        slack, sigma = rest[0], rest[1 : 1 + m]
        gam, mu = rest[1 + m : 1 + 5 * m], rest[1 + 5 * m : 1 + 9 * m]
        g.append(
            ca.vertcat(
                *(corner_row(z[1], z[2], a, spec.geometry) + slack for a in (1, -1)),
                *(corner_row(z[1], z[2], a, spec.geometry) - slack for a in (1, -1)),
            )
        )
        for j in range(m):
            q = 3 * (j * n + (k - 1))
            terms = obca_terms(
                (z[0], z[1], z[2]),
                half,
                (nb[q], nb[q + 1], nb[q + 2]),
                (nb_half[2 * j], nb_half[2 * j + 1]),
                gam[4 * j : 4 * j + 4],
                mu[4 * j : 4 * j + 4],
            )
            g.append(ca.vertcat(terms[0] - sigma[j], *terms[1:]))
        cost += soft_penalty(spec.weights.road_slack, slack)
        cost += soft_penalty(spec.weights.margin_slack, sigma, ca.sum1)
    w = ca.vertcat(*(v for k in range(n + 1) for v in (xs[k], us[k])))
    params = ca.vertcat(u_prev, ca.vec(zref), nb, nb_half, reg, *([kappa] if spec.curved else []))
    nlp = {"x": w, "p": params, "f": cost, "g": ca.vertcat(*g)}
    opts = {
        "structure_detection": "manual",
        "N": n,
        "nx": nx,
        "nu": nu,
        "ng": ng,
        "expand": True,
        "print_time": False,
        "fatrop": {"print_level": 0, "max_iter": spec.max_iter, "tol": spec.tol},
    }
    return ca.nlpsol("obca_fatrop", "fatrop", nlp, opts)


class FatropMPC(OBCAMPC):
    """:class:`~muacp.planning.mpc.OBCAMPC` solved by fatrop on the stage-wise statement:
    the same decision vector, bounds, parameters, warm starts and solution (its
    multipliers are not mapped back: zeros, as a primal warm start needs none)."""

    def __init__(self, spec: MPCSpec) -> None:
        super().__init__(spec)
        self._fatrop = build_fatrop(spec)
        self._where, self._copies, self._sources, self._rows = layout(spec)
        self._nv = self._fatrop.nnz_in("x0")
        self._ng = self._fatrop.nnz_in("lbg")

    def to_stages(self, x: np.ndarray, u_prev: np.ndarray) -> np.ndarray:
        """The stage vector of decision vector ``x`` (the copies ``u_{k-1}`` filled in)."""
        v = np.zeros(self._nv)
        v[self._where] = x
        v[self._copies[:, None] + np.arange(2)] = np.where(
            self._sources[:, None] < 0,
            np.asarray(u_prev, float)[None],
            x[np.maximum(self._sources, 0)[:, None] + np.arange(2)],
        )
        return v

    def solve(
        self, problem: MPCProblem, start: WarmStart, until: float | None = None
    ) -> MPCSolution:
        """Solve once from ``start``'s primal point (clipped into the bounds); ``until`` is
        not read (the benchmark's peer runs to convergence)."""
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
        x0 = np.clip(start.x, lbx, ubx)
        lo, hi = self.to_stages(lbx, p.u_prev), self.to_stages(ubx, p.u_prev)
        glo, ghi = np.zeros(self._ng), np.zeros(self._ng)
        glo[self._rows], ghi[self._rows] = lbg, ubg
        args = {
            "x0": self.to_stages(x0, p.u_prev),
            "p": params,
            "lbx": lo,
            "ubx": hi,
            "lbg": glo,
            "ubg": ghi,
        }
        try:
            with interrupts_kept():
                result = self._fatrop(**args)
        except RuntimeError as exc:
            return self._solution(
                x0,
                (False, f"Exception: {str(exc).splitlines()[0][:80]}", 0, float("nan")),
                np.zeros_like(x0),
                np.zeros_like(lbg),
            )
        stats = self._fatrop.stats()
        v = np.asarray(result["x"]).ravel()
        return self._solution(
            v[self._where],
            (
                bool(stats.get("success", False)),
                str(stats.get("return_status", "unknown")),
                int(stats.get("iter_count", 0)),
                float(result["f"]),
            ),
            np.zeros_like(x0),
            np.zeros_like(lbg),
        )


def use_fatrop(planner) -> None:
    """Have an MPC planner's solver chain (``solver.name: reference``, plain IPOPT) solve
    with :class:`FatropMPC` instead, warm-started as it warm-starts IPOPT."""
    chain = planner.chain
    peer = FatropMPC(chain.spec)
    peer.clock = chain.clock
    chain.mpc = peer
