"""The runs of a margins experiment that failed by a road departure, replayed with the
code on ``PYTHONPATH`` (the scenario's solver deadline kept, as in the experiment): the
failure reasons, departures and collisions of each.

    python docs/bench/session14/departures_patch.py RUN_DIR [RUN_DIR ...]

Run it once with this tree and once with ``backup_keeps_road.diff`` applied to a copy (by
``PYTHONPATH``), beside the same load, and compare.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from muacp.experiments.run import run_episode
from muacp.scenario import load_scenario


def departed(run_dir: Path) -> list[tuple[str, str, str, dict, int]]:
    """``(arm, scenario, method, overrides, seed)`` of every run that left the road, the
    overrides exactly as the experiment's journal (``runs.jsonl``) recorded them."""
    out = []
    for line in (run_dir / "runs.jsonl").read_text().splitlines():
        entry = json.loads(line)
        row = entry["row"]
        if "departure" in (row["failure_reasons"] or ""):
            name, pairs, method, _run, seed = entry["key"]
            out.append((row["arm"], name, method, dict(json.loads(pairs)), int(seed)))
    return out


def main() -> None:
    for run_dir in map(Path, sys.argv[1:]):
        for arm, name, method, ov, seed in departed(run_dir):
            sc = load_scenario(name, ov)
            _, m = run_episode(sc, method, seed)
            print(
                f"{run_dir.name} {arm:16s} {name:26s} {seed:10d}: success {m.success} "
                f"{'+'.join(m.failure_reasons) or '-'}, departures {m.road_departures}, "
                f"collision {m.collision}",
                flush=True,
            )


if __name__ == "__main__":
    main()
