"""Ground-truth checks of an episode (SPEC section 7): exact footprints and their
distances (Shapely, in the world frame also on a curved road), solid-line crossings, road
departures and the in-target-lane test (in the road's frame, lanes being straight there);
:mod:`muacp.experiments.measures.metrics` defines what each one means for a run.
"""

from __future__ import annotations

from itertools import combinations

import numpy as np
import shapely

from muacp.models.footprint import corners, corners_of
from muacp.models.frames import wrap_angle
from muacp.models.road import Road
from muacp.simulation.simulator import Episode

LANE_TOLERANCE = 0.5
"""Largest lateral offset from the target lane centre that counts as in the lane [m]."""
HEADING_TOLERANCE = 0.05
"""Largest heading error that counts as aligned with the lane [rad]."""
ROAD_TOLERANCE = 0.05
"""How far a corner may lie beyond a road edge before it counts as a departure [m]."""


def footprint_polygons(
    states: np.ndarray, lengths: np.ndarray, widths: np.ndarray, road: Road | None = None
) -> np.ndarray:
    """Polygons ``(T, V)`` of all vehicles at all steps from road-frame states ``(T, V, 4)``,
    in the world: on a curved ``road`` the states are mapped there first
    (:meth:`~muacp.models.road.Road.to_world`), so distances are exact world distances."""
    if road is not None and road.curved:
        states = road.to_world(states)
    t, v = states.shape[:2]
    pts = np.stack([corners_of(states[:, k], lengths[k], widths[k]) for k in range(v)], axis=1)
    return shapely.polygons(pts.reshape(t, v, 4, 2))


def pair_distances(polys: np.ndarray) -> np.ndarray:
    """Distances ``(T, P)`` between every pair of vehicles at every step."""
    pairs = list(combinations(range(polys.shape[1]), 2))
    if not pairs:
        return np.full((polys.shape[0], 0), np.inf)
    return np.stack([shapely.distance(polys[:, i], polys[:, j]) for i, j in pairs], axis=1)


def traffic_distances(episode: Episode, fleet: np.ndarray) -> np.ndarray:
    """Distances ``(T+1, V * M)`` between every fleet vehicle (polygons ``fleet (T+1, V)``)
    and every traffic vehicle."""
    ids = episode.traffic_ids
    if not ids:
        return np.zeros((len(episode.records) + 1, 0))
    traffic = footprint_polygons(
        episode.traffic_states(),
        np.array([episode.traffic_geometry[i].length for i in ids]),
        np.array([episode.traffic_geometry[i].width for i in ids]),
        episode.scenario.road,
    )
    return np.stack(
        [
            shapely.distance(fleet[:, k], traffic[:, m])
            for k in range(fleet.shape[1])
            for m in range(traffic.shape[1])
        ],
        axis=1,
    )


def line_crossings(episode: Episode) -> int:
    """Vehicle-steps with a corner on the wrong side of the solid centre line."""
    road = episode.scenario.road
    line = road.centre_line
    if line is None:
        return 0
    states = episode.states()
    count = 0
    for k, spec in enumerate(episode.scenario.vehicles):
        direction = road.direction(spec.lane)
        for z in states[:, k]:
            ys = corners(z[0], z[1], z[2], spec.geometry.length, spec.geometry.width)[:, 1]
            count += bool(np.any(ys > line) if direction > 0 else np.any(ys < line))
    return count


def road_departures(episode: Episode) -> int:
    """Vehicle-steps with a corner more than ``ROAD_TOLERANCE`` beyond the outer edges, or
    inside a lane past its end or before its start (``road.lane_ends``,
    ``road.lane_starts``) by more than that."""
    road = episode.scenario.road
    low, high = -ROAD_TOLERANCE, road.width + ROAD_TOLERANCE
    states = episode.states()
    count = 0
    for k, spec in enumerate(episode.scenario.vehicles):
        pts = corners_of(states[:, k], spec.geometry.length, spec.geometry.width)
        ys = pts[..., 1]
        off = np.any((ys < low) | (ys > high), axis=1)
        for lane, x_low, x_high in road.closed_spans():
            xs = pts[..., 0]
            beyond = (xs > x_low + ROAD_TOLERANCE) & (xs < x_high - ROAD_TOLERANCE)
            inside = (ys > road.edge(lane) + ROAD_TOLERANCE) & (
                ys < road.edge(lane + 1) - ROAD_TOLERANCE
            )
            off |= np.any(beyond & inside, axis=1)
        count += int(np.sum(off))
    return count


def in_target_lane(episode: Episode) -> np.ndarray:
    """``(T+1, V)`` booleans: vehicle in its target lane, aligned with it."""
    sc = episode.scenario
    states = episode.states()
    out = np.zeros(states.shape[:2], dtype=bool)
    for k, spec in enumerate(sc.vehicles):
        lane = sc.target_lane(spec)
        dy = np.abs(states[:, k, 1] - sc.road.lane_centre(lane))
        dphi = np.abs(wrap_angle(states[:, k, 2] - sc.road.heading(lane)))
        out[:, k] = (dy <= LANE_TOLERANCE) & (dphi <= HEADING_TOLERANCE)
    return out


def first_true(flags: np.ndarray) -> int | None:
    """Index of the first True, or None."""
    idx = np.flatnonzero(flags)
    return int(idx[0]) if idx.size else None


def first_contacts(distances: np.ndarray) -> list[tuple[int, int]]:
    """``(pair, step)`` of the first contact (distance ``<= 0``) of every column of
    ``distances`` ``(T, P)`` that ever touches."""
    touched = distances <= 0.0
    return [(int(p), int(np.argmax(touched[:, p]))) for p in np.flatnonzero(touched.any(axis=0))]


def closing_speeds(z_a: np.ndarray, z_b: np.ndarray) -> tuple[float, float]:
    """How fast each of two vehicles ``[x, y, phi, v]`` moves towards the other's centre
    [m/s]: the projection of its velocity on the unit vector to the other."""
    d = np.asarray(z_b[:2], float) - np.asarray(z_a[:2], float)
    norm = float(np.hypot(*d))
    if norm == 0.0:
        return 0.0, 0.0
    u = d / norm
    va = z_a[3] * np.array([np.cos(z_a[2]), np.sin(z_a[2])])
    vb = z_b[3] * np.array([np.cos(z_b[2]), np.sin(z_b[2])])
    return float(va @ u), float(-(vb @ u))


def min_time_to_collision(
    fleet: np.ndarray, fleet_sizes: np.ndarray, others: np.ndarray, other_sizes: np.ndarray
) -> float | None:
    """Smallest longitudinal time to collision [s] between a fleet vehicle and another
    vehicle over an episode: at every step, for every pair whose bodies overlap laterally
    (``|dy| < (w_a + w_b) / 2``) and close in on each other along ``x``, the bumper gap
    over the closing speed. None when no pair ever closes in.

    :param fleet: ``(T, V, 4)`` states; ``fleet_sizes`` ``(V, 2)`` lengths and widths
    :param others: ``(T, M, 4)``; ``other_sizes`` ``(M, 2)``
    """
    if fleet.shape[1] == 0 or others.shape[1] == 0:
        return None
    dx = others[:, None, :, 0] - fleet[:, :, None, 0]  # (T, V, M), other ahead when > 0
    dy = np.abs(others[:, None, :, 1] - fleet[:, :, None, 1])
    vx_f = fleet[:, :, None, 3] * np.cos(fleet[:, :, None, 2])
    vx_o = others[:, None, :, 3] * np.cos(others[:, None, :, 2])
    lateral = dy < 0.5 * (fleet_sizes[None, :, None, 1] + other_sizes[None, None, :, 1])
    gap = np.abs(dx) - 0.5 * (fleet_sizes[None, :, None, 0] + other_sizes[None, None, :, 0])
    closing = np.sign(dx) * (vx_f - vx_o)  # the one behind faster than the one ahead
    ok = lateral & (gap > 0.0) & (closing > 1e-6)
    if not ok.any():
        return None
    return float(np.min(gap[ok] / closing[ok]))
