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
import shapely
from scipy.special import erf

from muacp.models.footprint import corners, corners_of
from muacp.models.frames import wrap_angle
from muacp.models.vehicle import VehicleGeometry
from muacp.sensing import Detection, Perception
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


def _angles(origin: np.ndarray, points: np.ndarray, base: float) -> np.ndarray:
    """Bearings of ``points`` ``(n, 2)`` from ``origin``, relative to ``base`` [rad]."""
    d = np.asarray(points, float) - origin
    return wrap_angle(np.arctan2(d[:, 1], d[:, 0]) - base)


def shadow(origin: np.ndarray, box: np.ndarray, scale: float) -> shapely.Polygon:
    """The region behind ``box`` (``(4, 2)`` corners) seen from ``origin``, out to ``scale``
    times each corner's distance: the convex hull of the box and its image under the
    homothety of centre ``origin`` and ratio ``scale`` (exactly the points ``o + t (q - o)``,
    ``q`` in the box, ``1 <= t <= scale``: a ray from ``origin`` that meets the box is
    blocked from there on)."""
    far = origin + scale * (np.asarray(box, float) - origin)
    return shapely.convex_hull(shapely.multipoints(np.vstack([box, far])))


def _inside(point: np.ndarray, box: np.ndarray) -> bool:
    """``point`` strictly inside the convex polygon ``box`` (corners in order, either way
    round; Shapely's ``contains``: a point on the boundary is not inside)."""
    return bool(_inside_each(point, np.asarray(box, float)[None])[0])


def _inside_each(point: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """:func:`_inside` for each of the convex polygons ``boxes`` ``(n, k, 2)``: every edge's
    cross product with the point has the same strict sign."""
    edges = np.roll(boxes, -1, axis=1) - boxes
    to_point = point - boxes
    cross = edges[..., 0] * to_point[..., 1] - edges[..., 1] * to_point[..., 0]
    return (cross > 0).all(axis=1) | (cross < 0).all(axis=1)


def hidden_fraction(origin: np.ndarray, target: np.ndarray, blockers: list[np.ndarray]) -> float:
    """The fraction of ``target``'s angular extent, seen from ``origin``, that the boxes
    ``blockers`` hide (each ``(4, 2)`` corners; the observer's own body does not occlude, as
    for the lidar at its centre). 0 when the observer is inside the target. One target of
    :func:`hidden_fractions`."""
    boxes = np.concatenate(
        [np.asarray(target, float)[None], np.asarray(blockers, float).reshape(-1, 4, 2)]
    )
    return float(hidden_fractions(origin, boxes)[0])


OCCLUSION_ROOM = 1.0
"""Room [m] of :func:`hidden_in_range`: targets this far beyond the range are still computed
exactly, and blockers that far beyond what can reach them still enter."""


def hidden_in_range(
    ego: str,
    truth: Mapping[str, np.ndarray],
    geometry: Mapping[str, VehicleGeometry],
    max_range: float,
) -> dict[str, float]:
    """:func:`hidden_fractions` of every vehicle but ``ego`` seen from ``ego``'s centre, for
    those within ``max_range`` (plus :data:`OCCLUSION_ROOM`); 0 for the others, whose
    coupled confidence and detection probability are 0 whatever they hide.

    Only vehicles that can hide a target in range enter: a blocker must be nearer than the
    target's far corner, so its centre lies within ``max_range`` plus the half diagonals of
    both bodies. A vehicle beyond that is never in front of such a target, nor touches it,
    so leaving it out changes no number of theirs (each target's hidden bearings are the
    union over the blockers in front of it, in the same order), and the all-pairs
    computation costs the square of the vehicles near the observer instead of all."""
    others = [vid for vid in truth if vid != ego]
    out = dict.fromkeys(others, 0.0)
    if len(others) < 2:
        return out
    origin = np.asarray(truth[ego][:2], dtype=float)
    states = np.array([truth[v][:3] for v in others], dtype=float).reshape(-1, 3)
    length = np.array([geometry[v].length for v in others], dtype=float)
    width = np.array([geometry[v].width for v in others], dtype=float)
    distance = np.hypot(states[:, 0] - origin[0], states[:, 1] - origin[1])
    targets = distance < max_range + OCCLUSION_ROOM
    if not targets.any():
        return out
    reach = max_range + OCCLUSION_ROOM + float(np.hypot(length, width).max()) + OCCLUSION_ROOM
    near = np.flatnonzero(distance <= reach)
    hidden = hidden_fractions(origin, corners_of(states[near], length[near], width[near]))
    for k, h in zip(near.tolist(), hidden.tolist(), strict=True):
        if targets[k]:
            out[others[k]] = h
    return out


def hidden_fractions(origin: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """:func:`hidden_fraction` of each of the rectangles ``boxes`` ``(n, 4, 2)`` (corners in
    order), the others hiding it, all at once.

    Computed in bearings alone: two disjoint convex boxes seen from a point outside both meet
    every common ray in two disjoint intervals, always in the same order (an order that
    changed between two bearings would make the intervals cross in between, i.e. the boxes
    overlap), so a blocker hides exactly the common bearings when it is in front on the ray
    through their middle, and nothing otherwise. A target's fraction is the measure of the
    union of its hidden bearing intervals over its extent. A target that a candidate blocker
    overlaps or touches (separating-axis test) is computed by
    :func:`hidden_fraction_shapely` instead; blockers that contain the observer do not
    occlude; a blocker across the bearing +-pi from the target is behind the observer."""
    origin = np.asarray(origin, float)
    boxes = np.asarray(boxes, float).reshape(-1, 4, 2)
    n = len(boxes)
    out = np.zeros(n)
    if n < 2:
        return out
    rel = boxes - origin
    edges = np.roll(boxes, -1, axis=1) - boxes
    inside = _inside_each(origin, boxes)
    centre = rel.mean(axis=1)
    base = np.arctan2(centre[:, 1], centre[:, 0])
    b = wrap_angle(np.arctan2(rel[..., 1], rel[..., 0])[None] - base[:, None, None])
    bmin, bmax = b.min(axis=2), b.max(axis=2)  # [i, j]: box j's bearings from target i's
    low, high = np.diagonal(bmin).copy(), np.diagonal(bmax).copy()
    lo = np.maximum(bmin, low[:, None])
    hi = np.minimum(bmax, high[:, None])
    candidate = (bmax - bmin < np.pi) & (hi > lo) & ~np.eye(n, dtype=bool) & ~inside[None]
    axes = np.concatenate(  # [i, j]: the edge directions (= normals) of box i and box j
        [
            np.broadcast_to(edges[:, None, :2], (n, n, 2, 2)),
            np.broadcast_to(edges[None, :, :2], (n, n, 2, 2)),
        ],
        axis=2,
    )
    p = np.einsum("ijad,icd->ijac", axes, boxes)
    q = np.einsum("ijad,jcd->ijac", axes, boxes)
    apart = ((p.max(axis=3) < q.min(axis=3)) | (q.max(axis=3) < p.min(axis=3))).any(axis=2)
    mid = base[:, None] + 0.5 * (lo + hi)
    d = np.stack([np.cos(mid), np.sin(mid)], axis=-1)[:, :, None, :]  # (n, n, 1, 2)
    front = _entry(d, rel[None], edges[None]) < _entry(d, rel[:, None], edges[:, None])
    for i in np.flatnonzero(~inside):
        row = candidate[i]
        if not row.any():
            continue
        if not apart[i, row].all():
            out[i] = hidden_fraction_shapely(origin, boxes[i], list(boxes[row]))
            continue
        hidden, end = 0.0, -np.inf
        shade = row & front[i]
        for a, c in sorted(zip(lo[i, shade].tolist(), hi[i, shade].tolist(), strict=True)):
            a = max(a, end)
            if c > a:  # the measure of the union of the hidden intervals
                hidden += c - a
                end = c
        out[i] = min(max(hidden / (high[i] - low[i]), 0.0), 1.0)
    return out


def _entry(d: np.ndarray, rel: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Distance along unit directions ``d`` ``(..., 1, 2)`` from the observer to the first
    edge of a box it meets (corners ``rel`` ``(..., 4, 2)`` relative to the observer, edges
    ``edges``), ``inf`` for a miss: :func:`ray_cast`'s formula, broadcast."""
    denom = d[..., 0] * edges[..., 1] - d[..., 1] * edges[..., 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (rel[..., 0] * edges[..., 1] - rel[..., 1] * edges[..., 0]) / denom
        u = (rel[..., 0] * d[..., 1] - rel[..., 1] * d[..., 0]) / denom
    valid = (np.abs(denom) > 1e-12) & (t > 0) & (u >= 0) & (u <= 1)
    return np.where(valid, t, np.inf).min(axis=-1)


def hidden_fraction_shapely(
    origin: np.ndarray, target: np.ndarray, blockers: list[np.ndarray]
) -> float:
    """:func:`hidden_fraction` by polygon clipping: exact for any boxes, overlapping ones
    included (what :func:`hidden_fraction` falls back to when a blocker overlaps the target).

    Along each ray the shadow of a convex box is a tail of the ray, so the visible part of
    the target (the target less the union of the shadows) covers exactly the bearings at
    which the target is the first thing the ray meets; the fraction is one less the measure
    of those bearings over the target's extent. 0 when the observer is inside the target.
    Blockers outside the target's bearings or farther than its far corner are dropped, all
    at once, before any shadow is built."""
    origin = np.asarray(origin, float)
    target = np.asarray(target, float)
    if _inside(origin, target):
        return 0.0
    centre = target.mean(axis=0) - origin
    base = float(np.arctan2(centre[1], centre[0]))
    bearing = _angles(origin, target, base)
    low, high = float(bearing.min()), float(bearing.max())
    reach = float(np.hypot(*(target - origin).T).max())
    if not blockers:
        return 0.0
    boxes = np.asarray(blockers, float).reshape(-1, 4, 2)
    rel = boxes - origin
    b = wrap_angle(np.arctan2(rel[..., 1], rel[..., 0]) - base)
    # the distance to the box itself, not to its nearest corner: a shadow as long as
    # ``scale`` times the corners' distances must pass the target on every ray, also on one
    # that meets a long face much nearer than the corners
    near = shapely.distance(shapely.points(origin), shapely.polygons(boxes))
    wraps = b.max(axis=1) - b.min(axis=1) >= np.pi  # behind the observer, across +-pi
    overlaps = ~wraps & (b.max(axis=1) > low) & (b.min(axis=1) < high) & (near < reach)
    shadows = [
        shadow(origin, boxes[i], 2.0 * reach / max(float(near[i]), 1e-6) + 1.0)
        for i in np.flatnonzero(overlaps)
        if not _inside(origin, boxes[i])  # the observer inside another box sees nothing
    ]
    if not shadows:
        return 0.0
    seen = shapely.polygons(target).difference(shapely.union_all(shadows))
    parts = [g for g in getattr(seen, "geoms", [seen]) if not g.is_empty and g.area > 1e-12]
    spans = sorted(
        (float(a.min()), float(a.max()))
        for a in (_angles(origin, np.asarray(g.exterior.coords), base) for g in parts)
    )
    visible, end = 0.0, -np.inf
    for lo, hi in spans:  # the measure of the union of the bearing intervals
        lo = max(lo, end)
        if hi > lo:
            visible += hi - lo
            end = hi
    return float(np.clip(1.0 - visible / (high - low), 0.0, 1.0))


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
