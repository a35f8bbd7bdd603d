"""The lidar cluster of the interaction suite at N = 20 on the seeds of the suite
(``sweeps/interaction.yaml``: scenario group 5), to pair with the N = 30 run
(``sweeps/interaction_horizon30.yaml``, same seeds). Writes one JSON row per episode.
usage: python lidar_horizons.py HORIZON OUT.jsonl [WORKERS]"""

import json
import sys

from muacp.experiments.experiment import sweep_from_file, sweep_jobs
from muacp.experiments.jobs import Job, run_jobs

horizon, out = int(sys.argv[1]), sys.argv[2]
workers = int(sys.argv[3]) if len(sys.argv) > 3 else 1
jobs = [j for j in sweep_jobs(sweep_from_file("sweeps/interaction.yaml")) if "lidar" in j.scenario]
jobs = [
    Job(i, j.scenario, j.method, j.seed, j.run, (("planner.horizon", horizon),), (), j.sim)
    for i, j in enumerate(jobs)
]
rows = run_jobs(jobs, workers=workers, progress=True, desc=f"lidar N={horizon}")
with open(out, "w") as f:
    for row in rows:
        f.write(json.dumps(row, default=str) + "\n")
