"""Solve CPU time of the bench episode (N, 5 neighbours, 60 steps) for QP row buckets,
alternated five times after a warm-up; the states' hash shows the plans are the same.
usage: python row_bucket.py N BUCKETS, e.g. python row_bucket.py 30 64,32,16"""

import hashlib
import sys

import numpy as np

from muacp.experiments.bench import CONFIGS, bench_episode, bench_scenario
from muacp.planning import qp, sqp
from muacp.planning.threads import limit_blas_threads

limit_blas_threads()

n = int(sys.argv[1])
buckets = [int(b) for b in sys.argv[2].split(",")]
res = {}
for b in buckets:  # warm: build every solver size once
    sqp.ROW_BUCKET = b
    bench_episode(bench_scenario(n, 5, 60, CONFIGS["default"]))
for _rep in range(5):
    for b in buckets:
        sqp.ROW_BUCKET = b
        ep, ego = bench_episode(bench_scenario(n, 5, 60, CONFIGS["default"]))
        res.setdefault(b, []).append(np.median(ego.solve_cpu_s) * 1e3)
        res.setdefault((b, "h"), set()).add(hashlib.sha1(ep.states().tobytes()).hexdigest()[:10])
for b in buckets:
    print(
        b,
        "solve CPU medians",
        [round(x, 2) for x in res[b]],
        "median",
        f"{np.median(res[b]):.3f}",
        res[(b, "h")],
    )
print(qp.qp_solver.cache_info())
