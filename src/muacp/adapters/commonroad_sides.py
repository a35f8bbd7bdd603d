"""The lanes beside a curved CommonRoad road
(:func:`muacp.adapters.commonroad_roads.curved_road_of`): lanes of the road's direction that
run beside the carriageway for a while (on-ramps' acceleration lanes, auxiliary lanes, lanes
added or dropped; :func:`_side_lanes`) and the oncoming lanes beside it on its left
(:func:`_two_way`). Each is read where a lanelet's centre line runs within
:data:`SIDE_TOLERANCE` of a lane's centre, heading along (or against) the road, as stretches
of one lane that may end and begin again."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from muacp.adapters.lanelet_widths import carriageway_widths, own_widths, side_width
from muacp.models.curvilinear import RoadPath
from muacp.models.road import MAX_LANES, LaneEnd, LaneStart, Road

SIDE_STEP = 1.0
"""Spacing of the centre-line points that find lanes beside a curved road [m]."""
SIDE_TOLERANCE = 0.25
"""How near a lane's centre, as a share of the lane width, a lanelet's centre line must run
to count as that lane beside a curved road [-]."""
SIDE_ANGLE = 0.15
"""Most a lanelet beside the road may turn from it to count as one of its lanes [rad]."""
SIDE_GAP = 5.0
"""Longest gap along a lane beside the road that still counts as one lane [m]."""
SIDE_MARGIN = 1.0
"""A lane beside the road that reaches within this of the road's ends is there all along [m]."""
MAX_SIDE = 2
"""Most lanes taken beside the carriageway, on each side [-]."""


def _decimate(points: np.ndarray, step: float) -> np.ndarray:
    """A polyline resampled (linearly) at most ``step`` apart, its ends kept."""
    arc = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(points, axis=0).T))])
    keep = arc > np.concatenate([[-1.0], arc[:-1]]) + 1e-6  # drop repeated vertices
    points, arc = points[keep], arc[keep]
    k = max(1, math.ceil(arc[-1] / step))
    s = np.linspace(0.0, arc[-1], k + 1)
    return np.column_stack([np.interp(s, arc, points[:, 0]), np.interp(s, arc, points[:, 1])])


def _refuse_left_hand(sections: list[list[Any]]) -> None:
    """Refuse oncoming lanes on the right of the carriageway ``sections`` (left-hand
    traffic), as :func:`road_of` does.

    :raises ValueError: naming the oncoming lanelet
    """
    for lanes in sections:
        if lanes[0].adj_right is not None and lanes[0].adj_right_same_direction is False:
            raise ValueError(
                f"lanelet {lanes[0].adj_right}: oncoming lanes on the right of the road "
                "(left-hand traffic) are not supported"
            )


def _two_way(
    network: Any, road: Road, sections: list[list[Any]], left: bool, tolerance: float
) -> tuple[Road, list[tuple[int, list[tuple[float, float]], list[int]]], str]:
    """``road`` with the oncoming lanes beside the carriageway ``sections`` on its left
    (:func:`_oncoming_lanes`); ``(lane, stretches, lanelet ids)`` of each; and why they were
    left out ("" when they were not, or when there are none): ``left``, lanes of the road's
    direction beside it on its left, where they would lie, or any reason
    :func:`_oncoming_lanes` or ``Road`` give."""
    seeds = _oncoming_seeds(network, sections)
    if not seeds:
        return road, [], ""
    if left:
        return road, [], "lanes of the road's direction beside it on its left, where they would lie"
    try:
        oncoming = _oncoming_lanes(network, road, seeds, tolerance)
        two_way = _with_oncoming(road, oncoming)
    except ValueError as exc:
        return road, [], str(exc)
    read = [(road.lanes + k, pieces, sorted(ids)) for k, (_, pieces, ids) in enumerate(oncoming)]
    return two_way, read, ""


def _oncoming_seeds(network: Any, sections: list[list[Any]]) -> set[int]:
    """The lanelets that CommonRoad's neighbours put beside the carriageway's leftmost
    lanelets on their left, of the other direction (``adj_left`` with
    ``adj_left_same_direction`` false): the ids of the innermost oncoming lane's lanelets,
    empty when there are none."""
    seeds: set[int] = set()
    for lanes in sections:
        lanelet = lanes[-1]
        if lanelet.adj_left is not None and lanelet.adj_left_same_direction is False:
            seeds.add(int(lanelet.adj_left))
    return seeds


def _centre_poses(line: Any, lanelet: Any) -> np.ndarray:
    """``(s, d, phi)`` in the road frame of ``lanelet``'s centre line, every
    :data:`SIDE_STEP` m and at both its ends, ``phi`` its own heading there."""
    c = np.asarray(lanelet.center_vertices, float)
    if len(c) < 2 or not np.all(np.isfinite(c)):
        return np.empty((0, 3))
    c = _decimate(c, SIDE_STEP)
    d = np.diff(c, axis=0)
    heading = np.arctan2(d[:, 1], d[:, 0])
    return line.to_frenet(np.column_stack([c, np.append(heading, heading[-1])]))


def _oncoming_lanes(
    network: Any, road: Road, seeds: set[int], tolerance: float
) -> list[tuple[float, list[tuple[float, float]], set[int]]]:
    """The oncoming lanes beside ``road`` on its left, inward out: ``(width, stretches,
    lanelet ids)``. The innermost holds the lanelets ``seeds`` and those that follow them
    (successors and predecessors, in either direction) while they run beside the road: the
    stretches, ``(low, high)`` along ``s`` [m], where a lanelet's centre lies within
    :data:`SIDE_TOLERANCE` of that lane's width of its centre, heading against the road
    (within :data:`SIDE_ANGLE`); gaps of up to :data:`SIDE_GAP` are closed, stretches
    shorter than that dropped. The next lane out holds their same-direction ``adj_right``
    neighbours, and so on. A lane there all along is as wide as a carriageway lane (the
    mean of its lanelets' vertex widths, which must stay within ``2 * tolerance``), one
    that begins or ends as a lane beside the road (their median).

    :raises ValueError: a lane whose width varies along the road, or ``seeds`` that do not
        run beside it, naming the lanelets
    """
    line = road.line
    inner = road.width
    out: list[tuple[float, list[tuple[float, float]], set[int]]] = []
    ids = set(seeds)
    while ids and road.lanes + len(out) < MAX_LANES:
        guess = side_width(network, ids)
        centre = inner + 0.5 * guess
        queue, seen, lane, hits = sorted(ids), set(ids), set(), []
        while queue:
            lanelet = network.find_lanelet_by_id(queue.pop())
            z = _centre_poses(line, lanelet)
            against = np.abs(np.remainder(z[:, 2], 2 * np.pi) - np.pi) < SIDE_ANGLE
            near = np.abs(z[:, 1] - centre) <= SIDE_TOLERANCE * guess
            on = against & near & (z[:, 0] >= 0.0) & (z[:, 0] <= line.length)
            if not np.any(on):
                continue
            lane.add(lanelet.lanelet_id)
            hits.append(z[on, 0])
            for i in (*lanelet.successor, *lanelet.predecessor):
                if i not in seen:
                    seen.add(i)
                    queue.append(i)
        s = np.sort(np.concatenate(hits)) if hits else np.empty(0)
        pieces = [
            (float(p[0]), float(p[-1]))
            for p in np.split(s, np.flatnonzero(np.diff(s) > SIDE_GAP) + 1)
            if p.size and p[-1] - p[0] >= SIDE_GAP
        ]
        if not pieces and not out:
            raise ValueError(f"lanelets {sorted(seeds)}: do not run beside the road")
        if not pieces:
            break
        whole = (
            len(pieces) == 1
            and pieces[0][0] <= SIDE_MARGIN
            and pieces[0][1] >= line.length - SIDE_MARGIN
        )
        if whole:
            lanelets = [[network.find_lanelet_by_id(i)] for i in sorted(lane)]
            width = carriageway_widths(lanelets, tolerance)[0][0]
        else:
            width = side_width(network, lane)
        out.append((width, pieces, lane))
        inner += width
        ids = set()
        for i in sorted(lane):
            lanelet = network.find_lanelet_by_id(i)
            if lanelet.adj_right is not None and lanelet.adj_right_same_direction:
                ids.add(int(lanelet.adj_right))
        ids -= {i for _, _, done in out for i in done}
    return out


def _with_oncoming(
    road: Road, oncoming: list[tuple[float, list[tuple[float, float]], set[int]]]
) -> Road:
    """``road`` with ``oncoming`` (:func:`_oncoming_lanes`) on top: a lane with stretches
    begins at each one's ``high`` end (its traffic comes from larger ``s``) and ends at its
    ``low`` one, unless that lies within :data:`SIDE_MARGIN` of the road's ends.

    :raises ValueError: a road muacp cannot build of them (``Road``'s own message)
    """
    if not oncoming:
        return road
    length = road.line.length
    starts, ends = list(road.lane_starts), list(road.lane_ends)
    for k, (_, pieces, _) in enumerate(oncoming):
        lane = road.lanes + k
        for low, high in pieces:
            if high < length - SIDE_MARGIN:
                starts.append(LaneStart(lane=lane, at=round(high, 3)))
            if low > SIDE_MARGIN:
                ends.append(LaneEnd(lane=lane, at=round(low, 3)))
    widths = [road.width_of(k) for k in range(road.lanes)] + [w for w, _, _ in oncoming]
    own = own_widths(widths)
    return Road(
        lanes=len(widths),
        lane_width=road.lane_width if own is not None else round(float(np.mean(widths)), 4),
        oncoming_lanes=len(oncoming),
        path=road.path,
        lane_starts=tuple(starts),
        lane_ends=tuple(ends),
        lane_widths=own,
    )


def _side_lanes(
    network: Any,
    path: RoadPath,
    lanes: int,
    grid: tuple[float, float],
    tolerance: float,
    taken: set[int],
    start: float,
) -> list[tuple[int, float, float, set[int]]]:
    """Lanes that run beside the carriageway for a while, on-ramps' acceleration lanes and
    lanes added or dropped: ``(slot, begin, end, lanelet ids)``, ``slot`` the lane's place
    counted from the carriageway's rightmost lane (``-1`` just right of it, ``lanes`` just
    left of it), ``begin`` to ``end`` [m] along the reference line the stretch where a
    lanelet not on the carriageway has its centre within ``tolerance`` of that lane's
    centre, heading along the road (within :data:`SIDE_ANGLE`). Slots are taken outward
    from the carriageway while one is found. Where one slot holds several stretches (an
    auxiliary lane from one junction to the next, then again), each that reaches past
    ``start`` [m] (the ego's) is a stretch of one lane that ends and begins again; the
    stretches wholly behind the ego are left out.
    ``grid``: the carriageway's width and the width of the slots beside it [m].
    """
    line = path.line
    span, width = grid
    found: dict[int, list[tuple[np.ndarray, int]]] = {}
    for lanelet in network.lanelets:
        if lanelet.lanelet_id in taken:
            continue
        c = np.asarray(lanelet.center_vertices, float)
        if len(c) < 2 or not np.all(np.isfinite(c)):
            continue
        c = _decimate(c, SIDE_STEP)
        d = np.diff(c, axis=0)
        z = line.to_frenet(np.column_stack([c[:-1], np.arctan2(d[:, 1], d[:, 0])]))
        along = np.abs(np.remainder(z[:, 2] + np.pi, 2 * np.pi) - np.pi) < SIDE_ANGLE
        along &= (z[:, 0] >= 0.0) & (z[:, 0] <= line.length)
        d = np.where(z[:, 1] > span, z[:, 1] - span + lanes * width, z[:, 1])  # on the grid
        slot = np.floor(d / width).astype(int)
        near = np.abs(d - (slot + 0.5) * width) <= tolerance
        outside = (slot < 0) | (slot >= lanes)
        for k in np.unique(slot[along & near & outside]):
            pick = along & near & (slot == k)
            found.setdefault(int(k), []).append((z[pick, 0], lanelet.lanelet_id))
    out = []
    for slots in (range(-1, -MAX_SIDE - 1, -1), range(lanes, lanes + MAX_SIDE)):
        for k in slots:
            if k not in found:
                break
            s = np.sort(np.concatenate([arc for arc, _ in found[k]]))
            pieces = np.split(s, np.flatnonzero(np.diff(s) > SIDE_GAP) + 1)
            ahead = [p for p in pieces if p[-1] > start]
            if not ahead:
                break  # only behind the ego: nothing it will meet
            for piece in ahead:  # one lane, road on each stretch
                inside = [(arc >= piece[0]) & (arc <= piece[-1]) for arc, _ in found[k]]
                ids = {i for (_, i), hit in zip(found[k], inside, strict=True) if np.any(hit)}
                out.append((k, float(piece[0]), float(piece[-1]), ids))
    return sorted(out)
