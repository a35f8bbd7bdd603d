"""Where a ``platoon_50`` episode's CPU time goes: each stage of every planning call, and
the simulator's own parts, timed with the process's CPU clock by a wrapper (about a
microsecond each):

    python benchmarks/platoon_split.py [scenario] [steps]

Prints each stage's CPU time per vehicle-step [ms] and its share of the episode (stages
nest: ``solve (chain)`` is inside ``planning call``), and the real-time budget: ``dt``
divided by the number of vehicles, what one vehicle-step may cost for the episode to run
as fast as the simulated clock on one core.
"""

from __future__ import annotations

import collections
import sys
import time

from muacp.planning import neighbours, rcmpc, world
from muacp.planning.factory import make_planners
from muacp.planning.interface import Planner
from muacp.planning.threads import limit_blas_threads
from muacp.scenario import load_scenario
from muacp.simulation import simulator

TIMES: dict[str, float] = collections.defaultdict(float)


def timed(owner, name: str, label: str) -> None:
    inner = getattr(owner, name)

    def wrapper(*args, **kwargs):
        start = time.process_time()
        try:
            return inner(*args, **kwargs)
        finally:
            TIMES[label] += time.process_time() - start

    setattr(owner, name, wrapper)


STAGES = [
    (Planner, "plan", "planning call"),
    (rcmpc.MessageScreen, "screen", "  message screen"),
    (rcmpc, "observe", "  world view, fusion, prediction"),
    (neighbours, "world_view", "    world view (fusion)"),
    (world.PlanMemory, "recall", "    plan memory"),
    (rcmpc.PlatoonRole, "update_order", "  slot order"),
    (rcmpc.PlatoonRole, "lateral_goal", "  lateral goal"),
    (rcmpc.RCMPCPlanner, "_reference", "  reference"),
    (rcmpc, "with_headway", "  headway margins"),
    (rcmpc.SlotAssigner, "fill", "  slots"),
    (rcmpc.SolverChain, "solve", "  solve (chain)"),
    (rcmpc.SafetyLayer, "check", "  pre-collision check"),
    (simulator, "_broadcasts", "broadcasts"),
]


def main() -> None:
    name = sys.argv[1] if len(sys.argv) > 1 else "platoon_50"
    steps = int(sys.argv[2]) if len(sys.argv) > 2 else 100
    limit_blas_threads()
    for owner, attr, label in STAGES:
        timed(owner, attr, label)
    sc = load_scenario(name, {"steps": steps})
    planners = make_planners(sc)
    start = time.process_time()
    simulator.Simulator(sc).run(planners, "muacp")
    total = time.process_time() - start
    per = len(sc.vehicles) * steps
    print(f"{name}: {len(sc.vehicles)} vehicles, {steps} steps, dt {sc.dt} s")
    print(f"{'episode (simulator run)':36s} {total / per * 1e3:7.3f} ms  100.0 %")
    for _owner, _attr, label in STAGES:
        share = TIMES[label] / total * 100
        print(f"{label:36s} {TIMES[label] / per * 1e3:7.3f} ms  {share:5.1f} %")
    print(f"real-time budget: {sc.dt / len(sc.vehicles) * 1e3:.3f} ms a vehicle-step")


if __name__ == "__main__":
    main()
