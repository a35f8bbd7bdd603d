"""Summarize JSON-lines episode rows (cluster_horizons.py's output): per method, successes,
collisions (with run indices), failure reasons, backups a run, smallest gap.

usage: python summarize.py ROWS.jsonl [ROWS.jsonl ...]"""

import collections
import json
import sys

for path in sys.argv[1:]:
    with open(path) as f:
        rows = [json.loads(line) for line in f]
    by = collections.defaultdict(list)
    for r in rows:
        by[r["method"]].append(r)
    for method, rs in by.items():
        reasons = collections.Counter(
            f for r in rs for f in (r["failure_reasons"] or "").replace("+", ",").split(",") if f
        )
        coll = [r["run"] for r in rs if r["collision"]]
        print(
            f"{path} {method}: successes {sum(bool(r['success']) for r in rs)}/{len(rs)}, "
            f"collisions {len(coll)} (runs {coll}), "
            f"backups/run {sum(r['backup_activations'] for r in rs) / len(rs):.1f}, "
            f"min gap {min(r['min_gap'] for r in rs):.2f} m, failures {dict(reasons)}"
        )
