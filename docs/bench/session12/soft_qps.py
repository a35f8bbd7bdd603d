"""The slow planning calls of `interaction_interleave` (MUACP, seed 3581274545, the first
15 steps, no call deadline): the fast-path solves above 20 ms, their QPs' sizes, and how
many DAQP iterations each QP takes cold, started from its own optimal multipliers (the best
a warm start can do), and started from the zero step (each slack at its least feasible
value).

    python docs/bench/session12/soft_qps.py
"""

from __future__ import annotations

import time

import daqp
import numpy as np

from muacp.experiments.run import run_episode
from muacp.planning import sqp
from muacp.scenario import load_scenario


def capture() -> list[tuple[float, list[tuple]]]:
    """Per fast solve above 20 ms: its wall time and the arguments of each of its QPs."""
    slow, current = [], []
    inner_qp, inner_solve = sqp.solve_dense, sqp.FastMPC.solve

    def keep(h, g, a, bounds, box, dual_start=None):
        current.append((h.copy(), g.copy(), a.copy(), bounds, box))
        return inner_qp(h, g, a, bounds, box, dual_start)

    def solve(self, problem, guess):
        current.clear()
        start = time.perf_counter()
        result = inner_solve(self, problem, guess)
        took = time.perf_counter() - start
        if took > 0.02:
            slow.append((took, list(current)))
        return result

    sqp.solve_dense, sqp.FastMPC.solve = keep, solve
    try:
        sc = load_scenario("interaction_interleave", {"solver.deadline": None, "steps": 15})
        run_episode(sc, "muacp", 3581274545)
    finally:
        sqp.solve_dense, sqp.FastMPC.solve = inner_qp, inner_solve
    return slow


def iterations(qp: tuple, **start) -> tuple[int, float, np.ndarray, np.ndarray]:
    h, g, a, (lo, hi), (lbx, ubx) = qp
    upper, lower = np.concatenate([ubx, hi]), np.concatenate([lbx, lo])
    begin = time.process_time()
    x, _f, _flag, info = daqp.solve(h, g, a, upper, lower, **start)
    return info["iterations"], time.process_time() - begin, x, info["lam"]


def zero_step(qp: tuple) -> np.ndarray:
    """The zero step with each slack at the least value its rows allow."""
    h, _g, a, (lo, _hi), (_lbx, ubx) = qp
    x0 = np.zeros(h.shape[0])
    for j in np.flatnonzero(~np.isfinite(ubx)):  # the slacks have no upper bound
        rows = np.flatnonzero(a[:, j] != 0)
        x0[j] = max(0.0, float(np.max(lo[rows]))) if rows.size else 0.0
    return x0


def main() -> None:
    slow = capture()
    print(f"{len(slow)} fast solves above 20 ms")
    totals = np.zeros((3, 2))
    for took, qps in slow:
        sizes = ", ".join(f"{q[0].shape[0]}x{q[2].shape[0]}" for q in qps)
        print(f"  solve {took * 1e3:.1f} ms: QPs (variables x rows) {sizes}")
        for qp in qps:
            it, cpu, x, lam = iterations(qp)
            it_opt, cpu_opt, _, _ = iterations(qp, dual_start=lam)
            it_zero, cpu_zero, _, _ = iterations(qp, primal_start=zero_step(qp))
            totals += [[it, cpu], [it_opt, cpu_opt], [it_zero, cpu_zero]]
    for label, (it, cpu) in zip(
        ("cold", "from its optimal multipliers", "from the zero step"), totals, strict=True
    ):
        print(f"{label:30s} {int(it):6d} DAQP iterations, {cpu * 1e3:7.1f} ms CPU in all")


if __name__ == "__main__":
    main()
