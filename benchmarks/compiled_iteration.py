"""The compiled SQP iteration against the NumPy linearization, in one process: the bench
ego (`muacp bench`'s solver scenario, N = 30, 5 neighbours, 60 steps by default), the
default configuration run alternately with the fast path linearizing through the compiled
iteration (:mod:`muacp.planning.iteration`) and through NumPy (the path without a C
compiler), `REPEATS` times each:

    python benchmarks/compiled_iteration.py [N] [M] [REPEATS]
    python benchmarks/compiled_iteration.py episodes SCENARIO [REPEATS]

Prints, per variant, the medians over the repeats of the bench's solve median and p99 and
planning-call median (wall and process CPU time) [ms], the closed-loop cost, and the
ratios NumPy / compiled. With ``episodes``: whole episodes of a bundled scenario
(``muacp bench --episodes``), their process CPU time against simulated time, per variant.
"""

from __future__ import annotations

import sys

import numpy as np

from muacp.experiments.benchmarks import bench
from muacp.planning import sqp

FIGURES = ("median_ms", "p99_ms", "plan_median_ms", "cpu_median_ms", "plan_cpu_median_ms")


INIT = sqp.FastMPC.__init__


def variant(compiled: bool):
    """``FastMPC.__init__`` linearizing compiled or with NumPy."""

    def patched(self, spec, settings=None, clock=sqp.time.perf_counter, compiled_=True):
        INIT(self, spec, settings, clock, compiled=compiled)

    return patched


def episodes(name: str, repeats: int = 2) -> None:
    """Whole episodes of ``name``, alternating the variants (the first run builds)."""
    bench.episode_bench((name,))  # builds (and compiles) once
    rows: dict[str, list[dict]] = {"numpy": [], "compiled": []}
    for _ in range(repeats):
        for label in rows:
            sqp.FastMPC.__init__ = variant(label == "compiled")
            rows[label].append(bench.episode_bench((name,))[0])
    sqp.FastMPC.__init__ = INIT
    print(f"{name}, {repeats} alternate runs each: process CPU time / simulated time")
    cpu = {
        lab: float(np.median([r["cpu_real_time_factor"] for r in rs])) for lab, rs in rows.items()
    }
    for lab, rs in rows.items():
        print(
            f"{lab:<9} CPU {cpu[lab]:.2f}x real time (runs: "
            + ", ".join(f"{r['cpu_real_time_factor']:.2f}" for r in rs)
            + f"); wall {np.median([r['real_time_factor'] for r in rs]):.2f}x"
        )
    print(f"numpy/compiled {cpu['numpy'] / cpu['compiled']:.2f}x")


def main(horizon: int = 30, neighbours: int = 5, repeats: int = 5) -> None:
    init = INIT

    rows: dict[str, list[dict]] = {"numpy": [], "compiled": []}
    bench.solver_row("default", horizon, neighbours, 10)  # builds (and compiles) once
    for _ in range(repeats):
        for label in rows:
            sqp.FastMPC.__init__ = variant(label == "compiled")
            rows[label].append(bench.solver_row("default", horizon, neighbours, 60))
    sqp.FastMPC.__init__ = init
    med = {
        lab: {f: float(np.median([r[f] for r in rs])) for f in FIGURES} for lab, rs in rows.items()
    }
    print(f"N={horizon} M={neighbours}, {repeats} alternate runs of 60 steps each")
    print("variant   " + "  ".join(f"{f:>18}" for f in FIGURES) + "  cost")
    for lab, m in med.items():
        cost = rows[lab][0]["cost"]
        print(f"{lab:<9} " + "  ".join(f"{m[f]:18.3f}" for f in FIGURES) + f"  {cost:.4f}")
    print(
        "numpy/compiled "
        + "  ".join(f"{med['numpy'][f] / med['compiled'][f]:.2f}x" for f in FIGURES)
    )


if __name__ == "__main__":
    if sys.argv[1:2] == ["episodes"]:
        episodes(sys.argv[2], *(int(a) for a in sys.argv[3:4]))
    else:
        main(*(int(a) for a in sys.argv[1:4]))
