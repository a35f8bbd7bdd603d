"""Occlusion: how much of a target the other vehicles hide from an observer, for the
coupled confidence model of :mod:`muacp.uncertainty.perception`. A target's hidden fraction
is the share of its outline's angular extent, seen from the observer, that nearer bodies'
shadows cover (:func:`hidden_fraction`, all pairs at once in :func:`hidden_fractions`;
:func:`hidden_fraction_shapely` is the exact polygon reference)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import shapely

from muacp.models.footprint import corners_of
from muacp.models.frames import wrap_angle
from muacp.models.vehicle import VehicleGeometry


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
    ``edges``), ``inf`` for a miss: :func:`muacp.uncertainty.perception.ray_cast`'s
    formula, broadcast."""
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
