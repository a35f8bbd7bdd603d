"""Does a perception model's confidence track its error? (``muacp perception-stats``)

The scenario is run once with perfect perception (MUACP, its seed), so that every model
sees the same motion. Each model then perceives that ground truth, step by step, from every
vehicle: the ``noise`` model with its constant confidence (the Table I protocol), the
``noise`` model with ``confidence_model: coupled`` (range and occlusion,
:mod:`muacp.uncertainty.perception`) and the ``lidar``, each with the scenario's other
perception settings and a random stream seeded from the run's seed. For every detection the
box error is the position error norm ``e = ||(x, y)_box - (x, y)_true||`` [m]; a model's row
gives the Pearson and Spearman correlations of ``rho`` and ``e`` over all its detections
(None where ``rho`` never varies), and the mean error in bins of ``rho``. A strongly negative
correlation means that a low confidence does flag a bad box, which is what a margin
``d_min + (1 - rho) d_max`` (eq. 21) counts on.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.stats import spearmanr

from muacp.config import Scenario
from muacp.experiments.running.run import run_episode
from muacp.simulation.setup import make_perception

MODELS = {
    "noise": {"model": "noise", "confidence_model": "constant"},
    "noise_coupled": {"model": "noise", "confidence_model": "coupled", "confidence_high": None},
    "lidar": {"model": "lidar"},
}
"""The perception models compared, as overrides of the scenario's ``perception`` block."""
BINS = (0.0, 0.25, 0.5, 0.75, 1.0 + 1e-9)
"""Edges of the confidence bins of :attr:`PerceptionStats.binned`."""


@dataclass(frozen=True)
class PerceptionStats:
    """One model's confidence against its box error.

    :param model: the model's name in :data:`MODELS`
    :param detections: detections over the episode (the lidar misses hidden vehicles) [-]
    :param pairs: observer-target pairs over the episode, detected or not [-]
    :param mean_confidence: mean ``rho`` [-]
    :param mean_error: mean position error [m]
    :param pearson: Pearson correlation of ``rho`` and the error, None if ``rho`` is constant
    :param spearman: Spearman rank correlation, None if ``rho`` is constant
    :param binned: ``(low, high, detections, mean error [m])`` per confidence bin
    """

    model: str
    detections: int
    pairs: int
    mean_confidence: float
    mean_error: float
    pearson: float | None
    spearman: float | None
    binned: tuple[tuple[float, float, int, float | None], ...]

    def row(self) -> dict[str, object]:
        """A flat dict for printing or CSV."""
        return {
            "model": self.model,
            "detections": self.detections,
            "pairs": self.pairs,
            "mean_confidence": self.mean_confidence,
            "mean_error": self.mean_error,
            "pearson": self.pearson,
            "spearman": self.spearman,
        }


def confidence_errors(
    scenario: Scenario, states: np.ndarray, model: str, seed: int
) -> tuple[np.ndarray, np.ndarray, int]:
    """``(rho, error)`` of every detection by ``model`` of the ground truth ``states``
    ``(T, V, 4)`` (vehicles in scenario order), and the number of observer-target pairs."""
    settings = replace(scenario.perception, **MODELS[model])
    perception = make_perception(replace(scenario, perception=settings))
    perception.reset()
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(1,)))
    ids = [v.id for v in scenario.vehicles]
    geometry = {v.id: v.geometry for v in scenario.vehicles}
    rho, err = [], []
    for frame in states:
        truth = dict(zip(ids, frame, strict=True))
        for ego in ids:
            for det in perception.detect(ego, truth, geometry, rng):
                rho.append(det.confidence)
                err.append(float(np.hypot(*(det.state[:2] - truth[det.id][:2]))))
    pairs = len(states) * len(ids) * (len(ids) - 1)
    return np.array(rho), np.array(err), pairs


def summarize(model: str, rho: np.ndarray, err: np.ndarray, pairs: int) -> PerceptionStats:
    """A model's :class:`PerceptionStats` from its detections' ``rho`` and errors."""
    varies = rho.size > 2 and float(np.ptp(rho)) > 1e-12 and float(np.ptp(err)) > 1e-12
    pearson = float(np.corrcoef(rho, err)[0, 1]) if varies else None
    spearman = float(spearmanr(rho, err).statistic) if varies else None
    binned = []
    for low, high in zip(BINS, BINS[1:], strict=False):
        inside = (rho >= low) & (rho < high)
        mean = float(err[inside].mean()) if inside.any() else None
        binned.append((low, min(high, 1.0), int(inside.sum()), mean))
    return PerceptionStats(
        model,
        int(rho.size),
        pairs,
        float(rho.mean()) if rho.size else float("nan"),
        float(err.mean()) if err.size else float("nan"),
        pearson,
        spearman,
        tuple(binned),
    )


def perception_stats(scenario: Scenario, seed: int | None = None) -> list[PerceptionStats]:
    """Every model of :data:`MODELS` on the ground truth of ``scenario`` run with perfect
    perception by MUACP (seed ``seed``, default the scenario's)."""
    seed = scenario.seed if seed is None else seed
    truth_run = replace(scenario, perception=replace(scenario.perception, model="perfect"))
    episode, _ = run_episode(truth_run, "muacp", seed=seed)
    states = episode.states()
    return [summarize(m, *confidence_errors(scenario, states, m, seed)) for m in MODELS]
