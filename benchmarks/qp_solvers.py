"""HPIPM against DAQP on the fast path's QPs, N = 10..60: the bench ego (`muacp bench`'s
solver scenario, 5 neighbours, 60 steps) runs the default configuration at each horizon,
without a deadline, every QP its SQP solves is kept, and each is solved again, cold, by

- DAQP on the condensed dense QP, as the fast path solves it
  (:func:`muacp.planning.sqp.dense_qp`, :func:`muacp.planning.qp.solve_dense`);
- HPIPM on the same QP stated stage by stage (:mod:`muacp.planning.hpipm`), through
  CasADi's ``conic`` interface,

timing the solver call alone (process CPU time, the median over the QPs of the best of
`REPEATS` calls; the arguments are built before). It checks that both find the same input
step (largest difference over the QPs) and prints one row per horizon:

    python benchmarks/qp_solvers.py [REPEATS] [N ...]

The fast path's own linearizations are not compiled here (``MUACP_COMPILE=0`` unless set):
the QPs are the same either way, and the horizons are then not built twice.
"""

from __future__ import annotations

import os
import sys
import time

os.environ.setdefault("MUACP_COMPILE", "0")

import numpy as np  # noqa: E402

from muacp.config import SolverSettings  # noqa: E402
from muacp.experiments import bench  # noqa: E402
from muacp.planning import sqp  # noqa: E402
from muacp.planning.hpipm import HpipmQP, stage_qp  # noqa: E402
from muacp.planning.qp import solve_dense  # noqa: E402

HORIZONS = (10, 20, 30, 45, 60)


def captured_qps(horizon: int, neighbours: int = 5, steps: int = 60) -> list[tuple]:
    """``(spec, linearization, lbx, ubx, fixed)`` of every QP of the bench ego's solves."""
    caps: list[tuple] = []
    solve_qp, assemble = sqp.FastMPC._solve_qp, sqp.FastMPC._assemble

    def keep_fixed(self, objective, planes, hard_rows, fixed):
        self._fixed_now = fixed
        return assemble(self, objective, planes, hard_rows, fixed)

    def keep_qp(self, lin, lbx, ubx, start=None, until=None):
        caps.append((self.spec, lin, lbx.copy(), ubx.copy(), self._fixed_now))
        return solve_qp(self, lin, lbx, ubx, start, until)

    settings = bench._solver_settings
    sqp.FastMPC._solve_qp, sqp.FastMPC._assemble = keep_qp, keep_fixed
    # no deadline: every step's QPs are the fast path's (a missed deadline puts the
    # fallback on hold, and its steps have none)
    bench._solver_settings = lambda name: SolverSettings(name=name, deadline=None)
    try:
        bench.solver_row("default", horizon, neighbours, steps)
    finally:
        sqp.FastMPC._solve_qp, sqp.FastMPC._assemble = solve_qp, assemble
        bench._solver_settings = settings
    return caps


def best_cpu(call, repeats: int) -> float:
    """The least process CPU time of ``repeats`` calls [s]."""
    best = np.inf
    for _ in range(repeats):
        start = time.process_time()
        call()
        best = min(best, time.process_time() - start)
    return best


def row(horizon: int, repeats: int) -> dict:
    caps = captured_qps(horizon)
    spec = caps[0][0]
    hpipm = HpipmQP(spec)
    daqp_s, hpipm_s, iters, diff, failed = [], [], [], 0.0, 0
    for _spec, lin, lbx, ubx, fixed in caps:
        qp = sqp.dense_qp(lin, lbx, ubx)
        args = hpipm.arguments(stage_qp(spec, lin, fixed, qp))
        x, ok, _lam = solve_dense(qp.h, qp.g, qp.a, qp.bounds, qp.box)
        v, ok_h = hpipm.solve(args)
        if not (ok and ok_h):
            failed += 1
            continue
        inputs = stage_qp(spec, lin, fixed, qp).inputs
        diff = max(diff, float(np.abs(v[inputs] - x[: 2 * horizon]).max()))
        iters.append(hpipm.solver.stats()["iter_count"])
        daqp_s.append(
            best_cpu(lambda qp=qp: solve_dense(qp.h, qp.g, qp.a, qp.bounds, qp.box), repeats)
        )
        hpipm_s.append(best_cpu(lambda args=args: hpipm.solver(**args), repeats))
    daqp_us, hpipm_us = np.median(daqp_s) * 1e6, np.median(hpipm_s) * 1e6
    return {
        "N": horizon,
        "qps": len(caps),
        "failed": failed,
        "daqp_us": daqp_us,
        "hpipm_us": hpipm_us,
        "hpipm_over_daqp": hpipm_us / daqp_us,
        "hpipm_iterations": float(np.median(iters)),
        "max_step_diff": diff,
    }


def main(repeats: int = 5, horizons: tuple[int, ...] = HORIZONS) -> None:
    print(
        "| N | QPs | DAQP [us] | HPIPM [us] | HPIPM / DAQP | HPIPM iterations "
        "| largest step difference |"
    )
    print("|---|---|---|---|---|---|---|")
    rows = []
    for n in horizons:
        r = row(n, repeats)
        rows.append(r)
        print(
            f"| {r['N']} | {r['qps']} ({r['failed']} unsolved) | {r['daqp_us']:.1f} | "
            f"{r['hpipm_us']:.1f} | {r['hpipm_over_daqp']:.2f} | {r['hpipm_iterations']:.0f} | "
            f"{r['max_step_diff']:.1e} |",
            flush=True,
        )
    ns = np.array([r["N"] for r in rows], float)
    if ns.size > 1:
        for key in ("daqp_us", "hpipm_us"):
            slope = np.polyfit(np.log(ns), np.log([r[key] for r in rows]), 1)[0]
            print(f"{key[:-3]}: time ~ N^{slope:.2f}")


if __name__ == "__main__":
    reps = int(sys.argv[1]) if len(sys.argv) > 1 else 5
    main(reps, tuple(int(a) for a in sys.argv[2:]) or HORIZONS)
