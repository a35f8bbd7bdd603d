"""The SEM arm of a margins experiment run again with the code on ``PYTHONPATH``, paired
with the journal's rows on the same seeds.

Session 15 found that SEM's formation layer heard V2V (its FVs took the LV's broadcast slot
order and the senders' states; SPEC 6 says SEM has no V2V at all) and made SEM ignore every
message. This replays the SEM episodes of an experiment folder written before that fix,
with the overrides, seeds and solver deadline the journal recorded, two at a time (as the
experiment ran them), and prints, per folder: successes before / after, the runs that
succeed only before / only after, failure reasons after, collisions, and the mean
navigation time over the runs both complete. Rows go to ``OUT.jsonl`` if given.

usage: python docs/bench/session15/sem_rerun.py RUN_DIR [RUN_DIR ...] [--out OUT.jsonl]

(``docs/bench/session15/sem_rerun.jsonl.gz`` is this session's output, gzipped; the
experiment journals it read are ``docs/margins/sigma1_tau*/runs.jsonl.gz``: ``gunzip -c``
one into ``RUN_DIR/runs.jsonl`` to replay from it.)
"""

from __future__ import annotations

import argparse
import collections
import json
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from muacp.experiments.run import run_episode
from muacp.scenario import load_scenario


def sem_entries(run_dir: Path) -> list[dict]:
    """The journal entries of the SEM arm (``key``: scenario, overrides, method, run, seed)."""
    entries = [json.loads(line) for line in (run_dir / "runs.jsonl").read_text().splitlines()]
    return [e for e in entries if e["row"]["method"] == "sem"]


def replay(key: list) -> dict:
    """One episode again: its success, failure reasons, navigation time, collision."""
    name, pairs, method, _run, seed = key
    _, m = run_episode(load_scenario(name, dict(json.loads(pairs))), method, int(seed))
    return {
        "success": bool(m.success),
        "failure_reasons": "+".join(m.failure_reasons),
        "navigation_time": m.navigation_time,
        "collision": bool(m.collision),
        "backup_activations": int(m.backup_activations),
    }


def summary(run_dir: Path, before: list[dict], after: list[dict]) -> str:
    pairs = list(zip(before, after, strict=True))
    both = [(b, a) for b, a in pairs if b["success"] and a["success"]]
    only_before = sum(b["success"] and not a["success"] for b, a in pairs)
    only_after = sum(a["success"] and not b["success"] for b, a in pairs)
    reasons = collections.Counter(
        r for a in after for r in a["failure_reasons"].split("+") if r and not a["success"]
    )
    nav = [(b["navigation_time"], a["navigation_time"]) for b, a in both]
    mean = (
        f"{sum(x for x, _ in nav) / len(nav):.2f} s before, {sum(y for _, y in nav) / len(nav):.2f}"
        f" s after over the {len(nav)} both complete"
        if nav
        else "no run completes both times"
    )
    return (
        f"{run_dir}: SEM {sum(b['success'] for b in before)}/{len(before)} before, "
        f"{sum(a['success'] for a in after)}/{len(after)} after; succeed only before "
        f"{only_before}, only after {only_after}; collisions after "
        f"{sum(a['collision'] for a in after)}; failures after {dict(reasons.most_common())}; "
        f"navigation {mean}; backups {sum(b['backup_activations'] for b in before)} before, "
        f"{sum(a['backup_activations'] for a in after)} after"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dirs", nargs="+", type=Path)
    parser.add_argument("--out", type=Path)
    parser.add_argument("--limit", type=int, help="only the first LIMIT runs of each folder")
    args = parser.parse_args()
    lines = []
    with ProcessPoolExecutor(2) as pool:
        for run_dir in args.run_dirs:
            entries = sem_entries(run_dir)[: args.limit]
            after = list(pool.map(replay, [e["key"] for e in entries]))
            lines.append(summary(run_dir, [e["row"] for e in entries], after))
            print(lines[-1], flush=True)
            if args.out is not None:
                with open(args.out, "a") as f:
                    for e, row in zip(entries, after, strict=True):
                        f.write(json.dumps({"key": e["key"], "before": e["row"], "after": row}))
                        f.write("\n")


if __name__ == "__main__":
    main()
