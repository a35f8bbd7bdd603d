"""The coupled noise model draws every target's deviation at once: the same numbers as the
draws target by target (persisting errors included), bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from muacp.models.vehicle import VehicleGeometry
from muacp.uncertainty.perception import NoisePerception
from muacp.uncertainty.settings import PerceptionSettings


class TargetByTarget(NoisePerception):
    """The reference: :meth:`deviation` called for each target in turn."""

    def deviations(self, ego, targets, rng):
        return np.array([self.deviation(ego, t, rng) for t in targets]).reshape(-1, 4)


@pytest.mark.parametrize("tau", [0.0, 0.4, 5.0])
def test_coupled_detections_match_the_draws_target_by_target(tau):
    settings = PerceptionSettings(model="noise", confidence_model="coupled", correlation_time=tau)
    batch, reference = NoisePerception(settings), TargetByTarget(settings)
    world = np.random.default_rng(2)
    rngs = np.random.default_rng(9), np.random.default_rng(9)
    geometry = {f"v{k}": VehicleGeometry() for k in range(25)}
    for _step in range(30):
        truth = {
            vid: np.array([world.uniform(-80, 80), world.uniform(0, 11.1), 0.0, 15.0])
            for vid in geometry
        }
        present = {vid: z for vid, z in truth.items() if world.random() < 0.8 or vid == "v0"}
        for ego in ("v0", "v1") if "v1" in present else ("v0",):
            a = batch.detect(ego, present, geometry, rngs[0])
            b = reference.detect(ego, present, geometry, rngs[1])
            assert [(d.id, d.confidence) for d in a] == [(d.id, d.confidence) for d in b]
            assert all(np.array_equal(d.state, e.state) for d, e in zip(a, b, strict=True))
    assert rngs[0].random() == rngs[1].random()  # the streams stay in step
