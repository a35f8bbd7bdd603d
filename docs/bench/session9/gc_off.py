"""The interaction timing sweep (sweeps/interaction_timing.yaml) in one process with
Python's garbage collector off ("off") or as the code leaves it ("on").
usage: python gc_off.py off|on"""

import gc
import sys

import numpy as np

from muacp.experiments.experiment import sweep_from_file, sweep_jobs
from muacp.experiments.jobs import run_jobs
from muacp.planning.threads import limit_blas_threads

limit_blas_threads()

if sys.argv[1] == "off":
    gc.disable()
jobs = sweep_jobs(sweep_from_file("sweeps/interaction_timing.yaml"))
rows = run_jobs(jobs, workers=1)
mx = np.array([r["solve_ms_max"] for r in rows])
p99 = np.array([r["solve_ms_p99"] for r in rows])
print(
    sys.argv[1],
    "max>50:",
    int((mx > 50).sum()),
    "of",
    len(rows),
    "max",
    round(float(mx.max()), 1),
    "p99 median",
    round(float(np.median(p99)), 2),
    "p99<=5:",
    int((p99 <= 5).sum()),
)
