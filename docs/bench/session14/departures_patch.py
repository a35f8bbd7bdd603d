"""The runs of a margins experiment that failed by a road departure, replayed with the
code on ``PYTHONPATH`` (the scenario's solver deadline kept, as in the experiment): the
failure reasons, departures and collisions of each.

    python docs/bench/session14/departures_patch.py RUN_DIR [RUN_DIR ...]

Run it once with this tree and once with ``backup_keeps_road.diff`` applied to a copy (by
``PYTHONPATH``), beside the same load, and compare.
"""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

from muacp.experiments.run import run_episode
from muacp.scenario import load_scenario


def departed(run_dir: Path) -> list[tuple[str, str, str, dict, int]]:
    """``(arm, scenario, method, overrides, seed)`` of every run that left the road."""
    experiment = json.loads((run_dir / "experiment.json").read_text())
    overrides = {}
    for name, text, *_ in experiment["scenarios"]:
        overrides.setdefault(name, []).append(json.loads(text))
    out = []
    with open(run_dir / "runs.csv") as f:
        for row in csv.DictReader(f):
            if "departure" not in row["failure_reasons"]:
                continue
            key = "planner.d_max" if row["family"] == "muacp" else "planner.d_min"
            if row["family"] == "cov":
                key = "tracking.margin_k"
            if row["family"] == "sem":
                key = None
            for ov in overrides[row["scenario"]]:
                if key is None and not any(
                    k in ov for k in ("planner.d_max", "planner.d_min", "tracking.margin_k")
                ):
                    break
                if key is not None and ov.get(key) == float(row["margin"]):
                    break
            out.append((row["arm"], row["scenario"], row["method"], ov, int(row["seed"])))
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
