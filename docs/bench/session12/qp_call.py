"""DAQP through CasADi's ``conic`` interface (the fast path until session 12) against DAQP's
own Python interface (``muacp.planning.qp.solve_dense``), on the QPs of the solver bench.

    python docs/bench/session12/qp_call.py [N] [repeats]

Captures every QP of ``muacp bench``'s default run at horizon N (default 30, 5 neighbours,
60 steps), solves each again with both, and prints the largest difference of the solutions
and the CPU time a call of each, alternated ``repeats`` times (default 3).
"""

from __future__ import annotations

import sys
import time

import casadi as ca
import numpy as np

from muacp.experiments import bench
from muacp.planning import qp, sqp


def capture(horizon: int) -> list[tuple]:
    """Every ``solve_dense`` call of one bench run: its arguments."""
    calls = []
    inner = qp.solve_dense

    def keep(h, g, a, bounds, box, dual_start=None):
        calls.append((h.copy(), g.copy(), a.copy(), bounds, box))
        return inner(h, g, a, bounds, box, dual_start)

    sqp.solve_dense = keep
    try:
        bench.solver_row("default", horizon, 5, 60)
    finally:
        sqp.solve_dense = inner
    return calls


def casadi_solver(nv: int, rows: int):
    """DAQP through ``ca.conic`` on CasADi's buffer interface, as ``qp.py`` had it."""
    fn = ca.conic(
        "q",
        "daqp",
        {"h": ca.Sparsity.dense(nv, nv), "a": ca.Sparsity.dense(rows, nv)},
        {"error_on_fail": False, "print_time": False},
    )
    buf = qp.Buffered(fn)
    index = {name: fn.index_in(name) for name in fn.name_in()}

    def solve(h, g, a, bounds, box):
        args = {"h": h.T, "g": g, "a": a.T, "lba": bounds[0], "uba": bounds[1]}
        args.update(lbx=box[0], ubx=box[1])
        for name, value in args.items():
            buf.args[index[name]][:] = np.ravel(value)
        return buf.run()[0].copy()

    return solve


def main() -> None:
    horizon = int(sys.argv[1]) if len(sys.argv) > 1 else 30
    repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 3
    calls = capture(horizon)
    solvers = {}
    for h, _g, a, _b, _x in calls:
        key = (h.shape[0], a.shape[0])
        if key not in solvers:
            solvers[key] = casadi_solver(*key)

    def via_casadi(call):
        return solvers[(call[0].shape[0], call[2].shape[0])](*call)

    def direct(call):
        return qp.solve_dense(*call)[0]

    diff = max(np.abs(via_casadi(c) - direct(c)).max() for c in calls)
    print(f"N = {horizon}: {len(calls)} QPs, largest solution difference {diff:.2e}")
    for _ in range(repeats):
        for label, fn in (("casadi conic", via_casadi), ("daqp direct", direct)):
            start = time.process_time()
            for call in calls:
                fn(call)
            per = (time.process_time() - start) / len(calls) * 1e3
            print(f"  {label:13s} {per:.4f} ms CPU a QP")


if __name__ == "__main__":
    main()
