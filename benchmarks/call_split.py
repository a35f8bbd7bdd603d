"""Where the planning call's time goes beside the solve: the bench ego's call (N = 30, 5
neighbours, 5 x 60 steps), each stage timed by a wrapper (a few us of overhead each):

    python benchmarks/call_split.py

Prints each stage's median wall time a call [us] (stages nest: `reference` holds
`lane_change_duration`), with the bench's own call and solve medians for scale.
"""

from __future__ import annotations

import collections
import time

import numpy as np

from muacp.experiments.benchmarks import bench
from muacp.planning import rcmpc, reference

TIMES: dict[str, list[float]] = collections.defaultdict(list)


def timed(owner, name: str, label: str) -> None:
    inner = getattr(owner, name)

    def wrapper(*args, **kwargs):
        start = time.perf_counter()
        try:
            return inner(*args, **kwargs)
        finally:
            TIMES[label].append(time.perf_counter() - start)

    setattr(owner, name, wrapper)


STAGES = [
    (rcmpc.MessageScreen, "screen", "message screen"),
    (rcmpc.MismatchEstimator, "update", "mismatch estimator"),
    (rcmpc, "observe", "world view, fusion, prediction"),
    (rcmpc.PlatoonRole, "update_order", "slot order"),
    (rcmpc.PlatoonRole, "lateral_goal", "lateral goal"),
    (rcmpc.PlatoonRole, "corridor", "corridor"),
    (rcmpc.RCMPCPlanner, "_reference", "reference"),
    (reference, "lane_change_duration", "  lane_change_duration"),
    (rcmpc, "with_headway", "headway margins"),
    (rcmpc.SlotAssigner, "fill", "slots"),
    (rcmpc.SolverChain, "solve", "solve (chain)"),
    (rcmpc.SafetyLayer, "check", "pre-collision check"),
]


def main() -> None:
    for owner, name, label in STAGES:
        timed(owner, name, label)
    bench.solver_row("default", 30, 5, 20)  # warm-up: builds the solvers
    TIMES.clear()
    rows = [bench.solver_row("default", 30, 5, 60) for _ in range(5)]
    for _owner, _name, label in STAGES:
        print(f"{label:32s} {np.median(TIMES[label]) * 1e6:8.1f} us")
    print(
        f"bench: planning call median {np.median([r['plan_median_ms'] for r in rows]):.2f} ms, "
        f"solve median {np.median([r['median_ms'] for r in rows]):.2f} ms (with the wrappers)"
    )


if __name__ == "__main__":
    main()
