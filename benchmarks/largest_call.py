"""The largest planning call on crowded starts, against ``solver.deadline`` (50 ms).

Run once per source tree, in one shell, so both meet the same load::

    for t in OLD NEW; do PYTHONPATH=$t/src python benchmarks/largest_call.py; done

Starts (MUACP, perfect information, the scenario's seed):

* ``interaction_four_lane``: the bundled start, its first 100 steps;
* ``crowd_24``: an LV and 23 FVs in three lanes at 15 m/s, 5.5 m apart in each lane
  (4.5 m bodies: 1 m bumper gaps), 20 steps;
* ``pileup_40`` / ``pileup_200``: 40 / 200 vehicles 1 m apart along the road in three lanes
  (3 m apart in a lane: every body overlaps its lane's next one), 2 steps; ``pileup_200``
  with ``--all`` only (on a tree without the call's bound it runs for minutes).

``--solve-overlaps`` turns the overlap check off (every call solves, as before it, so only
the deadline bounds the calls of a pile-up). Each prints one JSON row: the episode's wall
time, the planning calls' median, p99 and largest wall time [ms], and the backups (all,
``backup:deadline``, detail ``overlap``).
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np

from muacp.planning.factory import make_planners
from muacp.scenario import load_scenario, scenario_from_dict
from muacp.simulation.simulator import Simulator


def lined_up(name: str, vehicles: int, spacing: float, steps: int):
    """An LV and ``vehicles - 1`` FVs, lanes ``i % 3``, ``spacing`` apart along the road."""
    rows = [{"id": "v0", "role": "LV", "lane": 0, "x": spacing * vehicles, "v": 15.0}]
    rows += [
        {"id": f"v{i}", "role": "FV", "lane": i % 3, "x": spacing * (vehicles - i), "v": 15.0}
        for i in range(1, vehicles)
    ]
    return scenario_from_dict({"name": name, "steps": steps, "vehicles": rows})


def starts(everything: bool):
    yield "interaction_four_lane", load_scenario("interaction_four_lane", {"steps": 100})
    yield "crowd_24", lined_up("crowd_24", 24, 5.5 / 3, 20)  # 5.5 m apart in a lane
    yield "pileup_40", lined_up("pileup_40", 40, 1.0, 2)
    if everything:
        yield "pileup_200", lined_up("pileup_200", 200, 1.0, 2)


def main() -> None:
    if "--solve-overlaps" in sys.argv[1:]:
        from muacp.planning.safety import SafetyLayer

        SafetyLayer.overlaps = lambda self, z0, nbrs: False
    for name, sc in starts("--all" in sys.argv[1:]):
        start = time.perf_counter()
        ep = Simulator(sc).run(make_planners(sc), "muacp")
        wall = time.perf_counter() - start
        outs = [v.output for r in ep.records for v in r.vehicles]
        ms = np.array([o.compute_time_s * 1e3 for o in outs])
        row = {
            "start": name,
            "vehicles": len(sc.vehicles),
            "steps": len(ep.records),
            "wall_s": round(wall, 2),
            "call_median_ms": round(float(np.median(ms)), 2),
            "call_p99_ms": round(float(np.percentile(ms, 99)), 2),
            "call_max_ms": round(float(ms.max()), 2),
            "backups": int(sum(o.backup for o in outs)),
            "backup_deadline": int(sum(str(o.status) == "backup:deadline" for o in outs)),
            "overlap": int(sum(o.status.detail == "overlap" for o in outs)),
        }
        print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
