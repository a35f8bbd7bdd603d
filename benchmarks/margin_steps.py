"""At which steps an episode's planners use a margin above ``d_min``.

Replays one run of a margins experiment (its overrides and seed from the journal, the
solver deadline off so the replay does not depend on the machine's load) with
:func:`muacp.planning.neighbours.observe` wrapped where :mod:`muacp.planning.rcmpc` calls
it, and prints, per step, how many vehicles gave some neighbour a margin larger than
``d_min``. With the links always up (``sigma = 1``) every heard box has ``rho = 1`` and
eq. (21)'s margin is ``d_min``; this shows where it is not (docs/results/margins.md,
``sigma = 1``).

usage: python benchmarks/margin_steps.py RUN_DIR ARM SCENARIO RUN
  e.g. python benchmarks/margin_steps.py runs/margins_s1_t0 \
           "muacp d_max=2" interaction_interleave 6
"""

import collections
import json
import sys
from pathlib import Path

import muacp.planning.rcmpc as rcmpc
from muacp.experiments.running.run import run_episode
from muacp.scenario import load_scenario


def journal_entry(run_dir: Path, arm: str, scenario: str, run: int) -> dict:
    """The journal entry of one run of one arm."""
    for line in (run_dir / "runs.jsonl").read_text().splitlines():
        entry = json.loads(line)
        row = entry["row"]
        if (row["arm"], row["scenario"], row["run"]) == (arm, scenario, run):
            return entry
    raise SystemExit(f"no run {run} of {arm!r} in {scenario} under {run_dir}")


def main(run_dir: Path, arm: str, scenario: str, run: int) -> None:
    name, pairs, method, _run, seed = journal_entry(run_dir, arm, scenario, run)["key"]
    overrides = dict(json.loads(pairs)) | {"solver.deadline": None}
    above: collections.Counter[int] = collections.Counter()
    plain = rcmpc.observe

    def observe(inp, task, profile, settings, *args, **kwargs):
        out = plain(inp, task, profile, settings, *args, **kwargs)
        if out.margins.size and out.margins.max() > settings.d_min + 1e-9:
            above[inp.step] += 1
        return out

    rcmpc.observe = observe
    try:
        _, metrics = run_episode(load_scenario(name, overrides), method, int(seed))
    finally:
        rcmpc.observe = plain
    print(f"{arm} {scenario} run {run} (seed {seed}): success {metrics.success}")
    print(f"steps with a margin above d_min (step: vehicles): {dict(sorted(above.items()))}")


if __name__ == "__main__":
    if len(sys.argv) != 5:
        raise SystemExit(__doc__)
    main(Path(sys.argv[1]), sys.argv[2], sys.argv[3], int(sys.argv[4]))
