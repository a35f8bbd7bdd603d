"""Multi-lane roads, one-way or two-way, straight or along a curved reference line (SPEC 1, 8).

Lanes are numbered ``0 .. lanes-1`` from the bottom (``y = 0``) up. Lane ``i`` has width
``w_i`` (every lane ``w`` unless the road lists ``lane_widths``); its edges are
``e_i = w_0 + ... + w_{i-1}`` and ``e_{i+1}``, its centre ``(e_i + e_{i+1}) / 2``, which is
``(i + 1/2) w`` on a road of one width. The top ``oncoming_lanes`` lanes carry
traffic in ``-x`` (heading ``pi``); the others carry traffic in ``+x``. Between the two
directions lies a solid centre line that no vehicle may cross. The part of the road a
vehicle may use is the carriageway of its direction; the MPC receives it as bounds on the
lateral position of the vehicle's centre (eq. 7), shrunk by half the vehicle's width.

A road with a ``path`` (:class:`~muacp.models.curvilinear.RoadPath`) is the same road in the
curvilinear frame of that line: ``x`` is the arc length ``s`` along it and ``y`` the offset
``d`` to its left, so every rule above holds along ``s``. Vehicles' states are kept in that
frame; :meth:`Road.to_world` and :meth:`Road.to_frenet` map poses to the world and back
(exact up to the spline). Without a path the frame is the world (the straight road).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from muacp.models.checks import in_range, short_repr
from muacp.models.curvilinear import ReferencePath, RoadPath

MAX_LANES = 16
"""Most lanes of a road (both directions) [-]."""


@dataclass(frozen=True)
class LaneMark:
    """A place along the road where a lane begins or ends.

    :param lane: the lane [-]
    :param at: where, along the road (``x``, the arc length on a curved road) [m]
    """

    lane: int
    at: float

    def __post_init__(self) -> None:
        in_range("at", self.at, -1.0e6, 1.0e6, "[m]")


@dataclass(frozen=True)
class LaneEnd(LaneMark):
    """A lane that ends at ``at``: an acceleration lane of an on-ramp, a lane drop."""


@dataclass(frozen=True)
class LaneStart(LaneMark):
    """A lane that begins at ``at``: an on-ramp's acceleration lane that joins the road, a
    lane added."""


@dataclass(frozen=True)
class Road:
    """A straight road along ``x``.

    :param lanes: total number of lanes (both directions), 1 to 16 [-]
    :param lane_width: width of every lane, in [1, 10] [m]; unused when ``lane_widths`` is
        given
    :param oncoming_lanes: lanes at the top that carry traffic in ``-x`` [-]
    :param path: the reference line (the right edge of lane 0) of a curved road; None: the
        straight road along ``x``
    :param lane_ends: lanes that end; past its end a lane is no road: a vehicle there
        departs from the road, and planners keep out of it as out of a static obstacle
        (:mod:`muacp.planning.lane_ends`)
    :param lane_starts: lanes that begin; before its start a lane is no road, as past an
        end: a vehicle there departs from the road, no one starts there, and human drivers
        never change into it there. A lane may end and begin several times (an auxiliary
        lane from one junction to the next, then again): its starts and ends must
        alternate along it (:meth:`stretches`)
    :param lane_widths: the width of each lane, bottom to top, one per lane, each in [1, 10]
        [m], constant along the road; None: every lane is ``lane_width``
    """

    lanes: int = 3
    lane_width: float = 3.7
    oncoming_lanes: int = 0
    path: RoadPath | None = None
    lane_ends: tuple[LaneEnd, ...] = ()
    lane_starts: tuple[LaneStart, ...] = ()
    lane_widths: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        if (
            not isinstance(self.lanes, int)
            or isinstance(self.lanes, bool)
            or not 1 <= self.lanes <= MAX_LANES
        ):
            raise ValueError(
                f"lanes: must be an integer in [1, {MAX_LANES}], got {short_repr(self.lanes)}"
            )
        in_range("lane_width", self.lane_width, 1.0, 10.0, "[m]")
        if self.lane_widths is not None:
            if not isinstance(self.lane_widths, tuple):
                raise ValueError(
                    f"lane_widths: must be a tuple of widths, got {short_repr(self.lane_widths)}"
                )
            if len(self.lane_widths) != self.lanes:
                raise ValueError(
                    f"lane_widths: must list one width per lane ({self.lanes}), got "
                    f"{short_repr(self.lane_widths)}"
                )
            for k, w in enumerate(self.lane_widths):
                in_range(f"lane_widths[{k}]", w, 1.0, 10.0, "[m]")
        if (
            not isinstance(self.oncoming_lanes, int)
            or isinstance(self.oncoming_lanes, bool)
            or not 0 <= self.oncoming_lanes < self.lanes
        ):
            raise ValueError(
                f"oncoming_lanes: must be an integer in [0, lanes-1], got "
                f"{short_repr(self.oncoming_lanes)}"
            )
        if self.path is not None:
            self.path.line.check_offset(self.width)
        for k, end in enumerate(self.lane_ends):
            self.check_lane(end.lane, f"lane_ends[{k}].lane")
        for k, start in enumerate(self.lane_starts):
            self.check_lane(start.lane, f"lane_starts[{k}].lane")
        for lane in sorted({m.lane for m in (*self.lane_ends, *self.lane_starts)}):
            self._check_marks(lane)
        if not any(self._goes_on(lane) for lane in range(self.lanes)):
            raise ValueError("lane_ends: every lane of the road ends; one must go on")

    @cached_property
    def _mark_table(self) -> dict[int, list[tuple[int, LaneMark]]]:
        """Per lane with marks, ``(index in its tuple, mark)`` of its starts and ends in the
        order its traffic meets them (built once: the road is frozen)."""
        table: dict[int, list[tuple[int, LaneMark]]] = {}
        for k, m in enumerate(self.lane_starts):
            table.setdefault(m.lane, []).append((k, m))
        for k, m in enumerate(self.lane_ends):
            table.setdefault(m.lane, []).append((k, m))
        for lane, marks in table.items():
            direction = self.direction(lane)
            marks.sort(key=lambda km: (direction * km[1].at, isinstance(km[1], LaneEnd)))
        return table

    def _marks(self, lane: int) -> list[tuple[int, LaneMark]]:
        """``(index in its tuple, mark)`` of ``lane``'s starts and ends in the order its
        traffic meets them."""
        return self._mark_table.get(lane, [])

    def _check_marks(self, lane: int) -> None:
        """A lane's starts and ends must alternate along it (it ends, begins again, ...)."""
        previous: tuple[int, LaneMark] | None = None
        for k, mark in self._marks(lane):
            if previous is not None and type(previous[1]) is type(mark):
                name = "lane_ends" if isinstance(mark, LaneEnd) else "lane_starts"
                verb = "ends" if isinstance(mark, LaneEnd) else "begins"
                between = "begin again" if isinstance(mark, LaneEnd) else "end"
                raise ValueError(
                    f"{name}[{max(k, previous[0])}].lane: lane {lane} already {verb} at "
                    f"{previous[1].at:g} m and does not {between} before {mark.at:g} m"
                )
            if previous is not None and previous[1].at == mark.at:
                raise ValueError(
                    f"lane_starts[{k if isinstance(mark, LaneStart) else previous[0]}].at: lane "
                    f"{lane} begins where it ends ({mark.at:g} m)"
                )
            previous = (k, mark)

    def _goes_on(self, lane: int) -> bool:
        """True when ``lane`` is road to the end of the road in its direction."""
        marks = self._marks(lane)
        return not marks or isinstance(marks[-1][1], LaneStart)

    def stretches(self, lane: int) -> tuple[tuple[float, float], ...]:
        """Where ``lane`` is road: ``(begin, end)`` per stretch, as ``x`` [m], in the order
        its traffic drives them (``begin`` and ``end`` unbounded as +-inf)."""
        return self._stretch_table[lane]

    @cached_property
    def _stretch_table(self) -> tuple[tuple[tuple[float, float], ...], ...]:
        """:meth:`stretches` of every lane (built once: the road is frozen)."""
        return tuple(self._open_stretches(lane) for lane in range(self.lanes))

    def _open_stretches(self, lane: int) -> tuple[tuple[float, float], ...]:
        """:meth:`stretches`, computed."""
        direction = self.direction(lane)
        marks = self._marks(lane)
        is_open = not (marks and isinstance(marks[0][1], LaneStart))
        begin = -direction * math.inf
        out = []
        for _, mark in marks:
            if isinstance(mark, LaneStart):
                begin, is_open = mark.at, True
            else:
                out.append((begin, mark.at))
                is_open = False
        if is_open:
            out.append((begin, direction * math.inf))
        return tuple(out)

    def stretch_at(self, lane: int, x: float) -> tuple[float, float] | None:
        """The stretch of ``lane`` (:meth:`stretches`) that holds ``x``: from its begin on
        (inclusive) to before its end; None where the lane is no road."""
        direction = self.direction(lane)
        for begin, end in self.stretches(lane):
            if direction * (x - begin) >= 0.0 and direction * (end - x) > 0.0:
                return begin, end
        return None

    def end_of(self, lane: int, x: float | None = None) -> float | None:
        """Where ``lane`` ends [m], or None when it goes on: its first end, or with ``x`` the
        first end at or ahead of ``x`` in the lane's direction."""
        direction = self.direction(lane)
        for _, mark in self._marks(lane):
            if isinstance(mark, LaneEnd) and (x is None or direction * (mark.at - x) >= 0.0):
                return mark.at
        return None

    def start_of(self, lane: int, x: float | None = None) -> float | None:
        """Where ``lane`` begins [m], or None when it is there from the road's start: its
        first start, or with ``x`` the begin of the stretch that holds ``x`` or, where the
        lane is no road at ``x``, the next start ahead (None when it never begins again)."""
        if x is None:
            marks = [m for _, m in self._marks(lane) if isinstance(m, LaneStart)]
            return marks[0].at if marks else None
        stretch = self.stretch_at(lane, x)
        if stretch is not None:
            return None if math.isinf(stretch[0]) else stretch[0]
        direction = self.direction(lane)
        for _, mark in self._marks(lane):
            if isinstance(mark, LaneStart) and direction * (mark.at - x) > 0.0:
                return mark.at
        return None

    def closed_spans(self) -> list[tuple[int, float, float]]:
        """``(lane, x_low, x_high)`` of every stretch where a lane is no road: before its
        start, past its end and between an end and the next start, in the lane's direction
        (``x`` unbounded as +-inf)."""
        out = []
        for lane in sorted({m.lane for m in (*self.lane_ends, *self.lane_starts)}):
            direction = self.direction(lane)
            edges = [-direction * math.inf]
            for begin, end in self.stretches(lane):
                edges += [begin, end]
            edges.append(direction * math.inf)
            for a, b in zip(edges[::2], edges[1::2], strict=True):
                if a != b:
                    out.append((lane, min(a, b), max(a, b)))
        return out

    def is_open(self, lane: int, x: float, ahead: float = 0.0) -> bool:
        """True when ``lane`` is road at ``x`` and for ``ahead`` [m] on in its direction
        (it has begun there and does not end within that distance)."""
        stretch = self.stretch_at(lane, x)
        return stretch is not None and self.direction(lane) * (stretch[1] - x) > ahead

    @property
    def curved(self) -> bool:
        """True when the road follows a reference line (states are curvilinear)."""
        return self.path is not None

    @property
    def line(self) -> ReferencePath | None:
        """The spline of the reference line, or None on the straight road."""
        return None if self.path is None else self.path.line

    def curvature(self, s: np.ndarray | float) -> np.ndarray:
        """Curvature ``kappa(s)`` of the reference line [1/m] (zeros on the straight road)."""
        if self.path is None:
            return np.zeros(np.shape(s))
        return self.path.line.curvature(s)

    def to_world(self, states: np.ndarray) -> np.ndarray:
        """World poses ``[X, Y, psi, ...]`` of road-frame states ``(..., >=3)`` (a copy)."""
        if self.path is None:
            return np.array(states, dtype=float, copy=True)
        return self.path.line.to_world(states)

    def to_frenet(self, states: np.ndarray) -> np.ndarray:
        """Road-frame states of world poses ``(..., >=3)`` (a copy)."""
        if self.path is None:
            return np.array(states, dtype=float, copy=True)
        return self.path.line.to_frenet(states)

    @property
    def uniform(self) -> bool:
        """True when every lane is ``lane_width`` wide (no ``lane_widths``)."""
        return self.lane_widths is None

    def width_of(self, lane: int) -> float:
        """Width of ``lane`` [m]."""
        self.check_lane(lane)
        return self.lane_width if self.lane_widths is None else float(self.lane_widths[lane])

    def lane_edges(self) -> np.ndarray:
        """``y`` of the ``lanes + 1`` lane boundaries, bottom (0) to top (``width``) [m]:
        lane ``i`` lies between entries ``i`` and ``i + 1``."""
        if self.lane_widths is None:
            return np.arange(self.lanes + 1) * self.lane_width
        return np.array([self.edge(k) for k in range(self.lanes + 1)])

    def edge(self, k: int) -> float:
        """``y`` of lane boundary ``k`` in ``0 .. lanes`` (the lower edge of lane ``k``) [m]."""
        if self.lane_widths is None:
            return k * self.lane_width
        return float(math.fsum(self.lane_widths[:k]))

    @property
    def width(self) -> float:
        """Total width of the road [m]."""
        if self.lane_widths is None:
            return self.lanes * self.lane_width
        return self.edge(self.lanes)

    @property
    def two_way(self) -> bool:
        """True when some lanes carry oncoming traffic."""
        return self.oncoming_lanes > 0

    @property
    def centre_line(self) -> float | None:
        """``y`` of the solid centre line [m], or None on a one-way road."""
        if not self.two_way:
            return None
        return self.edge(self.lanes - self.oncoming_lanes)

    def lane_centre(self, lane: int) -> float:
        """``y`` of the centre of ``lane`` [m]."""
        self.check_lane(lane)
        if self.lane_widths is None:
            return (lane + 0.5) * self.lane_width
        return self.edge(lane) + 0.5 * self.lane_widths[lane]

    def lane_centres(self) -> np.ndarray:
        """Centres of all lanes, bottom to top [m]."""
        if self.lane_widths is None:
            return (np.arange(self.lanes) + 0.5) * self.lane_width
        return np.array([self.lane_centre(k) for k in range(self.lanes)])

    def check_lane(self, lane: int, field: str = "lane") -> None:
        """Raise ``ValueError`` naming ``field`` when ``lane`` is not on this road."""
        if not isinstance(lane, int) or isinstance(lane, bool) or not 0 <= lane < self.lanes:
            raise ValueError(
                f"{field}: must be a lane index in [0, {self.lanes - 1}], got {short_repr(lane)}"
            )

    def direction(self, lane: int) -> int:
        """Driving direction of ``lane``: ``+1`` (towards ``+x``) or ``-1``."""
        self.check_lane(lane)
        return -1 if lane >= self.lanes - self.oncoming_lanes else 1

    def heading(self, lane: int) -> float:
        """Nominal heading of ``lane`` [rad]: 0 or pi."""
        return 0.0 if self.direction(lane) > 0 else math.pi

    def carriageway(self, direction: int) -> tuple[float, float]:
        """``(y_low, y_high)`` [m] of the part of the road that carries ``direction``."""
        middle = self.edge(self.lanes - self.oncoming_lanes)
        if direction > 0:
            return 0.0, middle
        return middle, self.width

    def lane_of(self, y: float) -> int:
        """Index of the lane that contains lateral position ``y`` (clipped to the road); a
        ``y`` on a boundary belongs to the lane above it."""
        if self.lane_widths is None:
            return int(np.clip(math.floor(y / self.lane_width), 0, self.lanes - 1))
        return int(self.lanes_of(np.asarray(y, dtype=float)))

    def lanes_of(self, y: np.ndarray) -> np.ndarray:
        """:meth:`lane_of` of every entry of ``y`` (an integer array of its shape)."""
        y = np.asarray(y, dtype=float)
        if self.lane_widths is None:
            return np.clip(np.floor(y / self.lane_width), 0, self.lanes - 1).astype(int)
        inner = self.lane_edges()[1:-1]
        return np.searchsorted(inner, y, side="right").astype(int)
