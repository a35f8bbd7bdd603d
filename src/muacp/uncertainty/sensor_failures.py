"""Sensors that fail the way real ones do: misses, ghosts and wrong box sizes.

:class:`FailingPerception` wraps any perception model (noisy boxes, lidar) and applies the
scenario's :class:`muacp.uncertainty.settings.SensorFailures` to its detections, in this
order, drawing from the perception stream after the model itself:

* **misses** (``detection: range_occlusion``): each detection survives with probability
  ``p_d = detect_max (1 - hidden) max(0, 1 - (r / range)^2)`` (:func:`detection_probability`),
  ``hidden`` the occluded share of the target's angular extent seen from the observer's
  centre (:func:`muacp.uncertainty.perception.hidden_in_range`, the coupled model's
  occlusion, computed once for both when the wrapped model is the coupled one) and ``r``
  the centre distance: a car fully behind others, or beyond range, is
  not reported at all (the idealised models report it, with a larger error);
* **box sizes**: length and width each multiplied by ``1 + U[-e, e]``;
* **false positives**: ``Poisson(lambda)`` ghost boxes per observer and step, uniformly
  within range on the road, ids ``ghost<n>`` never reused within a run;
* **no ids** (``anonymous``): the boxes, ghosts included, in a random order labelled
  ``d0, d1, ...`` afresh every step (association is the planner's,
  :mod:`muacp.uncertainty.association`).

The idealised models (:class:`muacp.uncertainty.perception.NoisePerception`,
:class:`~muacp.uncertainty.perception.LidarPerception`) stay as they were; this wrapper is
built only when the scenario asks for failures (:func:`muacp.simulation.setup.make_perception`),
so a scenario without them draws exactly what it drew before.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace

import numpy as np

from muacp.models.road import Road
from muacp.models.vehicle import VehicleGeometry
from muacp.sensing import Detection, Perception
from muacp.uncertainty.perception import NoisePerception, hidden_in_range
from muacp.uncertainty.settings import SensorFailures

GHOST = VehicleGeometry()
"""The body of a false positive."""
GHOST_CONFIDENCE = (0.1, 0.5)
"""Range the confidence of a false positive is drawn from [-]."""
GHOST_SPEED = 3.0
"""Half range of a false positive's speed around the observer's [m/s]."""
GHOST_MIN_RANGE = 5.0
"""Nearest a false positive appears to its observer [m]."""


def detection_probability(
    distance: float | np.ndarray, hidden: float | np.ndarray, max_range: float, p_max: float
) -> float | np.ndarray:
    """``p_d = p_max (1 - hidden) max(0, 1 - (r / range)^2)`` [-]."""
    reach = np.maximum(0.0, 1.0 - (np.asarray(distance, float) / max_range) ** 2)
    return p_max * (1.0 - np.clip(hidden, 0.0, 1.0)) * reach


class FailingPerception(Perception):
    """A perception model whose detections fail per :class:`SensorFailures`."""

    def __init__(
        self, inner: Perception, failures: SensorFailures, max_range: float, road: Road
    ) -> None:
        self.inner = inner
        self.failures = failures
        self.range = max_range
        self.road = road
        self._ghosts = 0

    def reset(self) -> None:
        self.inner.reset()
        self._ghosts = 0

    def detect(
        self,
        ego: str,
        truth: Mapping[str, np.ndarray],
        geometry: Mapping[str, VehicleGeometry],
        rng: np.random.Generator,
    ) -> tuple[Detection, ...]:
        f = self.failures
        misses = f.detection == "range_occlusion"
        hidden = hidden_in_range(ego, truth, geometry, self.range) if misses else None
        inner = self.inner
        if (
            hidden is not None
            and isinstance(inner, NoisePerception)
            and inner.settings.confidence_model == "coupled"
            and inner.settings.range == self.range
        ):  # the coupled model's own occlusion, computed once for both
            out = list(inner.detect_coupled(ego, truth, geometry, rng, hidden))
        else:
            out = list(inner.detect(ego, truth, geometry, rng))
        if misses and out:
            p = self._probabilities(ego, truth, hidden, [d.id for d in out])
            keep = rng.random(len(out)) < p
            out = [d for d, k in zip(out, keep, strict=True) if k]
        if f.size_error > 0 and out:
            scale = 1.0 + rng.uniform(-f.size_error, f.size_error, (len(out), 2))
            out = [
                replace(d, length=d.length * s[0], width=d.width * s[1])
                for d, s in zip(out, scale, strict=True)
            ]
        if f.false_positives > 0:
            out += self._ghost_boxes(ego, np.asarray(truth[ego], float), rng)
        if f.anonymous and out:
            order = rng.permutation(len(out))
            out = [replace(out[int(j)], id=f"d{k}") for k, j in enumerate(order)]
        return tuple(out)

    def _probabilities(
        self, ego: str, truth: Mapping[str, np.ndarray], hidden: Mapping[str, float], ids
    ) -> np.ndarray:
        """``p_d`` of each target in ``ids``, from its true position and its hidden share
        (``hidden``: :func:`muacp.uncertainty.perception.hidden_in_range`, every vehicle but
        the observer occluding; a target beyond range has ``p_d = 0`` anyway)."""
        origin = np.asarray(truth[ego][:2], dtype=float)
        others = [vid for vid in truth if vid != ego]
        centres = np.array([truth[v][:2] for v in others], dtype=float).reshape(-1, 2)
        distance = dict(zip(others, np.hypot(*(centres - origin).T).tolist(), strict=True))
        out = np.zeros(len(ids))
        for k, vid in enumerate(ids):
            if vid not in truth:  # a box of no real vehicle (a ghost of the model): kept
                out[k] = 1.0
            elif distance[vid] < self.range:
                p_max = self.failures.detect_max
                out[k] = detection_probability(distance[vid], hidden[vid], self.range, p_max)
        return out

    def _ghost_boxes(self, ego: str, z: np.ndarray, rng: np.random.Generator) -> list[Detection]:
        n = int(rng.poisson(self.failures.false_positives))
        out = []
        for _ in range(n):
            r = rng.uniform(GHOST_MIN_RANGE, self.range)
            bearing = rng.uniform(-np.pi, np.pi)
            x = z[0] + r * np.cos(bearing)
            y = float(np.clip(z[1] + r * np.sin(bearing), 0.0, self.road.width))
            lane = self.road.lane_of(y)
            speed = max(float(z[3]) + rng.uniform(-GHOST_SPEED, GHOST_SPEED), 0.0)
            rho = float(rng.uniform(*GHOST_CONFIDENCE))
            self._ghosts += 1
            state = np.array([x, y, self.road.heading(lane), speed])
            out.append(
                Detection(f"ghost{self._ghosts}", state, GHOST.length, GHOST.width, rho, ego)
            )
        return out
