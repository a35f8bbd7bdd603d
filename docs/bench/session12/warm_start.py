"""Planning-call times with and without ``solver.qp_warm_start``, on replays without the
call deadline (so both are exact replays), alternated in one process:

    python docs/bench/session12/warm_start.py SCENARIO:SEED [SCENARIO:SEED ...]

Prints, per episode and mode, the planning-call p99 / max and the solve max [ms] over all
vehicles' calls, the slowest call's SQP status, and the episode's success and smallest gap.
"""

from __future__ import annotations

import sys

import numpy as np

from muacp.experiments.run import run_episode
from muacp.scenario import load_scenario


def replay(name: str, seed: int, warm: bool) -> str:
    sc = load_scenario(name, {"solver.deadline": None, "solver.qp_warm_start": warm})
    ep, metrics = run_episode(sc, "muacp", seed)
    calls = [
        (v.output.compute_time_s * 1e3, v.output.solve_time_s * 1e3, v.output.status.detail)
        for rec in ep.records
        for v in rec.vehicles
        if v.output is not None
    ]
    plan = np.array([c[0] for c in calls])
    slowest = max(calls)
    return (
        f"{name} seed {seed} warm={warm!s:5}: plan p99 {np.percentile(plan, 99):6.2f} ms, "
        f"max {plan.max():6.2f} ms (solve {slowest[1]:.2f} ms, {slowest[2]}), median "
        f"{np.median(plan):.2f} ms; success {metrics.success}, min gap {metrics.min_gap:.2f} m"
    )


def main() -> None:
    for spec in sys.argv[1:]:
        name, seed = spec.split(":")
        for warm in (False, True):
            print(replay(name, int(seed), warm), flush=True)


if __name__ == "__main__":
    main()
