"""One scenario of the interaction suite on the suite's seeds (``sweeps/interaction.yaml``)
at a given horizon, for the chosen methods. Writes one JSON row per episode.

usage: python cluster_horizons.py SCENARIO HORIZON METHODS OUT.jsonl [WORKERS]
e.g.   python cluster_horizons.py lidar 30 sem lidar_sem_n30.jsonl 2"""

import json
import sys

from muacp.experiments.experiment import sweep_from_file, sweep_jobs
from muacp.experiments.jobs import Job, run_jobs

scenario, horizon = sys.argv[1], int(sys.argv[2])
methods, out = sys.argv[3].split(","), sys.argv[4]
workers = int(sys.argv[5]) if len(sys.argv) > 5 else 1
jobs = [
    j
    for j in sweep_jobs(sweep_from_file("sweeps/interaction.yaml"))
    if j.scenario == f"interaction_{scenario}" and j.method in methods
]
jobs = [
    Job(i, j.scenario, j.method, j.seed, j.run, (("planner.horizon", horizon),), (), j.sim)
    for i, j in enumerate(jobs)
]
rows = run_jobs(jobs, workers=workers, progress=True, desc=f"{scenario} N={horizon}")
with open(out, "w") as f:
    for row in rows:
        f.write(json.dumps(row, default=str) + "\n")
