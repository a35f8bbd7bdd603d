"""The first step at which an SEM episode with every V2V link up parts from the same
episode with none (noisy perception as in the margins experiment, solver deadline off so
it replays exactly). Before session 15's fix SEM's formation layer heard V2V and the two
parted; with it they do not. Run on an older tree by ``PYTHONPATH=OLD/src``.

usage: python docs/bench/session15/sem_diverge.py [SCENARIO] [SEED] [STEPS]
  (default interaction_interleave 4088532484 200)
"""

import sys

import numpy as np

from muacp.experiments.run import run_episode
from muacp.scenario import load_scenario


def main(name: str, seed: int, steps: int) -> None:
    noisy = {
        "perception.model": "noise",
        "perception.confidence_model": "coupled",
        "perception.correlation_time": 0.0,
        "solver.deadline": None,
        "steps": steps,
    }
    runs = [
        run_episode(load_scenario(name, noisy | {"communication.sigma": s}), "sem", seed)[0]
        for s in (1.0, 0.0)
    ]
    for a, b in zip(runs[0].records, runs[1].records, strict=True):
        pairs = zip(a.vehicles, b.vehicles, strict=True)
        if any(not np.array_equal(x.state, y.state) for x, y in pairs):
            print(f"{name} seed {seed}: SEM at sigma 1 and 0 part at step {a.step}")
            return
    print(f"{name} seed {seed}: SEM at sigma 1 and 0 identical over {steps} steps")


if __name__ == "__main__":
    args = sys.argv[1:]
    main(
        args[0] if args else "interaction_interleave",
        int(args[1]) if len(args) > 1 else 4088532484,
        int(args[2]) if len(args) > 2 else 200,
    )
