"""The coupled noise model's occlusion computation: bearing intervals (``hidden_fractions``,
session 13) against the Shapely polygon clipping of earlier sessions
(``hidden_fraction_shapely`` per target), on the ground truth of real episodes.

    python docs/bench/session13/coupled_perception.py [repeats]

Runs each interaction-suite scenario and ``occlusion_3`` once (MUACP, seed 1, the margins
experiment's noise at ``sigma = 0.1``, ``tau = 1`` s), then, for every step and every
observer, computes the hidden fraction of every other vehicle both ways: prints the largest
difference and the CPU time per observer of each, alternated ``repeats`` times (default 3).
"""

from __future__ import annotations

import sys
import time

import numpy as np

from muacp.experiments.margins import MARGIN_SCENARIOS
from muacp.experiments.run import run_episode
from muacp.models.footprint import corners_of
from muacp.scenario import load_scenario
from muacp.uncertainty.perception import hidden_fraction_shapely, hidden_fractions

SCENARIOS = (*MARGIN_SCENARIOS, "occlusion_3")
NOISE = {
    "perception.model": "noise",
    "perception.confidence_model": "coupled",
    "communication.sigma": 0.1,
    "perception.correlation_time": 1.0,
    "solver.deadline": None,
}


def scenes() -> list[tuple[np.ndarray, np.ndarray]]:
    """``(origin, boxes of the others)`` for every observer at every step."""
    out = []
    for name in SCENARIOS:
        scenario = load_scenario(name, NOISE)
        geometry = {v.id: v.geometry for v in scenario.vehicles}
        episode, _ = run_episode(scenario, "muacp", 1)
        for record in episode.records:
            states = {v.id: v.state for v in record.vehicles}
            for ego, z in states.items():
                others = [k for k in states if k != ego]
                boxes = corners_of(
                    np.array([states[k][:3] for k in others]),
                    np.array([geometry[k].length for k in others]),
                    np.array([geometry[k].width for k in others]),
                )
                out.append((np.asarray(z[:2], float), boxes))
    return out


def clipping(origin: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    return np.array(
        [
            hidden_fraction_shapely(origin, boxes[i], [b for j, b in enumerate(boxes) if j != i])
            for i in range(len(boxes))
        ]
    )


def main() -> None:
    repeats = int(sys.argv[1]) if len(sys.argv) > 1 else 3
    cases = scenes()
    worst = max(float(np.abs(hidden_fractions(o, b) - clipping(o, b)).max()) for o, b in cases)
    partial = sum(
        int(((hidden_fractions(o, b) > 0) & (hidden_fractions(o, b) < 1)).sum()) for o, b in cases
    )
    print(
        f"{len(cases)} observer-steps, {partial} partly hidden targets; "
        f"largest difference {worst:.1e}"
    )
    for r in range(repeats):
        row = []
        for name, fn in (("clipping", clipping), ("bearings", hidden_fractions)):
            t = time.process_time()
            for o, b in cases:
                fn(o, b)
            row.append((name, (time.process_time() - t) / len(cases) * 1e3))
        ratio = row[0][1] / row[1][1]
        print(
            f"repeat {r + 1}: "
            + ", ".join(f"{n} {ms:.3f} ms" for n, ms in row)
            + f" per observer; ratio {ratio:.1f}x"
        )


if __name__ == "__main__":
    main()
