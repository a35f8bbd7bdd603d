"""Runs of one Table I sweep (same seeds) paired: per scenario and method, successes,
collisions, failures, backups, and the seeds on which only one of them fails.

usage: python table1_pairs.py LABEL_A DIR_A LABEL_B DIR_B [LABEL_C DIR_C ...]
(DIR holds runs.jsonl or runs.jsonl.gz; the first and last are paired seed by seed)"""

import collections
import gzip
import json
import pathlib
import sys

args = sys.argv[1:]
runs = {}
for label, folder in zip(args[::2], args[1::2], strict=True):
    path = pathlib.Path(folder) / "runs.jsonl"
    opener = (gzip.open, path.with_suffix(".jsonl.gz")) if not path.exists() else (open, path)
    with opener[0](opener[1], "rt") as f:
        rows = [json.loads(line)["row"] for line in f]
    runs[label] = {(r["scenario"], r["method"], r["run"]): r for r in rows}
labels = list(runs)
cells = sorted({(k[0], k[1]) for k in runs[labels[0]]})
for scenario, method in cells:
    parts = []
    for label in labels:
        rs = [r for k, r in runs[label].items() if k[:2] == (scenario, method)]
        reasons = collections.Counter(r["failure_reasons"] for r in rs if r["failure_reasons"])
        parts.append(
            f"{label}: {sum(bool(r['success']) for r in rs)}/{len(rs)} "
            f"coll {sum(bool(r['collision']) for r in rs)} "
            f"backups {sum(r['backup_activations'] for r in rs)} {dict(reasons) or ''}"
        )
    print(f"{scenario} {method}: " + " | ".join(parts))
    a, b = runs[labels[0]], runs[labels[-1]]
    keys = [k for k in a if k[:2] == (scenario, method)]
    only_a = [k[2] for k in keys if not a[k]["success"] and b[k]["success"]]
    only_b = [k[2] for k in keys if a[k]["success"] and not b[k]["success"]]
    if only_a or only_b:
        print(f"  fails only under {labels[0]}: {only_a}; only under {labels[-1]}: {only_b}")
