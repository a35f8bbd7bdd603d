"""CARLA's roads as muacp sees them: frames, lanes, the road's height (no server needed).

Frames. CARLA's world is left-handed (x forward, y to the right, z up, yaw in degrees
turning x towards y); muacp's road frame is right-handed (x along the road, y to the left,
angles counter-clockwise). A :class:`RoadFrame` holds the muacp origin and road direction in
CARLA's frame mirrored to right-handed, ``p = (X, -Y)``, ``theta = -yaw``; then
``x = (p - p0) . e``, ``y = (p - p0) . n`` with ``e = (cos theta, sin theta)``, ``n`` its left
normal, and ``phi = -yaw - theta`` (:func:`carla_to_muacp`, :func:`muacp_to_carla`).

Lanes. OpenDRIVE, and CARLA with it, numbers a road's lanes from its reference line: ``-1,
-2, ...`` to the right of it (driving along the road), ``1, 2, ...`` to the left (driving
against it). ``Waypoint.get_left_lane()`` is the driver's left: towards the reference line
(``-2 -> -1``, ``2 -> 1``) and, at ``+-1``, across it to ``-+1``, which drives the other
way; so walking left from ``-1`` lands on ``1`` and from ``1`` back on ``-1``.
:func:`cross_section` walks a road's driving lanes without that loop: on the start's side
from its outer lane in to the centre, then across, and on the far side outwards with
``get_right_lane()`` (the driver's right there points away from the centre).
:func:`lane_tracks` samples each lane along the stretch ahead (``next`` on the start's
side, ``previous`` on the far side, so every lane covers the same stretch), and
:func:`road_from_waypoints` makes muacp's road of the tracks: lanes whose waypoints point
along the reference lane drive ``+x``, the others ``-x``; muacp lane 0 is the lane
furthest to the right of ``+x`` traffic; every lane must be straight (lateral spread
within a tolerance) and neighbouring lanes half of each one's width apart. Each lane keeps
its own width (the median of its waypoints' ``lane_width``); lanes that agree within
:data:`SAME_WIDTH` make a road of one lane width.

Height. Spawning at ``z = 0`` with no pitch puts a car under or above a road that climbs;
:func:`ground_at` interpolates the recorded waypoints' height and pitch under a location.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from muacp.models.road import Road

SAME_WIDTH = 1e-3
"""Lanes whose widths all lie within this of each other make a road of one lane width [m]."""
SAMPLE_STEP = 5.0
"""Distance between two recorded waypoints of a lane [m]."""
MAX_WALK = 64
"""Most lanes a walk across a road visits before it gives up (a broken map) [-]."""


# -- frames ------------------------------------------------------------------------------
@dataclass(frozen=True)
class RoadFrame:
    """muacp's road frame inside CARLA's world.

    :param origin: muacp's origin in CARLA's frame mirrored to right-handed ``(X, -Y)`` [m]
    :param theta: direction of muacp's ``+x``, right-handed [rad] (``= -yaw``)
    """

    origin: tuple[float, float]
    theta: float

    @property
    def axes(self) -> tuple[np.ndarray, np.ndarray]:
        e = np.array([math.cos(self.theta), math.sin(self.theta)])
        return e, np.array([-e[1], e[0]])


def carla_to_muacp(
    frame: RoadFrame, x: float, y: float, yaw_deg: float, speed: float = 0.0
) -> np.ndarray:
    """muacp state ``[x, y, phi, v]`` of a CARLA pose (location ``x, y`` [m], yaw [deg])."""
    e, n = frame.axes
    d = np.array([x, -y]) - np.asarray(frame.origin)
    phi = math.remainder(-math.radians(yaw_deg) - frame.theta, 2 * math.pi)
    return np.array([d @ e, d @ n, phi, speed])


def muacp_to_carla(frame: RoadFrame, z: Sequence[float]) -> tuple[float, float, float]:
    """CARLA location ``x, y`` [m] and yaw [deg] of muacp state ``z``."""
    e, n = frame.axes
    p = np.asarray(frame.origin) + z[0] * e + z[1] * n
    yaw = -math.degrees(frame.theta + z[2])
    return float(p[0]), float(-p[1]), math.remainder(yaw, 360.0)


# -- lanes ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class WaypointRecord:
    """A CARLA waypoint as recorded (CARLA's frame).

    :param x: location x [m]
    :param y: location y [m]
    :param yaw: rotation yaw [deg]
    :param road_id: CARLA road id
    :param lane_id: CARLA lane id (sign gives the side of the road's reference line)
    :param lane_width: lane width [m]
    :param z: location z, the road's height [m]
    :param pitch: rotation pitch, the road's slope along the lane's direction [deg]
    """

    x: float
    y: float
    yaw: float
    road_id: int
    lane_id: int
    lane_width: float
    z: float = 0.0
    pitch: float = 0.0

    @classmethod
    def of(cls, waypoint: Any) -> WaypointRecord:
        """Record a live ``carla.Waypoint``."""
        t = waypoint.transform
        return cls(
            t.location.x,
            t.location.y,
            t.rotation.yaw,
            waypoint.road_id,
            waypoint.lane_id,
            waypoint.lane_width,
            t.location.z,
            t.rotation.pitch,
        )


@dataclass(frozen=True)
class LaneMap:
    """A straight stretch of CARLA road as muacp sees it.

    :param road: muacp's road
    :param frame: where it lies in CARLA
    :param lanes: muacp lane index of each CARLA ``(road_id, lane_id)``
    :param tracks: the recorded waypoints of each muacp lane (for the road's height)
    """

    road: Road
    frame: RoadFrame
    lanes: Mapping[tuple[int, int], int] = field(default_factory=dict)
    tracks: tuple[tuple[WaypointRecord, ...], ...] = ()


def road_from_waypoints(
    lanes: Sequence[Sequence[WaypointRecord]],
    tolerance: float = 0.3,
    level_with: WaypointRecord | None = None,
) -> LaneMap:
    """The muacp road of a straight stretch, from one list of waypoints per lane.

    The first lane's direction (first to last waypoint) is muacp's ``+x``.

    :param tolerance: allowed lateral spread within a lane and error of lane spacing [m]
    :param level_with: where muacp's ``x = 0`` lies along the road (default: the first
        waypoint of the first lane)
    :raises ValueError: too few waypoints, a lane that is not straight, neighbouring lanes
        not half of each one's width apart, or oncoming lanes to the right of ``+x`` traffic
    """
    if not lanes or any(len(lane) < 2 for lane in lanes):
        raise ValueError("waypoints: every lane needs at least two waypoints")
    first = lanes[0]
    a = np.array([first[0].x, -first[0].y])
    b = np.array([first[-1].x, -first[-1].y])
    theta = math.atan2(*(b - a)[::-1])
    frame = RoadFrame((float(a[0]), float(a[1])), theta)
    e, n = frame.axes
    offsets, directions, widths = [], [], []
    for k, lane in enumerate(lanes):
        pts = np.array([[w.x, -w.y] for w in lane]) - a
        lateral = pts @ n
        if np.ptp(lateral) > tolerance:
            raise ValueError(
                f"waypoints: lane {k} is not straight (lateral spread {np.ptp(lateral):.2f} m)"
            )
        heading = np.array(
            [math.cos(-math.radians(lane[0].yaw)), math.sin(-math.radians(lane[0].yaw))]
        )
        offsets.append(float(lateral.mean()))
        directions.append(1 if heading @ e > 0 else -1)
        widths.append(float(np.median([w.lane_width for w in lane])))
    width = float(np.median(widths))
    order = np.argsort(offsets)
    sorted_offsets = np.array(offsets)[order]
    own = [widths[i] for i in order]
    if max(own) - min(own) <= SAME_WIDTH:  # lanes of one width: the median of theirs
        own = [width] * len(own)
    spacing = 0.5 * (np.array(own[:-1]) + np.array(own[1:]))  # half of each neighbour's
    if np.any(np.abs(np.diff(sorted_offsets) - spacing) > tolerance):
        raise ValueError(
            f"waypoints: neighbouring lanes are not one lane width apart (half of each "
            f"one's width, {np.round(spacing, 2).tolist()} m): offsets "
            f"{np.round(sorted_offsets, 2).tolist()}"
        )
    dirs = [directions[i] for i in order]
    oncoming = sum(d < 0 for d in dirs)
    if dirs != sorted(dirs, reverse=True):
        raise ValueError("waypoints: oncoming lanes must lie left of the +x lanes")
    # origin: the right edge of muacp lane 0, level with the first waypoint of lane 0
    origin = a + (sorted_offsets[0] - own[0] / 2.0) * n
    if level_with is not None:
        origin = origin + (np.array([level_with.x, -level_with.y]) - a) @ e * e
    frame = RoadFrame((float(origin[0]), float(origin[1])), theta)
    mapping = {(lanes[i][0].road_id, lanes[i][0].lane_id): rank for rank, i in enumerate(order)}
    road = Road(
        lanes=len(lanes),
        lane_width=width,
        oncoming_lanes=oncoming,
        lane_widths=None if own == [width] * len(own) else tuple(own),
    )
    tracks = tuple(tuple(lanes[i]) for i in order)
    return LaneMap(road, frame, mapping, tracks)


def _side(lane_id: int) -> int:
    return 1 if lane_id > 0 else -1


def cross_section(start: Any, driving: Callable[[Any], bool]) -> tuple[list[Any], list[Any]]:
    """The driving lanes of ``start``'s road at ``start`` (live or fake ``carla.Waypoint``):
    those on its side of the reference line from the outer one in to the centre, and those
    on the far side from the centre outwards (module docstring). A lane that is not
    ``driving`` (shoulder, median, sidewalk) ends a side.
    """
    side = _side(start.lane_id)
    wp, outer = start, start
    for _ in range(MAX_WALK):  # outwards to the last driving lane of this side
        right = wp.get_right_lane()
        if right is None or not driving(right) or _side(right.lane_id) != side:
            break
        wp = outer = right
    near, wp = [], outer
    for _ in range(MAX_WALK):  # inwards to the centre, never across it
        if wp is None or not driving(wp) or _side(wp.lane_id) != side:
            break
        near.append(wp)
        if abs(wp.lane_id) == 1:
            break
        wp = wp.get_left_lane()
    far: list[Any] = []
    if near and abs(near[-1].lane_id) == 1:
        wp = near[-1].get_left_lane()  # across the centre: -1 -> 1, 1 -> -1
        for _ in range(MAX_WALK):
            if wp is None or not driving(wp) or _side(wp.lane_id) == side:
                break
            far.append(wp)
            wp = wp.get_right_lane()  # away from the centre on the far side
    return near, far


def _track(wp: Any, length: float, ahead: bool, back: float = 0.0) -> list[WaypointRecord]:
    """Waypoints of ``wp``'s lane from ``back`` [m] behind it to ``length`` [m] ahead of it
    along ``+x`` (``ahead``: the lane drives ``+x``, so ``next`` goes ahead)."""
    forth, backward = ("next", "previous") if ahead else ("previous", "next")
    for _ in range(int(back / SAMPLE_STEP)):
        nxt = getattr(wp, backward)(SAMPLE_STEP)
        if not nxt:
            break
        wp = nxt[0]
    track = [WaypointRecord.of(wp)]
    for _ in range(int((length + back) / SAMPLE_STEP)):
        nxt = getattr(wp, forth)(SAMPLE_STEP)
        if not nxt:
            break
        wp = nxt[0]
        track.append(WaypointRecord.of(wp))
    return track


def lane_tracks(
    start: Any,
    road: Road,
    length: float,
    driving: Callable[[Any], bool],
    back: float = 0.0,
) -> list[list[WaypointRecord]]:
    """Waypoint tracks of the lanes of a muacp ``road`` at ``start``, the start's lane
    first: with oncoming lanes, the ``lanes - oncoming_lanes`` lanes of the start's side
    nearest the centre and the ``oncoming_lanes`` nearest it on the far side; on a one-way
    road the start's lane and the lanes to its left on its side. Each track runs from
    ``back`` [m] behind the start to ``length`` [m] ahead of it along the start's direction.
    Fewer tracks than lanes when the road has fewer.
    """
    near, far = cross_section(start, driving)
    forward = road.lanes - road.oncoming_lanes
    ids = [wp.lane_id for wp in near]
    if road.two_way:
        chosen_near, chosen_far = near[::-1][:forward][::-1], far[: road.oncoming_lanes]
        if len(chosen_near) < forward or len(chosen_far) < road.oncoming_lanes:
            return []
    else:
        k = ids.index(start.lane_id) if start.lane_id in ids else 0
        chosen_near, chosen_far = near[k : k + forward], []
    first = [wp for wp in chosen_near if wp.lane_id == start.lane_id]
    rest = [wp for wp in chosen_near if wp.lane_id != start.lane_id]
    return [_track(wp, length, True, back) for wp in first + rest] + [
        _track(wp, length, False, back) for wp in chosen_far
    ]


def ground_at(lane_map: LaneMap, x: float, y: float, yaw: float) -> tuple[float, float]:
    """Height [m] of the road under CARLA location ``(x, y)`` and its pitch [deg] for a car
    heading ``yaw`` [deg]: interpolated along the nearest recorded lane (every track is
    straight), the ends held beyond it; ``0, 0`` when no lane is recorded."""
    best: tuple[float, float, float] | None = None
    for track in lane_map.tracks:
        pts = np.array([[w.x, w.y] for w in track])
        if len(pts) < 2:
            continue
        u = (pts[-1] - pts[0]) / max(float(np.hypot(*(pts[-1] - pts[0]))), 1e-12)
        d = np.array([x, y]) - pts[0]
        lateral = abs(float(d[0] * u[1] - d[1] * u[0]))
        if best is not None and lateral >= best[0]:
            continue
        along, s = (pts - pts[0]) @ u, float(d @ u)
        z = float(np.interp(s, along, [w.z for w in track]))
        pitch = float(np.interp(s, along, [w.pitch for w in track]))
        best = (lateral, z, pitch * math.cos(math.radians(yaw - track[0].yaw)))
    return (0.0, 0.0) if best is None else (best[1], best[2])


def spectator_pose(
    frame: RoadFrame,
    states: Sequence[np.ndarray],
    ground: float,
    behind: float = 30.0,
    height: float = 20.0,
) -> tuple[float, float, float, float, float]:
    """CARLA pose ``(x, y, z, pitch, yaw)`` [m, deg] of a spectator ``behind`` [m] the
    fleet's centre along the road and ``height`` [m] above the road (height ``ground``),
    looking along ``+x`` down at that centre."""
    centre = np.mean(np.asarray(states, float)[:, :2], axis=0)
    x, y, yaw = muacp_to_carla(frame, [centre[0] - behind, centre[1], 0.0, 0.0])
    pitch = -math.degrees(math.atan2(height, behind))
    return x, y, ground + height, pitch, yaw
