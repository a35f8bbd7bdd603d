"""What holding the garbage collector to the gaps between steps costs: lane_change_3 episodes with
garbage_between_steps and with a no-op in its place, alternated, process CPU time [s].
usage: python gc_cost.py"""

import contextlib
import gc
import time

from muacp.experiments.run import run_episode
from muacp.planning.threads import limit_blas_threads
from muacp.scenario import load_scenario
from muacp.simulation import simulator

limit_blas_threads()

real = simulator.garbage_between_steps


@contextlib.contextmanager
def noop():
    yield lambda: None


sc = load_scenario("lane_change_3")
run_episode(sc, "muacp", seed=0)
for _rep in range(3):
    for name, cm in (("held", real), ("default", noop)):
        simulator.garbage_between_steps = cm
        t = time.process_time()
        run_episode(sc, "muacp", seed=0)
        print(name, round(time.process_time() - t, 3))
t = time.process_time()
gc.collect()
print("one full collect", round(time.process_time() - t, 4), "objects", len(gc.get_objects()))
t = time.process_time()
[gc.collect(0) for _ in range(100)]
print("gen0 collect x100", round(time.process_time() - t, 4))
