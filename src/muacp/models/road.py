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
    :param lane_ends: lanes that end (at most one end per lane); past its end a lane is no
        road: a vehicle there departs from the road, and planners keep out of it as out of a
        static obstacle (:mod:`muacp.planning.lane_ends`)
    :param lane_starts: lanes that begin (at most one start per lane, before its end in the
        lane's direction); before its start a lane is no road, as past an end: a vehicle
        there departs from the road, no one starts there, and human drivers never change
        into it there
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
        seen: set[int] = set()
        for k, end in enumerate(self.lane_ends):
            self.check_lane(end.lane, f"lane_ends[{k}].lane")
            if end.lane in seen:
                raise ValueError(f"lane_ends[{k}].lane: lane {end.lane} already ends")
            seen.add(end.lane)
        if len(seen) == self.lanes:
            raise ValueError("lane_ends: every lane of the road ends; one must go on")
        begun: set[int] = set()
        for k, start in enumerate(self.lane_starts):
            self.check_lane(start.lane, f"lane_starts[{k}].lane")
            if start.lane in begun:
                raise ValueError(f"lane_starts[{k}].lane: lane {start.lane} already begins")
            begun.add(start.lane)
            end = self.end_of(start.lane)
            if end is not None and self.direction(start.lane) * (end - start.at) <= 0.0:
                raise ValueError(
                    f"lane_starts[{k}].at: lane {start.lane} begins at {start.at:g} m, not "
                    f"before its end ({end:g} m)"
                )

    def end_of(self, lane: int) -> float | None:
        """Where ``lane`` ends [m], or None when it goes on."""
        for end in self.lane_ends:
            if end.lane == lane:
                return end.at
        return None

    def start_of(self, lane: int) -> float | None:
        """Where ``lane`` begins [m], or None when it is there from the road's start."""
        for start in self.lane_starts:
            if start.lane == lane:
                return start.at
        return None

    def closed_spans(self) -> list[tuple[int, float, float]]:
        """``(lane, x_low, x_high)`` of every stretch where a lane is no road: before its
        start and past its end, in the lane's direction (``x`` unbounded as +-inf)."""
        out = []
        for end in self.lane_ends:
            up = self.direction(end.lane) > 0
            out.append((end.lane, end.at, math.inf) if up else (end.lane, -math.inf, end.at))
        for start in self.lane_starts:
            up = self.direction(start.lane) > 0
            out.append(
                (start.lane, -math.inf, start.at) if up else (start.lane, start.at, math.inf)
            )
        return out

    def is_open(self, lane: int, x: float, ahead: float = 0.0) -> bool:
        """True when ``lane`` is road at ``x`` and for ``ahead`` [m] on in its direction
        (it has begun there and does not end within that distance)."""
        direction = self.direction(lane)
        start = self.start_of(lane)
        if start is not None and direction * (x - start) < 0.0:
            return False
        end = self.end_of(lane)
        return end is None or direction * (end - x) > ahead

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
