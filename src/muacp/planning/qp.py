"""The dense QP of the fast path (:mod:`muacp.planning.sqp`) and CasADi's buffer interface.

The Gauss-Newton QP of eq. (16) in the inputs (and the slacks of the margins it relaxes) is
solved by DAQP (Arnström, Bemporad, Axehill, "A dual active-set solver for embedded quadratic
programming using recursive LDL' updates", IEEE TAC 2022) through its own Python interface
(:func:`solve_dense`): the rows of each QP as they are, no solver to build per size. Through
CasADi's ``conic`` interface the same QPs cost about four times as long a call (CasADi's
argument handling around the same solver; docs/results/benchmark.md).
The rollout and the plane functions are CasADi functions, called through its buffer
interface (:class:`Buffered`), so nothing on the step path converts matrices.
"""

from __future__ import annotations

import casadi as ca
import daqp
import numpy as np

OPTIMAL = (1, 2)
"""DAQP's exit flags of a solved QP (2: optimal with soft constraints, which are not used)."""
TIME_LIMIT = -7
"""DAQP's exit flag of a QP stopped by its time limit."""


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


def solve_dense(
    h: np.ndarray,
    g: np.ndarray,
    a: np.ndarray,
    bounds: tuple[np.ndarray, np.ndarray],
    box: tuple[np.ndarray, np.ndarray],
    dual_start: np.ndarray | None = None,
    limits: tuple[int, float] | None = None,
) -> tuple[np.ndarray, bool, np.ndarray]:
    """``min 1/2 x'Hx + g'x`` s.t. ``lo <= A x <= hi`` (``bounds``) and ``lbx <= x <= ubx``
    (``box``), by DAQP; ``H`` symmetric positive definite ``(n, n)``, ``A`` ``(m, n)``,
    infinite bounds allowed. The solution, whether DAQP solved it (infeasible, cycling or
    out of iterations: False, the solution then meaningless) and the multipliers ``(n + m,)``
    (the box's first, then the rows'; negative at a lower bound, positive at an upper one).

    :param dual_start: multipliers to start from (the same layout): DAQP starts from the
        active set they mark (a start it cannot use is retried cold); the answer is the
        QP's optimum either way, within DAQP's tolerances (where the objective is nearly
        flat, two answers can differ more than round-off at the same objective)
    :param limits: DAQP's own limits, ``(iter_limit, time_limit)``: active-set iterations
        and wall time [s] (0: none); a QP that reaches either is not solved (a start from
        ``dual_start`` stopped by the time limit is not retried: the time is spent); None:
        DAQP's defaults
    """
    (lo, hi), (lbx, ubx) = bounds, box
    upper, lower = np.concatenate([ubx, hi]), np.concatenate([lbx, lo])
    opts = {}
    if limits is not None:
        opts = {"iter_limit": int(limits[0]), "time_limit": float(limits[1])}
    if dual_start is not None:
        x, _fval, flag, info = daqp.solve(h, g, a, upper, lower, dual_start=dual_start, **opts)
        if flag in OPTIMAL or flag == TIME_LIMIT:
            return x, flag in OPTIMAL, info["lam"]
    x, _fval, flag, info = daqp.solve(h, g, a, upper, lower, **opts)
    return x, flag in OPTIMAL, info["lam"]
