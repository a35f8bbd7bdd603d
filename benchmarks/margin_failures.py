"""Failure reasons of a margins experiment, per arm and per scenario, from its journal.

Reads ``runs.jsonl`` of each experiment folder given (``muacp experiment margins ... --out
DIR``) and prints, per arm: successes, collisions, the failure reasons counted (a run can
fail for several, so the counts can sum to more than the failures), and the failed runs per
scenario. This is what the failure lines under each table of docs/results/margins.md quote.

usage: python benchmarks/margin_failures.py RUN_DIR [RUN_DIR ...]
"""

import collections
import json
import sys
from pathlib import Path


def rows(folder: Path) -> list[dict]:
    """The episode rows of an experiment folder's journal (the last entry per index wins)."""
    by_index = {}
    with open(folder / "runs.jsonl") as f:
        for line in f:
            entry = json.loads(line)
            if "row" in entry:
                by_index[entry["index"]] = entry["row"]
    return [by_index[i] for i in sorted(by_index)]


def reasons(row: dict) -> list[str]:
    """The failure reasons of one row (``"a+b"`` or ``"a,b"`` in the journal)."""
    return [r for r in (row["failure_reasons"] or "").replace("+", ",").split(",") if r]


def report(folder: Path) -> None:
    by_arm = collections.defaultdict(list)
    for row in rows(folder):
        by_arm[row["arm"]].append(row)
    print(f"# {folder}")
    for arm, arm_rows in by_arm.items():
        failed = [r for r in arm_rows if not r["success"]]
        counted = collections.Counter(reason for r in failed for reason in reasons(r))
        scenarios = collections.Counter(r["scenario"].removeprefix("interaction_") for r in failed)
        print(
            f"{arm}: {len(arm_rows) - len(failed)}/{len(arm_rows)} succeed, "
            f"{sum(bool(r['collision']) for r in arm_rows)} collide; "
            f"reasons {dict(counted.most_common())}; "
            f"failed by scenario {dict(scenarios.most_common())}"
        )


if __name__ == "__main__":
    for path in sys.argv[1:]:
        report(Path(path))
