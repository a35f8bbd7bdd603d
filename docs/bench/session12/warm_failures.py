"""Why `solver.qp_warm_start` makes the fast path fail more often: an exact replay (no call
deadline) of `interaction_slow_lv`, SEM, seed 1069375215, cold and warm; for every failed
fast solve, whether any of its QPs was solvable cold (each QP solved again without a start).

    python docs/bench/session12/warm_failures.py
"""

from __future__ import annotations

import collections

from muacp.experiments.run import run_episode
from muacp.planning import qp, sqp
from muacp.scenario import load_scenario


def main() -> None:
    inner_qp, inner_solve = sqp.solve_dense, sqp.FastMPC.solve
    solvable: list[bool] = []

    def qp_spy(h, g, a, bounds, box, dual_start=None):
        solvable.append(qp.solve_dense(h, g, a, bounds, box)[1])  # cold, no start
        return inner_qp(h, g, a, bounds, box, dual_start)

    for warm in (False, True):
        failures: collections.Counter[str] = collections.Counter()
        any_cold = 0

        def solve(self, problem, guess, failures=failures):
            nonlocal any_cold
            solvable.clear()
            result = inner_solve(self, problem, guess)
            if not result.success:
                failures[result.status] += 1
                any_cold += any(solvable)
            return result

        sqp.solve_dense, sqp.FastMPC.solve = qp_spy, solve
        try:
            sc = load_scenario(
                "interaction_slow_lv", {"solver.deadline": None, "solver.qp_warm_start": warm}
            )
            _, metrics = run_episode(sc, "sem", 1069375215)
        finally:
            sqp.solve_dense, sqp.FastMPC.solve = inner_qp, inner_solve
        print(
            f"warm={warm!s:5}: fast-path failures {dict(failures)}, of them with a QP solvable "
            f"cold: {any_cold}; success {metrics.success}"
        )


if __name__ == "__main__":
    main()
