"""Two experiment summaries (``summary.csv`` of ``muacp experiment``) side by side: per
scenario and method, successes, collisions, failure counts, backups a run and the smallest
gap, before -> after, as a Markdown table, then the totals per method.

usage: python compare.py BEFORE.csv AFTER.csv"""

import collections
import csv
import sys

FAILS = ("collision", "departure", "line", "not_merged", "timeout", "order", "headway")


def rows(path):
    with open(path) as f:
        return {(r["scenario"], r["method"], r["point"]): r for r in csv.DictReader(f)}


def wins(r):
    return round(float(r["success_rate"]) * int(r["runs"]))


def fails(r):
    out = [f"{k} {r['failed_' + k]}" for k in FAILS if int(r.get("failed_" + k) or 0)]
    return ", ".join(out) or "-"


before, after = rows(sys.argv[1]), rows(sys.argv[2])
print(
    "| scenario | method | point | successes | collisions | failures (after) "
    "| backups/run | min gap [m] |"
)
print("|---|---|---|---|---|---|---|---|")
total = collections.defaultdict(lambda: [0, 0, 0, 0, 0])
for key, new in after.items():
    old = before.get(key)
    sc, method, point = key
    runs = int(new["runs"])
    if old is None:
        print(
            f"| {sc} | {method} | {point} | {wins(new)}/{runs} | {new['collisions']} "
            f"| {fails(new)} | {int(new['backup_activations']) / runs:.1f} "
            f"| {float(new['min_gap']):.2f} |"
        )
        continue
    t = total[method]
    t[0] += wins(old)
    t[1] += wins(new)
    t[2] += int(old["collisions"])
    t[3] += int(new["collisions"])
    t[4] += runs
    print(
        f"| {sc.removeprefix('interaction_')} | {method} | {point} "
        f"| {wins(old)} -> {wins(new)} / {runs} "
        f"| {old['collisions']} -> {new['collisions']} | {fails(new)} "
        f"| {int(old['backup_activations']) / runs:.1f} -> "
        f"{int(new['backup_activations']) / runs:.1f} "
        f"| {float(old['min_gap']):.2f} -> {float(new['min_gap']):.2f} |"
    )
for method, (w0, w1, c0, c1, n) in total.items():
    print(f"\n{method}: successes {w0} -> {w1} of {n}, collisions {c0} -> {c1}")
