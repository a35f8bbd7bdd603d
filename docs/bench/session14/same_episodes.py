"""Replays episodes exactly (no solver deadline) and writes a fingerprint of each: every
vehicle's states and inputs. Run it with two versions of the code and compare the output
files (``cmp``): the same bytes mean the same episodes.

    PYTHONPATH=<tree>/src python docs/bench/session14/same_episodes.py OUT.txt [steps]
"""

from __future__ import annotations

import hashlib
import sys

import numpy as np

from muacp.experiments.run import run_episode
from muacp.scenario import load_scenario

CASES = [
    ("platoon_50", "muacp", {}),
    ("interaction_interleave", "muacp", {"perception.model": "noise", "communication.sigma": 0.3}),
    ("interaction_four_lane", "tcm", {"perception.model": "noise", "communication.sigma": 0.3}),
    (
        "occlusion_3",
        "muacp",
        {"perception.model": "noise", "perception.confidence_model": "coupled"},
    ),
    ("table1_6", "sem", {"perception.model": "noise"}),
]


def fingerprint(episode) -> str:
    """A hash of every state and input of the episode."""
    h = hashlib.sha256()
    for part in (episode.states(), episode.controls(), episode.traffic_states()):
        h.update(np.ascontiguousarray(part, dtype=float).tobytes())
    return h.hexdigest()


def main() -> None:
    out, steps = sys.argv[1], int(sys.argv[2]) if len(sys.argv) > 2 else 40
    lines = []
    for name, method, extra in CASES:
        sc = load_scenario(name, {"solver.deadline": None, "steps": steps, **extra})
        episode, metrics = run_episode(sc, method, seed=11)
        lines.append(f"{name} {method} {fingerprint(episode)} success={metrics.success}")
        print(lines[-1], flush=True)
    with open(out, "w") as f:
        f.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
