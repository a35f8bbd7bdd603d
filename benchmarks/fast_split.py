"""Where one fast-path solve's time goes: the bench ego's MPC problems (`muacp bench`'s
solver scenario, N = 30, 5 neighbours, 60 steps) are kept, and the pieces of an SQP
iteration are timed on each (process CPU time, the median over the problems of the mean of
`REPEATS` calls), for the NumPy linearization and the compiled one
(:mod:`muacp.planning.iteration`):

    python benchmarks/fast_split.py [N] [M] [REPEATS]

Prints per piece the median time [us]: the rollout with its sensitivity, the planes, the
NumPy linearization (its rows, Jacobians and Hessian), the compiled linearization (the
compiled call alone, and with the NumPy around it), the QP's assembly (row choice, slacks)
and DAQP; then the whole solve of either path with the iterations it took.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from muacp.experiments.benchmarks import bench
from muacp.planning.qp import solve_dense
from muacp.planning.sqp import FastMPC, Fixed, dense_qp


def problems(horizon: int, neighbours: int) -> list[tuple]:
    """``(spec, problem, input guess)`` of every fast solve of the bench ego."""
    kept: list[tuple] = []
    solve = FastMPC.solve

    def keep(self, problem, u_guess, until=None):
        kept.append((self.spec, problem, np.array(u_guess, float)))
        return solve(self, problem, u_guess, until)

    FastMPC.solve = keep
    try:
        bench.solver_row("default", horizon, neighbours, 60)
    finally:
        FastMPC.solve = solve
    return kept


def mean_cpu(call, repeats: int) -> float:
    start = time.process_time()
    for _ in range(repeats):
        call()
    return (time.process_time() - start) / repeats * 1e6


def main(horizon: int = 30, neighbours: int = 5, repeats: int = 50) -> None:
    kept = problems(horizon, neighbours)
    spec = kept[0][0]
    compiled, plain = FastMPC(spec), FastMPC(spec, compiled=False)
    if compiled._iteration[True] is None:
        print("no C compiler (or MUACP_COMPILE=0): only the NumPy path")
    times: dict[str, list[float]] = {}
    iterations = {"NumPy": [], "compiled": []}
    for _spec, p, guess in kept:
        z0, margins = np.asarray(p.z0, float), np.asarray(p.margins, float)
        fixed = Fixed(
            np.asarray(p.u_prev, float),
            np.asarray(p.zref, float),
            np.asarray(p.active, bool),
            plain._bounds(p.y_bounds, p.v_cap),
        )
        u = np.clip(guess.reshape(-1), plain._lbu, plain._ubu)
        rollout = plain._rollout(u, z0)
        planes = plain._planes(rollout[0], p.nb_poses, p.nb_half, margins)
        lin = plain._linearize(u, rollout, fixed, planes)
        trust = plain.settings.sqp_trust
        box = (np.maximum(plain._lbu - u, -trust), np.minimum(plain._ubu - u, trust))
        qp = dense_qp(lin, *box)
        pieces = {
            "rollout and sensitivity": lambda u=u, z0=z0: plain._rollout(u, z0),
            "planes (compiled map)": lambda r=rollout, p=p, m=margins: plain._planes(
                r[0], p.nb_poses, p.nb_half, m
            ),
            "NumPy linearization": lambda u=u, r=rollout, f=fixed, pl=planes: plain._linearize(
                u, r, f, pl
            ),
            "QP assembly (dense_qp)": lambda lin=lin, b=box: dense_qp(lin, *b),
            "DAQP": lambda qp=qp: solve_dense(qp.h, qp.g, qp.a, qp.bounds, qp.box),
        }
        if compiled._iteration[True] is not None:
            compiled._set_iteration(p, z0, fixed, margins, None, (0.0, np.ones(2 * horizon)))
            fn = compiled._iteration[True]
            fn.args[0][:] = u
            pieces["compiled call"] = fn.run
            pieces["compiled linearization (with NumPy)"] = lambda fn=fn, u=u, f=fixed: (
                compiled._linearize_compiled(fn, u, f)
            )
        for name, call in pieces.items():
            times.setdefault(name, []).append(mean_cpu(call, repeats))
        for label, fast in (("NumPy", plain), ("compiled", compiled)):
            times.setdefault(f"solve, {label} path", []).append(
                mean_cpu(lambda fast=fast, p=p, g=guess: fast.solve(p, g), max(repeats // 5, 1))
            )
            iterations[label].append(fast.solve(p, guess).iterations)
    print(f"N={horizon} M={neighbours}, {len(kept)} problems, median CPU time [us]")
    for name, values in times.items():
        print(f"{name:40s} {np.median(values):8.1f}")
    for label, its in iterations.items():
        print(f"QPs a solve ({label} path): mean {np.mean(its):.2f}")


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:4]))
