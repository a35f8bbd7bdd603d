"""A CommonRoad highway scenario as a muacp start configuration (extra ``muacp[commonroad]``).

What is read: the lanelet network must be a straight multi-lane road (:func:`road_of`):
every lanelet straight (its centre within ``tolerance`` of the line through its ends), all
parallel to one direction, of one width, their centre lines a whole number of lane widths
apart and together covering consecutive lanes; a lane may be split into lanelets one after
the other. The lanes of the first lanelet's direction drive ``+x``; lanelets of the other
direction are oncoming and must lie to their left (right-hand traffic; muacp's oncoming
lanes are at the top). muacp's frame: ``x`` along that direction, ``y = 0`` at the right
edge of the rightmost ``+x`` lane.

Vehicles at time step 0: the ego of every planning problem (its initial state) and every
dynamic obstacle present then, each with its rectangle; ``lf``, ``lr`` scaled from muacp's
defaults by its length. One fleet per driving direction; its front-most vehicle is the LV,
the others FVs; an ego's target lane is the lane of its goal position (the lane holding the
goal shape's centre), an LV without a goal keeps its lane, FVs without one follow their LV.
``dt`` is the scenario's, ``steps`` the latest goal time step (else the last obstacle
step), ``limits.v_max`` raised to the fastest start when above muacp's default.

Curved roads are refused: they need muacp's road model to follow a reference line (the
road frame of :mod:`muacp.models.road` is a straight ``x``), the MPC's corridor and
references in a curvilinear (Frenet) frame, and footprints transformed by the curvature.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from muacp.config import Scenario, VehicleSpec
from muacp.models.limits import Limits
from muacp.models.road import Road
from muacp.models.vehicle import VehicleGeometry

DEFAULT_STEPS = 100
"""Episode length when the file has neither goal times nor obstacle trajectories [steps]."""
MIN_WIDTH = 0.5
"""A lanelet narrower than this is refused [m] (a zero width is a broken file)."""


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
                f"{np.ptp(lateral):.2f} m); curved roads are not supported (README)"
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
    width = float(np.median([w for _, _, w in rows]))
    if any(abs(w - width) > tolerance for _, _, w in rows):
        raise ValueError(f"lanelets: not all {width:.2f} m wide")
    low = min(o for o, _, _ in rows)
    slots = {}
    for offset, d, _ in rows:
        k = (offset - low) / width
        if abs(k - round(k)) * width > tolerance:
            raise ValueError("lanelets: centre lines are not whole lane widths apart")
        if slots.setdefault(round(k), d) != d:
            raise ValueError(f"lanelets: lane {round(k)} carries both directions")
    lanes = max(slots) + 1
    if sorted(slots) != list(range(lanes)):
        raise ValueError("lanelets: a lane is missing between the outer ones")
    dirs = [slots[k] for k in range(lanes)]
    if dirs[0] < 0:
        raise ValueError(
            "lanelets: oncoming lanes on the right of the road (left-hand traffic) are not "
            "supported"
        )
    if dirs != sorted(dirs, reverse=True):
        raise ValueError("lanelets: the directions alternate across the road")
    origin = a + (low - width / 2) * n
    road = Road(lanes=lanes, lane_width=width, oncoming_lanes=sum(d < 0 for d in dirs))
    return road, RoadFrame2D((float(origin[0]), float(origin[1])), math.atan2(e[1], e[0]))


@dataclass(frozen=True)
class _Vehicle:
    key: str
    x: float
    y: float
    phi: float
    v: float
    length: float
    width: float
    goal: tuple[float, float] | None  # goal centre in muacp's frame

    def __post_init__(self) -> None:
        names = {"x": "position", "y": "position", "phi": "orientation", "v": "velocity"}
        for field in ("x", "y", "phi", "v", "length", "width"):
            value = getattr(self, field)
            if not math.isfinite(value):
                raise ValueError(
                    f"{self.key}: {names.get(field, field)} {value} is not a finite number"
                )
        if self.goal is not None and not all(math.isfinite(g) for g in self.goal):
            raise ValueError(f"{self.key}: goal position is not finite")


def _geometry(length: float, width: float) -> VehicleGeometry:
    base = VehicleGeometry()
    k = length / base.length
    return VehicleGeometry(length=length, width=width, lf=base.lf * k, lr=base.lr * k)


def _vehicles(cr: Any, problems: Any, frame: RoadFrame2D) -> list[_Vehicle]:
    out = []
    for pid, problem in sorted(problems.planning_problem_dict.items()):
        s = problem.initial_state
        x, y, phi = frame.to_muacp(s.position, s.orientation)
        goal = None
        for state in problem.goal.state_list:
            shape = getattr(state, "position", None)
            if shape is not None and hasattr(shape, "center"):
                gx, gy, _ = frame.to_muacp(shape.center, 0.0)
                goal = (gx, gy)
                break
        length, width = 4.508, 1.61  # CommonRoad's default ego, the BMW 320i
        out.append(_Vehicle(f"ego{pid}", x, y, phi, float(s.velocity), length, width, goal))
    for obstacle in sorted(cr.dynamic_obstacles, key=lambda o: o.obstacle_id):
        s = obstacle.initial_state
        if s.time_step != 0 or not hasattr(obstacle.obstacle_shape, "length"):
            continue
        x, y, phi = frame.to_muacp(s.position, s.orientation)
        shape = obstacle.obstacle_shape
        out.append(
            _Vehicle(
                f"obs{obstacle.obstacle_id}",
                x,
                y,
                phi,
                float(getattr(s, "velocity", 0.0)),
                float(shape.length),
                float(shape.width),
                None,
            )
        )
    return out


def _steps(cr: Any, problems: Any, dt: float) -> int:
    ends = []
    for problem in problems.planning_problem_dict.values():
        for state in problem.goal.state_list:
            t = getattr(state, "time_step", None)
            if t is not None:
                ends.append(int(getattr(t, "end", t)))
    if not ends:
        ends = [int(o.prediction.final_time_step) for o in cr.dynamic_obstacles if o.prediction]
    return max(ends) if ends and max(ends) > 0 else DEFAULT_STEPS


def scenario_name(benchmark_id: str) -> str:
    """A muacp scenario name (an identifier) of a CommonRoad benchmark id."""
    name = re.sub(r"[^0-9a-zA-Z]+", "_", benchmark_id).strip("_").lower()
    return name if name[:1].isalpha() else f"cr_{name}"


def scenario_from_commonroad(path: Path | str, tolerance: float = 0.2) -> Scenario:
    """The muacp scenario of the CommonRoad file ``path`` (module docstring).

    :raises ValueError: commonroad-io missing, an unreadable file, a road that is not
        straight, no vehicle, or a vehicle muacp cannot start (naming it)
    """
    try:
        from commonroad.common.file_reader import CommonRoadFileReader
    except ImportError:
        raise ValueError(
            "commonroad: needs commonroad-io; install it with: pip install 'muacp[commonroad]'"
        ) from None
    try:
        cr, problems = CommonRoadFileReader(str(path)).open()
    except Exception as exc:  # the reader raises whatever its XML parser does
        raise ValueError(f"{path}: not a readable CommonRoad file ({exc})") from None
    try:
        road, frame = road_of(cr.lanelet_network, tolerance)
        found = _vehicles(cr, problems, frame)
    except (ValueError, TypeError, AttributeError) as exc:  # naming the lanelet or vehicle
        raise ValueError(f"{path}: {exc}") from None
    if not found:
        raise ValueError(f"{path}: no planning problem and no vehicle at time step 0")
    limits = Limits()
    v_max = max([limits.v_max] + [math.ceil(v.v) for v in found])
    specs = []
    for direction in (1, -1):
        group = [v for v in found if road.direction(road.lane_of(v.y)) == direction]
        if not group:
            continue
        fleet = "A" if direction > 0 else "B"
        lead = max(group, key=lambda v: direction * v.x)
        for v in sorted(group, key=lambda v: -direction * v.x):
            lane = road.lane_of(v.y)
            target = None if v.goal is None else road.lane_of(v.goal[1])
            heading = math.remainder(v.phi - road.heading(lane), 2 * math.pi)
            try:
                spec = VehicleSpec(
                    id=v.key,
                    role="LV" if v is lead else "FV",
                    lane=lane,
                    x=round(v.x, 6),
                    v=round(v.v, 6),
                    fleet=fleet,
                    target_lane=target,
                    y_offset=round(v.y - road.lane_centre(lane), 6),
                    heading=round(heading, 9),
                    geometry=_geometry(v.length, v.width),
                )
            except ValueError as exc:
                raise ValueError(f"{path}: {v.key}: {exc}") from None
            specs.append(spec)
    try:
        return Scenario(
            name=scenario_name(str(cr.scenario_id)),
            vehicles=tuple(specs),
            road=road,
            dt=float(cr.dt),
            steps=_steps(cr, problems, float(cr.dt)),
            limits=Limits(v_max=float(v_max)),
            description=f"imported from CommonRoad {cr.scenario_id} ({Path(path).name})",
        )
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None
