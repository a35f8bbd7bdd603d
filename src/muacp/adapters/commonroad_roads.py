"""A CommonRoad lanelet network as a muacp road (extra ``muacp[commonroad]``), for
:mod:`muacp.adapters.commonroad_import`: a straight multi-lane road (:func:`road_of`) or,
when the network is not straight, a curved one along the lanes beside the first ego's start
(:func:`curved_road_of`), with the oncoming lanes beside it on its left, each with the frame
that maps CommonRoad's positions to muacp's."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from muacp.adapters.commonroad_sides import (
    SIDE_MARGIN,
    SIDE_TOLERANCE,
    _decimate,
    _refuse_left_hand,
    _side_lanes,
    _two_way,
)
from muacp.adapters.lanelet_widths import (
    MIN_WIDTH,
    carriageway_widths,
    lane_groups,
    own_widths,
    side_width,
)
from muacp.models.curvilinear import RoadPath
from muacp.models.road import LaneEnd, LaneStart, Road

PATH_SMOOTHING = 0.05
"""How far (RMS) a curved road's reference line may pass from the lanelets' edge [m]: irons
out the kinks where lanelets meet."""


CROSSING_ANGLE = 0.5
"""A lanelet inside the road at more than this to it crosses it [rad]."""


CROSSING_STEP = 0.5
"""Spacing at which a lanelet's centre line is looked at for crossing the road [m]."""


PATH_STEP = 5.0
"""Spacing of the points a curved road's reference line is drawn through [m] (the lanelets'
own vertices, a metre or less apart, carry survey noise a spline would turn into curvature)."""


@dataclass(frozen=True)
class RoadFrame2D:
    """muacp's road frame in CommonRoad's (both right-handed).

    :param origin: muacp's origin in CommonRoad coordinates [m]
    :param theta: direction of muacp's ``+x`` [rad]
    """

    origin: tuple[float, float]
    theta: float

    def to_muacp(self, position: Any, orientation: float) -> tuple[float, float, float]:
        """muacp ``x, y, phi`` of a CommonRoad position and orientation."""
        e = np.array([math.cos(self.theta), math.sin(self.theta)])
        n = np.array([-e[1], e[0]])
        d = np.asarray(position, float) - np.asarray(self.origin)
        return float(d @ e), float(d @ n), float(orientation) - self.theta


def _direction(lanelet: Any) -> np.ndarray:
    c = np.asarray(lanelet.center_vertices, float)
    for side in ("left_vertices", "right_vertices", "center_vertices"):
        if not np.isfinite(np.asarray(getattr(lanelet, side), float)).all():
            raise ValueError(f"lanelet {lanelet.lanelet_id}: {side} are not finite numbers")
    d = c[-1] - c[0]
    norm = float(np.hypot(*d))
    if norm < 1e-6:
        raise ValueError(f"lanelet {lanelet.lanelet_id}: has no length")
    return d / norm


def road_of(network: Any, tolerance: float = 0.2) -> tuple[Road, RoadFrame2D]:
    """muacp's road and frame of a straight CommonRoad lanelet network (module docstring).

    :raises ValueError: naming the lanelet or the property that makes it no straight road
    """
    lanelets = list(network.lanelets)
    if not lanelets:
        raise ValueError("lanelets: the file has no lanelet")
    e = _direction(lanelets[0])
    n = np.array([-e[1], e[0]])
    a = np.asarray(lanelets[0].center_vertices, float)[0]
    rows = []  # (lateral offset of the centre, direction, width)
    for lanelet in lanelets:
        c = np.asarray(lanelet.center_vertices, float)
        d = _direction(lanelet)
        lateral = (c - a) @ n
        if np.ptp(lateral) > tolerance:
            raise ValueError(
                f"lanelet {lanelet.lanelet_id}: not straight along the road (lateral spread "
                f"{np.ptp(lateral):.2f} m)"
            )
        if abs(abs(float(d @ e)) - 1.0) > 1e-3:
            raise ValueError(f"lanelet {lanelet.lanelet_id}: not parallel to the road")
        width = float(np.median(np.hypot(*(lanelet.left_vertices - lanelet.right_vertices).T)))
        if not width > MIN_WIDTH:
            raise ValueError(
                f"lanelet {lanelet.lanelet_id}: {width:g} m wide, a lane is wider than "
                f"{MIN_WIDTH:g} m"
            )
        rows.append((float(lateral.mean()), 1 if d @ e > 0 else -1, width))
    groups = lane_groups(rows, tolerance)
    widths = []
    for group in groups:  # a lane's width: the median of its lanelets' (constant along it)
        width = float(np.median([w for _, _, w in group]))
        if any(abs(w - width) > tolerance for _, _, w in group):
            raise ValueError(f"lanelets: one lane's lanelets are not all {width:.2f} m wide")
        widths.append(width)
    centres = [float(np.mean([o for o, _, _ in group])) for group in groups]
    for k in range(len(groups) - 1):
        gap = centres[k + 1] - centres[k] - 0.5 * (widths[k] + widths[k + 1])
        if gap > 0.5 * min(widths[k], widths[k + 1]):
            raise ValueError("lanelets: a lane is missing between the outer ones")
        if abs(gap) > tolerance:
            raise ValueError("lanelets: centre lines are not whole lane widths apart")
    dirs = []
    for k, group in enumerate(groups):
        if len({d for _, d, _ in group}) > 1:
            raise ValueError(f"lanelets: lane {k} carries both directions")
        dirs.append(group[0][1])
    lanes = len(groups)
    if dirs[0] < 0:
        raise ValueError(
            "lanelets: oncoming lanes on the right of the road (left-hand traffic) are not "
            "supported"
        )
    if dirs != sorted(dirs, reverse=True):
        raise ValueError("lanelets: the directions alternate across the road")
    low = min(o for o, _, _ in rows)
    origin = a + (low - widths[0] / 2) * n
    nominal = float(np.median([w for _, _, w in rows]))
    road = Road(
        lanes=lanes,
        lane_width=nominal,
        oncoming_lanes=sum(d < 0 for d in dirs),
        lane_widths=own_widths(widths),
    )
    return road, RoadFrame2D((float(origin[0]), float(origin[1])), math.atan2(e[1], e[0]))


@dataclass(frozen=True)
class CurvedFrame:
    """muacp's curvilinear road frame in CommonRoad's: ``s`` along the reference line (the
    right edge of the rightmost lane), ``d`` to its left."""

    road: Road

    def to_muacp(self, position: Any, orientation: float) -> tuple[float, float, float]:
        """muacp ``s, d, phi`` of a CommonRoad position and orientation."""
        p = np.asarray(position, float)
        z = self.road.to_frenet(np.array([p[0], p[1], float(orientation)]))
        return float(z[0]), float(z[1]), float(z[2])


def _section(network: Any, lanelet: Any) -> list[Any]:
    """The same-direction lanelets beside ``lanelet``, right to left."""
    while lanelet.adj_right is not None and lanelet.adj_right_same_direction:
        lanelet = network.find_lanelet_by_id(lanelet.adj_right)
    lanes = [lanelet]
    while lanelet.adj_left is not None and lanelet.adj_left_same_direction:
        lanelet = network.find_lanelet_by_id(lanelet.adj_left)
        lanes.append(lanelet)
        if len(lanes) > 64:
            raise ValueError(f"lanelet {lanelet.lanelet_id}: its neighbours form a loop")
    return lanes


def _heading_change(lanelet: Any, before: Any) -> float:
    """How much ``lanelet`` turns away from the end of ``before`` [rad]."""
    a = np.asarray(before.center_vertices, float)
    b = np.asarray(lanelet.center_vertices, float)
    ta, tb = a[-1] - a[-2], b[-1] - b[0]
    return abs(math.remainder(math.atan2(tb[1], tb[0]) - math.atan2(ta[1], ta[0]), 2 * math.pi))


def _follow(network: Any, lanes: list[Any], forward: bool) -> list[list[Any]]:
    """The sections after (``forward``) or before ``lanes`` as long as every lane goes on:
    at a split the straightest branch; lanes that begin beside them (ramps) are not
    taken."""
    out: list[list[Any]] = []
    current = lanes
    while len(out) < 10000:
        nxt = []
        for lane in current:
            ids = lane.successor if forward else lane.predecessor
            if not ids:
                return out
            options = [network.find_lanelet_by_id(i) for i in ids]
            if forward:
                nxt.append(min(options, key=lambda o, b=lane: _heading_change(o, b)))
            else:
                nxt.append(min(options, key=lambda o, b=lane: _heading_change(b, o)))
        if len({id(n) for n in nxt}) != len(nxt):
            return out  # two lanes merge into one: the carriageway ends here
        out.append(nxt)
        current = nxt
    raise ValueError("lanelets: the successors form a loop")


def curved_road_of(
    network: Any, start: Any, tolerance: float = 0.6
) -> tuple[Road, CurvedFrame, dict[str, Any]]:
    """muacp's curved road of the carriageway through the CommonRoad position ``start``
    (module docstring): the same-direction lanes beside the lanelet there, followed along
    their successors and predecessors while every lane goes on; its reference line the
    right edge of the rightmost lane (resampled every :data:`PATH_STEP` m), each lane's
    width the mean of its lanelets' widths (``lane_width`` the mean of the carriageway's).
    The oncoming lanes beside it on its left are its top ``oncoming_lanes`` (:func:`_two_way`).
    Returns the road, its frame and what was read (the lanelet ids per lane, the widths'
    range, the road's length, the lanes beside it, the oncoming lanes, why they were left out).

    :raises ValueError: no lanelet at ``start``, a lane whose width varies along the road by
        more than ``2 * tolerance`` [m], oncoming lanes on the right of the carriageway
        (left-hand traffic), or a frame the bends fold
    """
    found = network.find_lanelet_by_position([np.asarray(start, float)])[0]
    if not found:
        raise ValueError(f"lanelets: no lanelet under the ego's start {tuple(start)}")
    first = network.find_lanelet_by_id(found[0])
    section = _section(network, first)
    sections = [*_follow(network, section, False)[::-1], section, *_follow(network, section, True)]
    _refuse_left_hand(sections)
    carriageway, every = carriageway_widths(sections, tolerance)
    edge = np.vstack([np.asarray(lanes[0].right_vertices, float) for lanes in sections])
    width = round(float(np.mean(every)), 4)
    points = np.round(_decimate(edge, PATH_STEP), 6)
    pairs = tuple((float(x), float(y)) for x, y in points)
    path = RoadPath(points=pairs, smoothing=PATH_SMOOTHING)
    taken = {lane.lanelet_id for lanes in sections for lane in lanes}
    ego_s = float(path.line.to_frenet(np.array([*np.asarray(start, float), 0.0]))[0])
    grid = (float(sum(carriageway)), width)
    side = _side_lanes(network, path, len(section), grid, SIDE_TOLERANCE * width, taken, ego_s)
    stretches: dict[int, set[int]] = {}  # slot -> the lanelets of all its stretches
    for slot, _, _, ids in side:
        stretches.setdefault(slot, set()).update(ids)
    beside = {slot: side_width(network, ids) for slot, ids in stretches.items()}
    right = sum(1 for slot in beside if slot < 0)
    if right:  # the reference line moves out to the right edge of the lanes beside
        line = path.line
        shift = sum(w for slot, w in beside.items() if slot < 0)
        arc = np.linspace(0.0, line.length, max(2, math.ceil(line.length / PATH_STEP) + 1))
        shifted = line.to_world(np.column_stack([arc, np.full_like(arc, -shift), 0 * arc]))
        pairs = tuple((float(x), float(y)) for x, y in np.round(shifted[:, :2], 6))
        path = RoadPath(points=pairs, smoothing=PATH_SMOOTHING)
    starts, ends = [], []
    for slot, begin, end, ids in side:
        lane = slot + right
        taken |= ids
        if begin > SIDE_MARGIN:
            starts.append(LaneStart(lane=lane, at=round(begin, 3)))
        if end < path.line.length - SIDE_MARGIN:
            ends.append(LaneEnd(lane=lane, at=round(end, 3)))
    slots = sorted(beside)
    widths = (
        [beside[k] for k in slots if k < 0] + carriageway + [beside[k] for k in slots if k >= 0]
    )
    own = own_widths(widths)
    road = Road(
        lanes=len(section) + len(beside),
        lane_width=width if own is not None else round(float(np.mean(widths)), 4),
        path=path,
        lane_starts=tuple(starts),
        lane_ends=tuple(ends),
        lane_widths=own,
    )
    left = any(slot >= len(section) for slot in beside)
    road, oncoming, left_out = _two_way(network, road, sections, left, tolerance)
    _refuse_crossings(network, road, taken)  # oncoming lanelets too: one may turn across
    read = {
        "lanelets": [[lane.lanelet_id for lane in lanes] for lanes in sections],
        "widths": (float(every.min()), float(every.max())),
        "lane_widths": (*widths, *(road.width_of(lane) for lane, _, _ in oncoming)),
        "length": float(path.line.length),
        "side": [(slot + right, begin, end, sorted(ids)) for slot, begin, end, ids in side],
        "oncoming": oncoming,
        "oncoming_left_out": left_out,
    }
    return road, CurvedFrame(road), read


def _refuse_crossings(network: Any, road: Road, taken: set[int]) -> None:
    """Refuse a network with a lanelet that crosses the road: a lanelet not on the road whose
    centre line runs inside its carriageway (``0 < d <`` the centre line, within its length)
    at more than :data:`CROSSING_ANGLE` to it, a junction or an intersection. Ramps that
    join or leave beside the road are not inside it, nor are side roads that join only the
    oncoming lanes.

    :raises ValueError: naming the lanelet
    """
    line = road.line
    top = road.carriageway(1)[1]
    for lanelet in network.lanelets:
        if lanelet.lanelet_id in taken:
            continue
        c = np.asarray(lanelet.center_vertices, float)
        if len(c) < 2 or not np.all(np.isfinite(c)):
            continue
        c = _decimate(c, CROSSING_STEP)  # a lane is crossed between two far vertices too
        d = np.diff(c, axis=0)
        pose = np.column_stack([c[:-1], np.arctan2(d[:, 1], d[:, 0])])
        z = line.to_frenet(pose)
        inside = (z[:, 1] > 0.0) & (z[:, 1] < top) & (z[:, 0] > 0.0)
        inside &= z[:, 0] < line.length
        angle = np.abs(np.remainder(z[:, 2] + np.pi / 2, np.pi) - np.pi / 2)  # either way
        if np.any(inside & (angle > CROSSING_ANGLE)):
            raise ValueError(
                f"lanelet {lanelet.lanelet_id}: crosses the road (a junction or an "
                "intersection); muacp drives highway-like roads only"
            )
