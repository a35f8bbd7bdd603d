"""The fast path's QP stated stage by stage, for HPIPM (CasADi's ``conic`` plugin ``hpipm``).

HPIPM (Frison, Diehl, "HPIPM: a high-performance quadratic programming framework for model
predictive control", IFAC 2020) solves QPs of optimal control form by a Riccati recursion
over the horizon, at a cost linear in ``N``; the fast path's QP (:func:`muacp.planning.sqp.
dense_qp`) is condensed onto the inputs, dense, and solved by DAQP at a cost that grows
faster. :func:`stage_qp` states the same QP of one SQP step stage by stage, with

- states ``x_k = (dz_k, du_{k-1})``: the step in the state of step ``k`` and the last input
  step (so that the rate rows of eq. 9 and their cost are stage-local);
- controls ``u_k = (du_k, e_k)``: the input step and a slack per neighbour slot;
- dynamics ``dz_{k+1} = A_k dz_k + B_k du_k``, with ``B_k`` and ``A_k`` read off the
  sensitivity ``S`` of the linearization (``S_{k+1} = A_k S_k`` on the inputs before
  ``k``, ``B_k`` its block at input ``k``; exact on the steps the inputs can reach);
- per stage ``k`` the rows of state ``k + 1`` (planes of every slot and corner, road edges,
  heading, speed) through the dynamics, ``c' (A_k dz_k + B_k du_k)``, with ``c`` from the
  condensed row ``c' S_{k+1}``, and the rate rows ``du_k - du_{k-1}``,

in a structure fixed per MPC spec (every slot's four corner rows; rows the condensed QP
left out get infinite bounds, slacks it did not relax get no row coefficients and so stay
at 0). :class:`HpipmQP` solves it; the benchmark ``benchmarks/qp_solvers.py`` compares it
with DAQP on the condensed QP at N = 10..60 (docs/results/performance-qp.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from muacp.planning.problem import MPCSpec, soft_penalty_qp
from muacp.planning.sqp import DenseQP, Fixed, Linearization

NX = 6
"""States per stage: ``dz_k`` and ``du_{k-1}``."""


def structure(spec: MPCSpec) -> tuple[list[int], list[int], list[int]]:
    """HPIPM's ``nx``, ``nu`` and ``ng`` per stage ``k = 0..N`` for ``spec``."""
    n, m = spec.horizon, spec.slots
    return [NX] * (n + 1), [2 + m] * n + [0], [4 * m + 6] * n + [0]


@dataclass(frozen=True)
class StageQP:
    """One QP stage by stage: ``min 1/2 v'Hv + q'v`` s.t. ``lba <= A v <= uba``,
    ``lbx <= v <= ubx``, ``v = (x_0, u_0, ..., x_{N-1}, u_{N-1}, x_N)``; ``inputs`` the
    indices of ``du_0, ..., du_{N-1}`` in ``v``."""

    h: np.ndarray
    q: np.ndarray
    a: np.ndarray
    lba: np.ndarray
    uba: np.ndarray
    lbx: np.ndarray
    ubx: np.ndarray
    inputs: np.ndarray


def _dynamics(sens: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """``A_k`` ``(N, 4, 4)`` and ``B_k`` ``(N, 4, 2)`` from the sensitivity ``(4N, 2N)``
    (``A_0`` is 0: ``dz_0 = 0``)."""
    s = sens.reshape(n, 4, 2 * n)
    b = np.stack([s[k, :, 2 * k : 2 * k + 2] for k in range(n)])
    a = np.zeros((n, 4, 4))
    for k in range(1, n):  # S_{k+1}[:, :2k] = A_k S_k[:, :2k]
        a[k] = np.linalg.lstsq(s[k - 1, :, : 2 * k].T, s[k, :, : 2 * k].T, rcond=None)[0].T
    return a, b


def stage_qp(spec: MPCSpec, lin: Linearization, fixed: Fixed, qp: DenseQP) -> StageQP:
    """The QP ``qp`` (:func:`muacp.planning.sqp.dense_qp` of ``lin``) stated stage by stage
    (see the module docstring): the same minimizer in the input steps."""
    n = spec.horizon
    nx, nu, ng = structure(spec)
    width = NX + nu[0]  # a stage's variables
    nv = n * width + NX
    rows_per = NX + ng[0]
    a_dyn, b_dyn = _dynamics(lin.sens, n)
    h = np.zeros((nv, nv))
    q = np.zeros(nv)
    a = np.zeros((n * rows_per, nv))
    lba, uba = np.full(n * rows_per, -np.inf), np.full(n * rows_per, np.inf)
    lbx, ubx = np.full(nv, -np.inf), np.full(nv, np.inf)
    layout = (width, rows_per)
    _stage_cost_and_dynamics(
        spec, lin, fixed, qp, (a_dyn, b_dyn), layout, (h, q, a, lba, uba, lbx, ubx)
    )
    # x_0 enters no row and no cost but its own identity: it is 0 without a bound (an
    # equal lower and upper bound stalls HPIPM's interior point)
    _place_rows(spec, lin, qp, (a_dyn, b_dyn), layout, (a, lba, uba))
    inputs = (np.arange(n) * width + NX)[:, None] + np.arange(2)
    return StageQP(h, q, a, lba, uba, lbx, ubx, inputs.reshape(-1))


def _stage_cost_and_dynamics(
    spec: MPCSpec,
    lin: Linearization,
    fixed: Fixed,
    qp: DenseQP,
    dynamics: tuple[np.ndarray, np.ndarray],
    layout: tuple[int, int],
    out: tuple[np.ndarray, ...],
) -> None:
    """Fill ``out`` ``(h, q, a, lba, uba, lbx, ubx)`` with each stage's cost (eq. (16)
    halved, as in the condensed QP), its input and slack bounds and its dynamics rows."""
    n, m, w = spec.horizon, spec.slots, spec.weights
    width, rows_per = layout
    a_dyn, b_dyn = dynamics
    h, q, a, lba, uba, lbx, ubx = out
    wz, qu, qdu = np.asarray(w.q_z), np.asarray(w.q_u), np.asarray(w.q_du)
    err = lin.states - fixed.zref[1:]  # (N, 4): state k + 1
    du_vec = lin.rows[-2 * n :].reshape(n, 2)  # u_k - u_{k-1}
    u = fixed.u_prev + np.cumsum(du_vec, axis=0)
    slack_h, slack_g = soft_penalty_qp(np.full(m, w.margin_slack))
    for k in range(n + 1):
        o = k * width
        if k > 0:
            h[o : o + 4, o : o + 4] = np.diag(wz)
            q[o : o + 4] = wz * err[k - 1]
        else:
            h[o : o + NX, o : o + NX] = np.eye(NX)  # x_0 = 0: no cost, no coupling
        if k == n:
            h[o + 4 : o + 6, o + 4 : o + 6] += np.eye(2) * 1e-12
            continue
        du_i, e_i = o + NX, o + NX + 2
        if k > 0:  # (du_k - du_{k-1})' Qdu (...): du_{k-1} is the state's copy
            h[o + 4 : o + 6, o + 4 : o + 6] = np.diag(qdu)
            h[o + 4 : o + 6, du_i : du_i + 2] = h[du_i : du_i + 2, o + 4 : o + 6] = -np.diag(qdu)
            q[o + 4 : o + 6] = -qdu * du_vec[k]
        h[du_i : du_i + 2, du_i : du_i + 2] = np.diag(qu + qdu)
        q[du_i : du_i + 2] = qu * u[k] + qdu * du_vec[k]
        h[e_i : e_i + m, e_i : e_i + m] = np.diag(slack_h)
        q[e_i : e_i + m] = slack_g
        lbx[du_i : du_i + 2], ubx[du_i : du_i + 2] = (
            qp.box[0][2 * k : 2 * k + 2],
            qp.box[1][2 * k : 2 * k + 2],
        )
        lbx[e_i : e_i + m] = 0.0
        # dynamics: x_{k+1} = [A dz + B du; du]
        r = k * rows_per
        a[r : r + 4, o : o + 4] = a_dyn[k]
        a[r : r + 4, du_i : du_i + 2] = b_dyn[k]
        a[r + 4 : r + 6, du_i : du_i + 2] = np.eye(2)
        a[r : r + NX, o + width : o + width + NX] = -np.eye(NX)
        lba[r : r + NX] = uba[r : r + NX] = 0.0


def _place_rows(
    spec: MPCSpec,
    lin: Linearization,
    qp: DenseQP,
    dynamics: tuple[np.ndarray, np.ndarray],
    layout: tuple[int, int],
    out: tuple[np.ndarray, np.ndarray, np.ndarray],
) -> None:
    """Put the kept rows of the condensed QP, each in its stage's slot of ``out``
    ``(a, lba, uba)``: a plane or hard row of state ``k + 1`` through the dynamics, a rate
    row on the input steps."""
    n, m = spec.horizon, spec.slots
    width, rows_per = layout
    a_dyn, b_dyn = dynamics
    a, lba, uba = out
    pinv = np.linalg.pinv(lin.sens.reshape(n, 4, 2 * n))  # (N, 2N, 4): c = pinv' J
    n_plane = lin.pair_keys.size * 4
    nu_dense = 2 * n
    for i, row in enumerate(qp.rows):
        j_row = qp.a[i, :nu_dense]
        if row < n_plane:
            key = lin.pair_keys[row // 4]
            slot, k = divmod(int(key), n)
            place = 4 * slot + row % 4
        else:
            hard = row - n_plane
            kind, k = (
                divmod(hard, n) if hard < 4 * n else (4 + (hard - 4 * n) % 2, (hard - 4 * n) // 2)
            )
            place = 4 * m + kind
        o, r = k * width, k * rows_per + NX + place
        du_i = o + NX
        if row >= n_plane and hard >= 4 * n:  # a rate row: du_k - du_{k-1}
            comp = (hard - 4 * n) % 2
            a[r, du_i + comp] = 1.0
            if k > 0:
                a[r, o + 4 + comp] = -1.0
        else:  # a row of state k + 1, through the dynamics
            c = pinv[k].T @ j_row  # (4,)
            a[r, o : o + 4] = c @ a_dyn[k]
            a[r, du_i : du_i + 2] = c @ b_dyn[k]
        if qp.slack_of[i] >= 0:
            a[r, du_i + 2 + slot] = qp.a[i, nu_dense + qp.slack_of[i]]
        lba[r], uba[r] = qp.bounds[0][i], qp.bounds[1][i]


class HpipmQP:
    """HPIPM on the stage-wise QPs of one MPC spec (:func:`stage_qp`), through CasADi's
    ``conic`` interface, built once: the sparsity is every stage's dense blocks."""

    def __init__(self, spec: MPCSpec, options: dict | None = None, inf: float = 1e4) -> None:
        n = spec.horizon
        nx, nu, ng = structure(spec)
        width = NX + nu[0]
        nv = n * width + NX
        rows_per = NX + ng[0]
        h_mask = np.zeros((nv, nv), bool)
        a_mask = np.zeros((n * rows_per, nv), bool)
        for k in range(n + 1):
            o = k * width
            size = width if k < n else NX
            h_mask[o : o + size, o : o + size] = True
            if k < n:
                r = k * rows_per
                a_mask[r : r + rows_per, o : o + width] = True
                a_mask[r : r + NX, o + width : o + width + NX] = np.eye(NX, dtype=bool)
        self._h_idx = np.nonzero(h_mask.T)  # column-major: CasADi's nonzero order
        self._a_idx = np.nonzero(a_mask.T)
        self._h_sp = ca.Sparsity.triplet(nv, nv, self._h_idx[1].tolist(), self._h_idx[0].tolist())
        self._a_sp = ca.Sparsity.triplet(
            n * rows_per, nv, self._a_idx[1].tolist(), self._a_idx[0].tolist()
        )
        opts = {
            "N": n,
            "nx": nx,
            "nu": nu,
            "ng": ng,
            "error_on_fail": False,
            "inf": inf,
            "hpipm": options or {"mode": "speed", "iter_max": 100},
        }
        self.inf = inf
        self.solver = ca.conic(
            f"hpipm_{n}_{spec.slots}", "hpipm", {"h": self._h_sp, "a": self._a_sp}, opts
        )

    def arguments(self, qp: StageQP) -> dict[str, ca.DM]:
        """The solver's arguments of ``qp`` (built outside the timed call)."""
        h = ca.DM(self._h_sp, qp.h.T[self._h_idx].tolist())
        a = ca.DM(self._a_sp, qp.a.T[self._a_idx].tolist())
        big = self.inf
        clip = lambda x: np.clip(x, -big, big)  # noqa: E731 - HPIPM reads inf as 1e8 too
        return {
            "h": h,
            "g": ca.DM(qp.q),
            "a": a,
            "lba": ca.DM(clip(qp.lba)),
            "uba": ca.DM(clip(qp.uba)),
            "lbx": ca.DM(clip(qp.lbx)),
            "ubx": ca.DM(clip(qp.ubx)),
        }

    def solve(self, args: dict[str, ca.DM]) -> tuple[np.ndarray, bool]:
        """The minimizer ``v`` and whether HPIPM solved the QP."""
        out = self.solver(**args)
        return np.asarray(out["x"]).ravel(), bool(self.solver.stats().get("success", False))
