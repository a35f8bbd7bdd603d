"""A road departure of the margins experiment taken apart (sigma 0.1, tau 0, TCM at
0.5 m, ``interaction_four_lane``, seed 533241; ``runs.csv`` of
``muacp experiment margins --sigma 0.1 --tau 0``): for the vehicle that leaves the road,
each step's safety outcome, solver, solve wall time, and the lowest corner over the
executed plan's horizon (the road's lower edge is y = 0, the metric tolerates 0.05 m).

    python docs/bench/session14/departure_replay.py [deadline]

``deadline`` in seconds (default the scenario's, 0.05) or ``none``.
"""

from __future__ import annotations

import sys

import numpy as np

from muacp.experiments.run import run_episode
from muacp.models.footprint import corners_of
from muacp.scenario import load_scenario

SETTING = {
    "communication.sigma": 0.1,
    "perception.confidence_model": "coupled",
    "perception.correlation_time": 0.0,
    "perception.model": "noise",
    "planner.d_min": 0.5,
}


def main() -> None:
    extra = {}
    if len(sys.argv) > 1:
        extra["solver.deadline"] = None if sys.argv[1] == "none" else float(sys.argv[1])
    sc = load_scenario("interaction_four_lane", {**SETTING, **extra})
    episode, metrics = run_episode(sc, "tcm", 533241)
    print(
        f"success {metrics.success} {metrics.failure_reasons}, departures {metrics.road_departures}"
    )
    ids = [v.id for v in sc.vehicles]
    k = ids.index("fv3")
    geometry = sc.vehicles[k].geometry
    for t in range(16, 32):
        out = episode.records[t].vehicles[k].output
        plan = np.asarray(out.trajectory)
        low = corners_of(plan, geometry.length, geometry.width)[..., 1].min(axis=1)
        print(
            f"step {t:2d} {out.status.outcome.name:16s} {out.status.solver:9s} "
            f"{out.status.detail:20s} {out.solve_time_s * 1e3:5.1f} ms y {plan[0, 1]:.2f} "
            f"phi {plan[0, 2]:+.3f}: plan's lowest "
            f"corner {low.min():+.3f} m at its step {int(low.argmin())}"
        )


if __name__ == "__main__":
    main()
