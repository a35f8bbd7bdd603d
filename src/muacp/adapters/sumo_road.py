"""muacp's road of a SUMO network (``.net.xml``, read with sumolib; extra ``muacp[sumo]``).

The road is the edge ``sumo.edge`` and its successors (:func:`network_road`). Its lanes are
SUMO's lanes that carry passenger cars, the rightmost first: on the first edge lane ``i``
is the ``i``-th lane from the right (SUMO lane index ``i`` in right-hand traffic; in a
left-hand network, ``lefthand="true"``, SUMO counts from the left, :func:`rank`) unless a
lane begins further on to their right. From one edge to the next every lane follows its
connections:

* the next edge is the one most of the road's lanes connect to (the straightest of a tie);
* lanes that go on must stay side by side, with the same index shift (a ramp's lane that
  begins on the right shifts them all by one);
* a lane without a connection there ends at the end of its edge (an on-ramp's acceleration
  lane, a lane drop) and becomes a :class:`~muacp.models.road.LaneEnd`; only the lanes at
  the road's sides may end;
* a car lane of a later edge that no road lane leads into (an on-ramp's acceleration lane
  joining beside the road, a lane added) is a road lane from there on: a
  :class:`~muacp.models.road.LaneStart` where it begins (the road's lanes are numbered from
  the rightmost that any edge has);
* the road ends where no lane goes on, at a dead end, or where the edges loop.

The reference line is the right edge of lane 0: the centre line of the rightmost lane on
each edge, moved to the right by the road's centre of that lane (``(i + 1/2) w`` for lane
``i`` on a road of one lane width ``w``; offset with mitred corners as SUMO lays its lanes),
through the lanes' own vertices and points at most :data:`PATH_STEP` apart on long
segments, joined across junctions by a straight chord, and smoothed by
:data:`PATH_SMOOTHING`. Each lane's width is the mean of its widths on the edges it runs
along, which must lie within ``2 * tolerance`` of each other; lanes whose widths agree
within :data:`SAME_WIDTH` make a road of one lane width, their mean.

Refused, with one line naming the edge or junction: a file sumolib cannot read, an unknown
or internal edge, a junction along the road with traffic lights or
stop signs (types :data:`CROSSING_TYPES`), or an edge meeting the road at a junction at
more than :data:`CROSSING_ANGLE` to it (a crossing street; the reverse carriageway of a
two-way road is not one: oncoming lanes are left out), lanes that do not stay side by side,
and a lane ending between lanes that go on.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from muacp.models.curvilinear import RoadPath
from muacp.models.road import LaneEnd, LaneStart, Road

PATH_STEP = 5.0
"""Longest distance between two points of the reference line [m]."""
PATH_SMOOTHING = 0.005
"""How far (RMS) the reference line may pass from those points [m]: a polyline's corners
(SUMO draws bends as chords) would otherwise put all of a bend's curvature at its vertices."""
CROSSING_ANGLE = 0.5
"""An edge at a junction of the road meeting it at more than this crosses it [rad]."""
CROSSING_TYPES = (
    "traffic_light",
    "traffic_light_unregulated",
    "traffic_light_right_on_red",
    "right_before_left",
    "left_before_right",
    "allway_stop",
    "priority_stop",
    "rail_signal",
    "rail_crossing",
)
"""SUMO junction types that stop or cross the road's traffic."""
MAX_EDGES = 1000
"""Most edges of one road [-]."""
VEHICLE_CLASS = "passenger"
"""The SUMO vehicle class a lane must allow to be a lane of the road."""
SAME_WIDTH = 1e-3
"""Lanes whose widths all lie within this of each other are read as lanes of one width
(``Road.lane_width``, no ``lane_widths``) [m]."""


@dataclass(frozen=True)
class NetworkRoad:
    """The road of a SUMO network and what it was made of.

    :param road: the road (lanes, width, reference line, lane ends)
    :param edges: its SUMO edges, in driving order
    :param lanes: per edge, the SUMO lane index of each road lane (None: ended)
    :param widths: the smallest and largest lane width read [m]
    :param starts: arc length where each edge's lanes begin [m]
    """

    road: Road
    edges: tuple[str, ...]
    lanes: tuple[tuple[int | None, ...], ...]
    widths: tuple[float, float]
    starts: tuple[float, ...]

    @property
    def length(self) -> float:
        """Length of the reference line [m]."""
        assert self.road.path is not None
        return self.road.path.line.length

    def description(self) -> str:
        """What was read, for a scenario's ``description``."""
        ends = ", ".join(f"lane {e.lane} ends at {e.at:.0f} m" for e in self.road.lane_ends)
        low, high = self.widths
        road = self.road
        each = "/".join(f"{road.width_of(k):.2f}" for k in range(road.lanes))
        return (
            f"road of SUMO edges {' '.join(self.edges)}: {road.lanes} lanes, "
            f"{self.length:.0f} m, lane widths {low:.2f}-{high:.2f} m read as "
            + (f"{road.lane_width:.2f} m" if road.uniform else f"{each} m")
            + (f"; {ends}" if ends else "")
        )

    def sumo_lane(self, lane: int, s: float) -> tuple[str, int] | None:
        """The SUMO edge and lane index of road ``lane`` at arc length ``s`` [m] (the edge
        whose stretch holds ``s``), or None where the lane has ended."""
        k = int(np.searchsorted(np.asarray(self.starts), s, side="right")) - 1
        k = min(max(k, 0), len(self.edges) - 1)
        index = self.lanes[k][lane]
        return None if index is None else (self.edges[k], index)


def read_network(path: Path | str) -> Any:
    """The sumolib network of ``path``.

    :raises ValueError: sumolib missing, no such file, a file it cannot read
    """
    try:
        import sumolib
    except ImportError:
        raise ValueError(
            "sumo.net: needs sumolib; install it with: pip install 'muacp[sumo]'"
        ) from None
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"sumo.net: no file {str(path)!r}")
    try:
        return sumolib.net.readNet(str(path))
    except Exception as exc:  # sumolib raises whatever its XML parser does
        text = " ".join(str(exc).split())[:120]
        raise ValueError(f"sumo.net: {path.name} is not a readable SUMO network ({text})") from None


def _lefthand(path: Path) -> bool:
    """The network's root says ``lefthand="true"``."""
    try:
        for _, element in ET.iterparse(path, events=("start",)):
            if element.tag == "net":
                return element.get("lefthand", "false").lower() == "true"
    except ET.ParseError:
        return False  # sumolib reports the broken file
    return False


def rank(lane: Any, lefthand: bool) -> int:
    """Where a SUMO lane lies on its edge, counted from the right (0). SUMO counts from the
    outer side: the right in right-hand traffic, the left in a left-hand network."""
    index = int(lane.getIndex())
    return len(lane.getEdge().getLanes()) - 1 - index if lefthand else index


def lane_at(edge: Any, position: int, lefthand: bool) -> Any:
    """The SUMO lane of ``edge`` at ``position`` from the right (:func:`rank`'s inverse)."""
    lanes = edge.getLanes()
    return lanes[len(lanes) - 1 - position] if lefthand else lanes[position]


def _vehicle_lanes(edge: Any, lefthand: bool) -> list[int]:
    """Positions from the right (:func:`rank`) of ``edge``'s lanes that carry cars (side by
    side, else refused)."""
    lanes = sorted(rank(lane, lefthand) for lane in edge.getLanes() if lane.allows(VEHICLE_CLASS))
    if not lanes:
        raise ValueError(f"edge {edge.getID()}: no lane for passenger cars")
    if lanes != list(range(lanes[0], lanes[-1] + 1)):
        raise ValueError(f"edge {edge.getID()}: its car lanes are not side by side")
    return lanes


def _heading_change(a: Any, b: Any) -> float:
    """How much the first lane of ``b`` turns away from the end of the first lane of ``a``."""
    pa, pb = np.asarray(a.getLanes()[0].getShape()), np.asarray(b.getLanes()[0].getShape())
    ta, tb = pa[-1] - pa[-2], pb[1] - pb[0]
    return abs(math.remainder(math.atan2(tb[1], tb[0]) - math.atan2(ta[1], ta[0]), 2 * math.pi))


def _next_edge(
    edge: Any, open_lanes: dict[int, int], lefthand: bool
) -> tuple[Any, dict[int, int]] | None:
    """The edge after ``edge`` and the position there (:func:`rank`) of each road lane that
    goes on (``open_lanes``: road lane -> position on ``edge``), or None where the road
    ends."""
    reach: dict[str, tuple[Any, dict[int, list[int]]]] = {}
    for lane, index in open_lanes.items():
        for c in lane_at(edge, index, lefthand).getOutgoing():
            to = c.getToLane()
            if c.getDirection() == "t" or to.getEdge().getFunction() == "internal":
                continue
            entry = reach.setdefault(to.getEdge().getID(), (to.getEdge(), {}))
            entry[1].setdefault(lane, []).append(rank(to, lefthand))
    if not reach:
        return None
    nxt, targets = max(
        reach.values(), key=lambda e: (len(e[1]), -_heading_change(edge, e[0]), e[0].getID())
    )
    shifts = [i - lane for lane, options in targets.items() for i in options]
    shift = max(set(shifts), key=lambda d: (shifts.count(d), -abs(d)))
    mapping = {lane: lane + shift for lane, options in targets.items() if lane + shift in options}
    if len(mapping) != len(targets):
        raise ValueError(
            f"edge {edge.getID()}: the road's lanes do not stay side by side onto edge "
            f"{nxt.getID()}"
        )
    ended = sorted(set(open_lanes) - set(mapping))
    inner = [lane for lane in ended if min(mapping) < lane < max(mapping)]
    if inner:
        raise ValueError(
            f"edge {edge.getID()}: lane {inner[0]} ends between lanes that go on; muacp's "
            "lanes may end only at the road's sides"
        )
    allowed = set(_vehicle_lanes(nxt, lefthand))
    if not set(mapping.values()) <= allowed:
        raise ValueError(f"edge {nxt.getID()}: a lane of the road carries no passenger cars")
    return nxt, mapping


def _road_edges(start: Any, lefthand: bool) -> tuple[list[Any], list[dict[int, int]]]:
    """The road's edges from ``start`` and, per edge, road lane -> position on the edge
    (:func:`rank`), the lanes numbered from the rightmost that any edge has (0)."""
    lanes = _vehicle_lanes(start, lefthand)
    edges, maps = [start], [{i: index for i, index in enumerate(lanes)}]
    seen = {start.getID()}
    while len(edges) < MAX_EDGES:
        step = _next_edge(edges[-1], maps[-1], lefthand)
        if step is None or step[0].getID() in seen:
            break
        edges.append(step[0])
        maps.append(_with_new_lanes(step[0], step[1], lefthand))
        seen.add(step[0].getID())
    low = min(min(m) for m in maps)
    return edges, [{lane - low: index for lane, index in m.items()} for m in maps]


def _with_new_lanes(edge: Any, mapping: dict[int, int], lefthand: bool) -> dict[int, int]:
    """``mapping`` (road lane -> position on ``edge``, :func:`rank`) with the car lanes of
    ``edge`` that no road lane leads into: lanes that begin beside the road (an on-ramp's
    acceleration lane, a lane added), numbered on from the road's lanes at the same index
    shift."""
    shift = next(index - lane for lane, index in mapping.items())
    out = dict(mapping)
    for index in _vehicle_lanes(edge, lefthand):
        if index not in mapping.values():
            out[index - shift] = index
    return out


def offset_right(points: np.ndarray, distance: float) -> np.ndarray:
    """The polyline ``points`` ``(K, 2)`` moved ``distance`` [m] to its right, corners
    mitred (each vertex on the bisector, ``distance / cos(half the turn)`` out)."""
    d = np.diff(points, axis=0)
    t = d / np.linalg.norm(d, axis=1, keepdims=True)
    normals = np.column_stack([t[:, 1], -t[:, 0]])  # right normals of the segments
    at = np.vstack([normals[:1], normals[:-1] + normals[1:], normals[-1:]])
    at /= np.linalg.norm(at, axis=1, keepdims=True)
    cos_half = np.concatenate([[1.0], np.einsum("ij,ij->i", at[1:-1], normals[1:]), [1.0]])
    return points + (distance / np.maximum(cos_half, 0.5))[:, None] * at


def _densify(points: np.ndarray, step: float) -> np.ndarray:
    """``points`` with points inserted on every segment longer than ``step``."""
    out = [points[:1]]
    for a, b in zip(points[:-1], points[1:], strict=True):
        k = max(1, math.ceil(float(np.hypot(*(b - a))) / step))
        out.append(a + np.linspace(0.0, 1.0, k + 1)[1:, None] * (b - a))
    return np.vstack(out)


def _reference_points(
    edges: list[Any], maps: list[dict[int, int]], grid: Road, lefthand: bool
) -> np.ndarray:
    """The right edge of road lane 0 along every edge (module docstring); ``grid``: the
    road's lanes (their centres)."""
    parts = []
    for edge, mapping in zip(edges, maps, strict=True):
        lane = min(mapping)
        shape = np.asarray(lane_at(edge, mapping[lane], lefthand).getShape(), float)
        parts.append(offset_right(shape, grid.lane_centre(lane)))
    points = _densify(np.vstack(parts), PATH_STEP)
    keep = np.concatenate([[True], np.hypot(*np.diff(points, axis=0).T) > 1e-3])
    return points[keep]


def _check_junctions(edges: list[Any]) -> None:
    """Refuse a junction along the road that stops or crosses its traffic (module
    docstring)."""
    road_ids = {e.getID() for e in edges}
    first = np.asarray(edges[0].getLanes()[0].getShape(), float)
    nodes = [(edges[0].getFromNode(), first[1] - first[0])]
    for e in edges:
        lane = np.asarray(e.getLanes()[0].getShape(), float)
        nodes.append((e.getToNode(), lane[-1] - lane[-2]))  # the road's heading there
    for node, t in nodes:
        if node.getType() in CROSSING_TYPES:
            raise ValueError(
                f"junction {node.getID()}: a {node.getType()} junction stops or crosses the "
                "road's traffic; muacp drives highway-like roads only"
            )
        road_heading = math.atan2(t[1], t[0])
        for other in [*node.getIncoming(), *node.getOutgoing()]:
            if other.getID() in road_ids or other.getFunction() == "internal":
                continue
            shape = np.asarray(other.getLanes()[0].getShape(), float)
            incoming = other.getToNode() is node
            u = shape[-1] - shape[-2] if incoming else shape[1] - shape[0]
            angle = abs(math.remainder(math.atan2(u[1], u[0]) - road_heading, 2 * math.pi))
            if CROSSING_ANGLE < angle < math.pi - CROSSING_ANGLE:
                raise ValueError(
                    f"junction {node.getID()}: edge {other.getID()} meets the road at "
                    f"{math.degrees(angle):.0f} degrees (crossing traffic); muacp drives "
                    "highway-like roads only"
                )


def network_road(path: Path | str, edge: str, tolerance: float = 0.3) -> NetworkRoad:
    """The road of edge ``edge`` of the SUMO network ``path`` (module docstring).

    :param tolerance: half the spread of one lane's widths along the road allowed [m]
    :raises ValueError: one line naming the file, edge or junction
    """
    net = read_network(path)
    try:
        start = net.getEdge(edge)
    except KeyError:
        names = sorted(e.getID() for e in net.getEdges(withInternal=False))
        shown = ", ".join(names[:12]) + (", ..." if len(names) > 12 else "")
        raise ValueError(
            f"sumo.edge: no edge {edge!r} in {Path(path).name} (edges: {shown})"
        ) from None
    if start.getFunction() == "internal":
        raise ValueError(f"sumo.edge: {edge!r} is inside a junction; name a road edge")
    lefthand = _lefthand(Path(path))
    edges, maps = _road_edges(start, lefthand)
    _check_junctions(edges)
    lanes = 1 + max(max(m) for m in maps)
    per_lane: list[list[float]] = [[] for _ in range(lanes)]
    for k, m in enumerate(maps):
        for lane, i in m.items():
            per_lane[lane].append(float(lane_at(edges[k], i, lefthand).getWidth()))
    for lane, w in enumerate(per_lane):
        if max(w) - min(w) > 2 * tolerance:
            raise ValueError(
                f"edge {edge}: lane {lane} from {min(w):.2f} to {max(w):.2f} m wide along the "
                f"road; a muacp lane keeps its width (within +-{tolerance} m)"
            )
    widths = [w for lane in per_lane for w in lane]
    low, high = float(min(widths)), float(max(widths))
    width = round(float(np.mean(widths)), 4)
    means = [round(float(np.mean(w)), 4) for w in per_lane]
    own = None if max(means) - min(means) <= SAME_WIDTH else tuple(means)
    try:
        grid = Road(lanes=lanes, lane_width=width, lane_widths=own)
    except ValueError as exc:
        raise ValueError(f"edge {edge}: {exc}") from None
    points = np.round(_reference_points(edges, maps, grid, lefthand), 6)
    pairs = tuple((float(x), float(y)) for x, y in points)
    path_ = RoadPath(points=pairs, smoothing=PATH_SMOOTHING)
    line = path_.line
    ends, starts, begins = [], [], []
    for k, e in enumerate(edges):
        mapping = maps[k]
        first = np.asarray(lane_at(e, mapping[min(mapping)], lefthand).getShape()[0], float)
        starts.append(float(line.project(first)))
        if k > 0:
            for lane in sorted(set(mapping) - set(maps[k - 1])):
                head = np.asarray(lane_at(e, mapping[lane], lefthand).getShape()[0], float)
                begins.append(LaneStart(lane, round(float(line.project(head)), 3)))
        if k + 1 < len(edges):
            for lane in sorted(set(mapping) - set(maps[k + 1])):
                last = np.asarray(lane_at(e, mapping[lane], lefthand).getShape()[-1], float)
                ends.append(LaneEnd(lane, round(float(line.project(last)), 3)))
    try:
        road = Road(
            lanes=lanes,
            lane_width=width,
            path=path_,
            lane_ends=tuple(ends),
            lane_starts=tuple(begins),
            lane_widths=own,
        )
    except ValueError as exc:
        raise ValueError(f"edge {edge}: {exc}") from None
    table = tuple(  # SUMO lane indices, as TraCI takes them
        tuple(None if i not in m else lane_at(e, m[i], lefthand).getIndex() for i in range(lanes))
        for e, m in zip(edges, maps, strict=True)
    )
    return NetworkRoad(road, tuple(e.getID() for e in edges), table, (low, high), tuple(starts))
