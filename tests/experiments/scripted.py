"""Scripted episodes for the metric tests: no simulator and no planner, every ground-truth
state written by hand (a platoon of an LV and FVs ``f1``, ``f2`` on three 3.7 m lanes)."""

from __future__ import annotations

import numpy as np
from tests.helpers import make_scenario

from muacp.config import Scenario
from muacp.planning.interface import PlannerOutput
from muacp.simulation.simulator import Episode, StepRecord, VehicleStep

LANE_1 = 5.55
"""Centre of lane 1 of the three 3.7 m lanes [m]."""


def platoon(xs: tuple[float, ...] = (100.0, 84.5, 69.0), lane: int = 1) -> Scenario:
    """An LV and FVs ``f1``, ``f2`` in ``lane`` at ``xs``: nominal slots f1 then f2."""
    ids = ("lv", "f1", "f2")
    return make_scenario(
        vehicles=[
            {"id": i, "role": "LV" if i == "lv" else "FV", "lane": lane, "x": x, "v": 20.0}
            for i, x in zip(ids, xs, strict=True)
        ]
    )


def straight(xs: tuple[float, ...], v: float, steps: int = 6, y: float = LANE_1) -> np.ndarray:
    """States ``(steps+1, V, 4)``: every vehicle at ``y``, heading 0, speed ``v``, from ``xs``."""
    t = np.arange(steps + 1)[:, None] * 0.05
    x = np.asarray(xs)[None, :] + v * t
    return np.stack([x, np.full_like(x, y), np.zeros_like(x), np.full_like(x, v)], axis=-1)


def scripted(sc: Scenario, states: np.ndarray, formation: tuple[str, ...] = ()) -> Episode:
    """An episode of the given ground truth ``(T+1, V, 4)``; every LV's output lists
    ``formation`` as its slot order."""
    records = []
    for t in range(states.shape[0] - 1):
        steps = []
        for k, spec in enumerate(sc.vehicles):
            out = PlannerOutput(
                np.zeros(2),
                states[t : t + 2, k],
                np.zeros((1, 2)),
                formation=formation if spec.role == "LV" else (),
            )
            steps.append(VehicleStep(spec.id, states[t, k], out))
        records.append(StepRecord(t, tuple(steps)))
    final = {spec.id: states[-1, k] for k, spec in enumerate(sc.vehicles)}
    return Episode(sc, "scripted", 0, tuple(records), final)
