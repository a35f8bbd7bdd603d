"""Perception models with uncertainty, eq. (21)-(22): noisy boxes and a 2D lidar.

* :class:`NoisePerception`, the paper's Table I protocol: vehicle ``k`` sees ``j`` at
  ``z_j + c_kj,t`` with ``c = [dx, dy, dphi, dv]`` uniform over the configured ranges,
  with a fixed (or uniformly drawn) confidence ``rho_kj,t``. The paper does not say how
  ``c_kj,t`` evolves over ``t``: by default it is drawn afresh every step; with a
  correlation time ``tau`` each component is ``h erf(g_t / sqrt 2)`` of a stationary
  Gauss-Markov process ``g_t = a g_{t-1} + sqrt(1 - a^2) e_t``, ``a = exp(-dt / tau)``,
  ``g_0, e_t ~ N(0, 1)`` (a Gaussian copula: every ``c_t`` is still exactly
  ``U[-h, h]``, but an error persists for about ``tau``, as a detector's does).
  With ``confidence_model: coupled`` the confidence tracks the error: each detection gets
  ``rho = (1 - hidden) max(0, 1 - r / range)`` (:func:`coupled_confidence`), ``r`` the
  centre distance and ``hidden`` the fraction of the target's angular extent, seen from the
  observer's centre, that lies behind other vehicles' boxes (:func:`hidden_fraction`,
  exact, in bearings; :func:`hidden_fraction_shapely` the same by polygon clipping), and
  its deviation is ``(1 - rho) / (1 - rho_0) c``, ``rho_0`` the configured ``confidence``:
  the Table I ranges at ``rho = rho_0``, none at ``rho = 1``, ``1 / (1 - rho_0)`` times
  them for a target out of range or fully hidden.
* :class:`LidarPerception`: every vehicle carries a 2D lidar at its centre; beams are cast
  against the exact rectangles of all other vehicles (so vehicles occlude each other by
  geometry), ranges get Gaussian noise, and a box is fitted to each vehicle's returns by
  L-shape fitting (the rectangle orientation minimising the bounding area, the heading taken
  nearest the lane direction) with the nominal vehicle size as prior: a partly seen vehicle's
  box is extended away from the sensor, so the fitted box really deviates when the view is
  poor. A heading is only fitted when two faces were seen; a single face gives no reliable
  orientation and the box takes the lane direction. Confidence ``rho = (1 - exp(-n / n0))``,
  halved when only one face was seen, with ``n`` returns. Speed comes from successive box
  centres along the heading (a per-target filter that discards jumps of more than
  ``SPEED_GATE``, as when the visible face changes); the first sighting takes the observer's
  own speed. Returns are grouped per vehicle (data association
  is assumed solved, as a tracker would); positions, headings, sizes and speeds come only
  from the returns.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from scipy.special import erf

from muacp.models.footprint import corners
from muacp.models.frames import wrap_angle
from muacp.models.vehicle import VehicleGeometry
from muacp.sensing import Detection, Perception
from muacp.uncertainty.occlusion import OCCLUSION_ROOM as OCCLUSION_ROOM
from muacp.uncertainty.occlusion import hidden_fraction as hidden_fraction
from muacp.uncertainty.occlusion import hidden_fraction_shapely as hidden_fraction_shapely
from muacp.uncertainty.occlusion import hidden_fractions as hidden_fractions
from muacp.uncertainty.occlusion import hidden_in_range
from muacp.uncertainty.occlusion import shadow as shadow
from muacp.uncertainty.settings import PerceptionSettings

NOMINAL = VehicleGeometry()
"""Size prior of the lidar box fit."""
SPEED_GAIN = 0.2
"""Gain of the lidar's per-target speed filter [-]."""
SPEED_GATE = 5.0
"""Speed measurements this far from the filtered speed are discarded as outliers [m/s]."""
ORIENTATIONS = np.deg2rad(np.arange(0.0, 90.0, 1.0))
"""Candidate box orientations of the L-shape fit [rad]."""
CLOSENESS_FLOOR = 0.01
"""Smallest point-to-edge distance of the closeness criterion [m]."""


class NoisePerception(Perception):
    """Detections of every other vehicle with uniform state deviations."""

    def __init__(self, settings: PerceptionSettings, dt: float = 0.05) -> None:
        self.settings = settings
        self.half_range = np.array([settings.dx, settings.dy, settings.dphi, settings.dv])
        tau = settings.correlation_time
        self.persistence = float(np.exp(-dt / tau)) if tau > 0 else 0.0
        self._latent: dict[tuple[str, str], np.ndarray] = {}

    def reset(self) -> None:
        self._latent.clear()

    def deviation(self, ego: str, target: str, rng: np.random.Generator) -> np.ndarray:
        """This step's ``c_kj`` of ``ego`` observing ``target``."""
        if self.persistence == 0.0:
            return rng.uniform(-self.half_range, self.half_range)
        fresh = rng.standard_normal(4)
        latent = self._latent.get((ego, target))
        if latent is not None:
            a = self.persistence
            fresh = a * latent + np.sqrt(1.0 - a * a) * fresh
        self._latent[(ego, target)] = fresh
        return self.half_range * erf(fresh / np.sqrt(2.0))

    def deviations(self, ego: str, targets: list[str], rng: np.random.Generator) -> np.ndarray:
        """This step's ``c_kj`` ``(n, 4)`` of ``ego`` observing each of ``targets``: the
        draws of :meth:`deviation` target by target, made at once (the same numbers)."""
        n = len(targets)
        if self.persistence == 0.0:
            return rng.uniform(-self.half_range, self.half_range, (n, 4))
        fresh = rng.standard_normal((n, 4))
        a = self.persistence
        for k, target in enumerate(targets):
            latent = self._latent.get((ego, target))
            if latent is not None:
                fresh[k] = a * latent + np.sqrt(1.0 - a * a) * fresh[k]
            self._latent[(ego, target)] = fresh[k].copy()
        return self.half_range * erf(fresh / np.sqrt(2.0))

    def confidence(self, rng: np.random.Generator) -> float:
        s = self.settings
        if s.confidence_high is None:
            return s.confidence
        return float(rng.uniform(s.confidence, s.confidence_high))

    def detect(
        self,
        ego: str,
        truth: Mapping[str, np.ndarray],
        geometry: Mapping[str, VehicleGeometry],
        rng: np.random.Generator,
    ) -> tuple[Detection, ...]:
        if self.settings.confidence_model == "coupled":
            return self.detect_coupled(ego, truth, geometry, rng)
        out = []
        for vid, z in truth.items():
            if vid == ego:
                continue
            state = np.asarray(z, dtype=float) + self.deviation(ego, vid, rng)
            state[3] = max(state[3], 0.0)
            out.append(
                Detection(
                    vid, state, geometry[vid].length, geometry[vid].width, self.confidence(rng), ego
                )
            )
        return tuple(out)

    def detect_coupled(
        self,
        ego: str,
        truth: Mapping[str, np.ndarray],
        geometry: Mapping[str, VehicleGeometry],
        rng: np.random.Generator,
        hidden: Mapping[str, float] | None = None,
    ) -> tuple[Detection, ...]:
        """Detections whose confidence comes from range and occlusion, and whose deviation
        scales with ``(1 - rho) / (1 - confidence)``; ``hidden``: each other vehicle's
        :func:`hidden_in_range` when the caller has it already (a sensor-failure wrapper
        that needs it too), else computed here."""
        others = [vid for vid in truth if vid != ego]
        origin = np.asarray(truth[ego][:2], dtype=float)
        if hidden is None:
            hidden = hidden_in_range(ego, truth, geometry, self.settings.range)
        deviation = self.deviations(ego, others, rng)
        out = []
        for vid, c in zip(others, deviation, strict=True):
            h = hidden[vid]
            z = truth[vid]
            rho = coupled_confidence(
                float(np.hypot(*(np.asarray(z[:2], float) - origin))), h, self.settings.range
            )
            scale = (1.0 - rho) / (1.0 - self.settings.confidence)
            state = np.asarray(z, dtype=float) + scale * c
            state[3] = max(state[3], 0.0)
            out.append(Detection(vid, state, geometry[vid].length, geometry[vid].width, rho, ego))
        return tuple(out)


def coupled_confidence(distance: float, hidden: float, max_range: float) -> float:
    """``rho = (1 - hidden) max(0, 1 - distance / max_range)`` of the coupled noise model.

    :param distance: centre distance from observer to target [m]
    :param hidden: the hidden fraction of the target's angular extent [-]
    :param max_range: the range at which the confidence reaches 0 [m]
    """
    return float((1.0 - hidden) * max(0.0, 1.0 - distance / max_range))


def ray_cast(
    origin: np.ndarray, angles: np.ndarray, segments: np.ndarray, max_range: float
) -> tuple[np.ndarray, np.ndarray]:
    """Nearest hit of each ray on a set of segments.

    :param origin: ``(2,)`` sensor position [m]
    :param angles: ``(B,)`` beam angles [rad]
    :param segments: ``(S, 2, 2)`` segment end points [m]
    :return: ``ranges (B,)`` (``inf`` for no hit) and ``index (B,)`` of the hit segment (-1)
    """
    d = np.stack([np.cos(angles), np.sin(angles)], axis=1)  # (B, 2)
    a = segments[:, 0] - origin  # (S, 2)
    e = segments[:, 1] - segments[:, 0]  # (S, 2)
    denom = d[:, None, 0] * e[None, :, 1] - d[:, None, 1] * e[None, :, 0]  # (B, S)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (a[None, :, 0] * e[None, :, 1] - a[None, :, 1] * e[None, :, 0]) / denom
        u = (a[None, :, 0] * d[:, None, 1] - a[None, :, 1] * d[:, None, 0]) / denom
    valid = (np.abs(denom) > 1e-12) & (t > 0) & (u >= 0) & (u <= 1) & (t <= max_range)
    t = np.where(valid, t, np.inf)
    index = np.argmin(t, axis=1)
    ranges = t[np.arange(len(angles)), index]
    return ranges, np.where(np.isfinite(ranges), index, -1)


def fit_box(
    points: np.ndarray, sensor: np.ndarray, lane_heading: float, prior: VehicleGeometry = NOMINAL
) -> tuple[np.ndarray, float, float, float, bool]:
    """L-shape box fit with a size prior.

    :param points: ``(n, 2)`` returns of one vehicle [m]
    :param sensor: ``(2,)`` sensor position [m]
    :param lane_heading: the heading the box is taken nearest to [rad]
    :return: ``(centre (2,), heading, length, width, both_faces_seen)``
    """
    c, s = np.cos(ORIENTATIONS), np.sin(ORIENTATIONS)
    u = points @ np.stack([c, s])  # (n, K)
    w = points @ np.stack([-s, c])
    du = np.minimum(u - u.min(axis=0), u.max(axis=0) - u)
    dw = np.minimum(w - w.min(axis=0), w.max(axis=0) - w)
    closeness = np.sum(1.0 / np.maximum(np.minimum(du, dw), CLOSENESS_FLOOR), axis=0)
    theta = float(ORIENTATIONS[np.argmax(closeness)])
    candidates = theta + np.arange(4) * np.pi / 2
    diff = np.abs(wrap_angle(candidates - lane_heading))
    heading = float(candidates[np.argmin(diff)])
    c, s = np.cos(heading), np.sin(heading)
    axis_u, axis_w = np.array([c, s]), np.array([-s, c])
    u, w = points @ axis_u, points @ axis_w
    su, sw = sensor @ axis_u, sensor @ axis_w
    length = max(u.max() - u.min(), prior.length)
    width = max(w.max() - w.min(), prior.width)
    cu = u.min() + length / 2 if su <= (u.min() + u.max()) / 2 else u.max() - length / 2
    cw = w.min() + width / 2 if sw <= (w.min() + w.max()) / 2 else w.max() - width / 2
    both = (u.max() - u.min() > 0.5 * prior.length) and (w.max() - w.min() > 0.5 * prior.width)
    return cu * axis_u + cw * axis_w, heading, float(length), float(width), bool(both)


class LidarPerception(Perception):
    """A 2D ray-cast lidar on every vehicle, boxes fitted to the returns."""

    def __init__(
        self, settings: PerceptionSettings, dt: float, lane_heading: Mapping[str, float]
    ) -> None:
        self.settings = settings
        self.dt = dt
        self.lane_heading = dict(lane_heading)
        self.angles = np.linspace(-np.pi, np.pi, settings.beams, endpoint=False)
        self._tracks: dict[tuple[str, str], tuple[np.ndarray, float]] = {}

    def reset(self) -> None:
        self._tracks.clear()

    def scan(
        self,
        ego: str,
        truth: Mapping[str, np.ndarray],
        geometry: Mapping[str, VehicleGeometry],
        rng: np.random.Generator,
    ) -> tuple[np.ndarray, list[str]]:
        """Noisy hit points ``(B, 2)`` (NaN for no return) and the owner of each beam."""
        others = [vid for vid in truth if vid != ego]
        origin = np.asarray(truth[ego][:2], dtype=float)
        if not others:
            return np.full((len(self.angles), 2), np.nan), [""] * len(self.angles)
        segs = []
        for vid in others:
            z, g = truth[vid], geometry[vid]
            pts = corners(z[0], z[1], z[2], g.length, g.width)
            segs += [(pts[i], pts[(i + 1) % 4]) for i in range(4)]
        ranges, index = ray_cast(origin, self.angles, np.array(segs), self.settings.range)
        hit = np.isfinite(ranges)
        noisy = np.where(
            hit, ranges + rng.normal(0.0, self.settings.range_noise, ranges.shape), 0.0
        )
        points = origin + noisy[:, None] * np.stack(
            [np.cos(self.angles), np.sin(self.angles)], axis=1
        )
        points[~hit] = np.nan
        owners = [others[i // 4] if i >= 0 else "" for i in index]
        return points, owners

    def detect(
        self,
        ego: str,
        truth: Mapping[str, np.ndarray],
        geometry: Mapping[str, VehicleGeometry],
        rng: np.random.Generator,
    ) -> tuple[Detection, ...]:
        points, owners = self.scan(ego, truth, geometry, rng)
        sensor = np.asarray(truth[ego][:2], dtype=float)
        out = []
        for vid in sorted({o for o in owners if o}):
            mask = np.array([o == vid for o in owners])
            pts = points[mask]
            centre, heading, length, width, both = fit_box(pts, sensor, self.lane_heading[ego])
            if not both:
                heading = self.lane_heading[ego]
            n = len(pts)
            rho = (1.0 - np.exp(-n / self.settings.full_view_points)) * (1.0 if both else 0.5)
            speed = self._speed(ego, vid, centre, heading, float(truth[ego][3]))
            out.append(
                Detection(
                    vid,
                    np.array([centre[0], centre[1], heading, speed]),
                    length,
                    width,
                    float(rho),
                    ego,
                )
            )
        return tuple(out)

    def _speed(
        self, ego: str, target: str, centre: np.ndarray, heading: float, prior: float
    ) -> float:
        key = (ego, target)
        if key not in self._tracks:
            self._tracks[key] = (centre, prior)
            return prior
        last, speed = self._tracks[key]
        measured = float((centre - last) @ np.array([np.cos(heading), np.sin(heading)]) / self.dt)
        if abs(measured - speed) <= SPEED_GATE:
            speed = max((1 - SPEED_GAIN) * speed + SPEED_GAIN * measured, 0.0)
        self._tracks[key] = (centre, speed)
        return speed
