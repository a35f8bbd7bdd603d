"""Where platoon_50's planning time goes: process CPU time of the planner's parts over STEPS
steps (wrappers around each part; the parts nest: _step holds the others).
usage: python platoon50_split.py STEPS"""

import collections
import sys
import time

from muacp.planning import chain, neighbours, rcmpc, safety, world
from muacp.planning.factory import make_planners
from muacp.scenario import load_scenario
from muacp.simulation.simulator import Simulator

acc = collections.defaultdict(float)


def timer(mod, name, label=None):
    f = getattr(mod, name)

    def g(*a, **k):
        t = time.process_time()
        try:
            return f(*a, **k)
        finally:
            acc[label or name] += time.process_time() - t

    setattr(mod, name, g)


timer(world, "max_score_fusion")
timer(world.MessageScreen, "screen")
timer(rcmpc, "observe")
timer(chain.SolverChain, "solve", "chain.solve")
timer(rcmpc.RCMPCPlanner, "_step")
timer(safety.SafetyLayer, "check")
timer(world.PlanMemory, "recall")
timer(rcmpc.PlatoonRole, "update_order")
timer(neighbours.SlotAssigner, "fill")
sc = load_scenario("platoon_50", {"steps": int(sys.argv[1])})
planners = make_planners(sc)
t = time.process_time()
ep = Simulator(sc).run(planners, "muacp")
cpu = time.process_time() - t
print(f"cpu {cpu:.2f}", {k: round(v, 2) for k, v in sorted(acc.items(), key=lambda x: -x[1])})
