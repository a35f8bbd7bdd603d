"""The dense QP of the fast path (:mod:`muacp.planning.sqp`) and CasADi's buffer interface.

The Gauss-Newton QP of eq. (16) in the inputs is solved by DAQP, built once per size bucket;
every call goes through CasADi's buffer interface (:class:`Buffered`), so nothing on the step
path converts matrices.
"""

from __future__ import annotations

import functools

import casadi as ca
import numpy as np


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


@functools.lru_cache(maxsize=128)
def qp_solver(variables: int, rows: int) -> ca.Function:
    """A dense DAQP solver for ``variables`` unknowns and ``rows`` constraint rows."""
    return ca.conic(
        "fast_qp",
        "daqp",
        {"h": ca.Sparsity.dense(variables, variables), "a": ca.Sparsity.dense(rows, variables)},
        {"error_on_fail": False, "print_time": False},
    )


ROW_BUCKET = 32
"""QP solvers are built for row counts in multiples of this, the spare rows left free (zero
rows without bounds: they never bind, but DAQP still transforms them, so fewer spare rows are
faster; 32 instead of 64 cut the N = 30 bench solve's CPU by 8 % on a quiet machine and 16 %
under load, the same plans bit for bit, ``docs/bench/session9/row_bucket.py``; a solver costs
~0.4 ms to build, once per size and process)."""
SLACK_BUCKET = 8
"""... and for slack counts in multiples of this, the spare slacks fixed at 0."""
