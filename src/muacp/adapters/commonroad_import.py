"""A CommonRoad highway scenario as a muacp start configuration (extra ``muacp[commonroad]``).

What is read: the lanelet network must be a straight multi-lane road (:func:`road_of`):
every lanelet straight (its centre within ``tolerance`` of the line through its ends), all
parallel to one direction, the lanelets of one lane of one width (the median of theirs),
neighbouring lanes' centre lines half their two widths apart and together covering
consecutive lanes; a lane may be split into lanelets one after the other. The lanes of the
first lanelet's direction drive ``+x``; lanelets of the other direction are oncoming and
must lie to their left (right-hand traffic; muacp's oncoming lanes are at the top).
muacp's frame: ``x`` along that direction, ``y = 0`` at the right edge of the rightmost
``+x`` lane.

Vehicles at time step 0: the ego of every planning problem (its initial state) and every
dynamic obstacle present then, each with its rectangle; ``lf``, ``lr`` scaled from muacp's
defaults by its length. One fleet per driving direction; its front-most vehicle is the LV,
the others FVs; an ego's target lane is the lane of its goal position (the lane holding the
goal shape's centre), an LV without a goal keeps its lane, FVs without one follow their LV.
``dt`` is the scenario's, ``steps`` the latest goal time step (else the last obstacle
step), ``limits.v_max`` raised to the fastest start when above muacp's default.

A network that is not straight is read as a curved road (:func:`curved_road_of`): the
same-direction lanes beside the lanelet under the first ego's start, followed along their
successors and predecessors (at a split the straightest branch; the road ends where a lane
ends or two merge). Lanes that run beside them for a while, an on-ramp's acceleration lane
or a lane added or dropped, are taken as lanes that begin and end. Its reference line is the
right edge of the rightmost lane, through points :data:`PATH_STEP` apart; each lane's width
the mean of its lanelets' widths (a lane beside the carriageway: their median), which must
lie within ``6 * tolerance`` of each other along the lane (``description`` says what was
read). The lanelets of the other direction that CommonRoad puts beside the carriageway's
leftmost lanes on their left (``adj_left``, not of the same direction), their neighbours
further out and the lanelets that follow them while they run beside the road are its
oncoming lanes (muacp's top ``oncoming_lanes``), each of its own width; one that does not
run beside the whole road begins and ends there (``lane_starts``, ``lane_ends``). Oncoming
lanes that muacp cannot lay out are left out, and ``description`` says why; oncoming
lanes on the right of the carriageway (left-hand traffic) are refused. States are
curvilinear there (:mod:`muacp.models.curvilinear`).

Benchmarks (a file with a planning problem that muacp did not export): muacp plans the ego,
or with ``fleet = N`` the ego and the ``N - 1`` vehicles nearest to it at time step 0 (the
ego leads, the others form up behind it as FVs, its goal lane is the target); every other
recorded vehicle is replayed along its recorded trajectory
(:class:`~muacp.config.RecordedVehicle`, :mod:`muacp.simulation.replay`). Uncertain recorded
values (a position region, an orientation interval) are read at their middle. A file muacp
exported plans every vehicle, as before.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from muacp.adapters.commonroad_roads import CROSSING_ANGLE as CROSSING_ANGLE
from muacp.adapters.commonroad_roads import CROSSING_STEP as CROSSING_STEP
from muacp.adapters.commonroad_roads import MIN_WIDTH as MIN_WIDTH
from muacp.adapters.commonroad_roads import PATH_SMOOTHING as PATH_SMOOTHING
from muacp.adapters.commonroad_roads import PATH_STEP as PATH_STEP
from muacp.adapters.commonroad_roads import CurvedFrame as CurvedFrame
from muacp.adapters.commonroad_roads import RoadFrame2D as RoadFrame2D
from muacp.adapters.commonroad_roads import (
    curved_road_of,
    road_of,
)
from muacp.config import RecordedVehicle, Scenario, VehicleSpec
from muacp.models.limits import Limits
from muacp.models.road import Road
from muacp.models.vehicle import scaled_geometry

DEFAULT_STEPS = 100
"""Episode length when the file has neither goal times nor obstacle trajectories [steps]."""
PLANNER_DT = 0.05
"""The step a benchmark is planned and simulated with, when its recorded step allows [s]."""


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
    speed: float | None = None  # an LV's cruise speed, when its start speed misses the goal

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


def _exact(value: Any) -> Any:
    """A state's value, or the middle of an uncertain one (a shape's centre, an interval's
    midpoint), as recorded datasets give for some vehicles."""
    if hasattr(value, "center"):
        return np.asarray(value.center, float)
    if hasattr(value, "start") and hasattr(value, "end"):
        return 0.5 * (float(value.start) + float(value.end))
    return value


def _pose(state: Any, frame: Any) -> tuple[float, float, float, float]:
    """muacp ``x, y, phi, v`` of a CommonRoad state."""
    x, y, phi = frame.to_muacp(_exact(state.position), float(_exact(state.orientation)))
    return x, y, phi, float(_exact(getattr(state, "velocity", 0.0)))


def _record(obstacle: Any, frame: Any, dt: float) -> RecordedVehicle:
    """The recorded trajectory of a dynamic obstacle in muacp's road frame."""
    states = [obstacle.initial_state]
    prediction = getattr(obstacle, "prediction", None)
    trajectory = getattr(prediction, "trajectory", None)
    if trajectory is not None:
        states += [s for s in trajectory.state_list if s.time_step > states[0].time_step]
    rows = []
    for s in states:
        x, y, phi, v = _pose(s, frame)
        rows.append((round(x, 6), round(y, 6), round(phi, 9), round(v, 6)))
    shape = obstacle.obstacle_shape
    return RecordedVehicle(
        id=f"obs{obstacle.obstacle_id}",
        states=tuple(rows),
        start=round(states[0].time_step * dt, 9),
        step=dt,
        length=float(shape.length),
        width=float(shape.width),
    )


def goal_speed(state: Any, ahead: float, v: float, dt: float) -> float | None:
    """The cruise speed [m/s] an ego needs for a goal position ``ahead`` [m] along the road,
    or None when its start speed ``v`` gets it there: the goal state's time interval
    (``time_step``, steps of ``dt``) read at its middle, the speed that covers ``ahead`` by
    then, kept inside the goal's velocity interval when it has one. An ego that starts from
    rest with a goal ahead would otherwise keep its start speed and never reach it."""
    interval = getattr(state, "time_step", None)
    if interval is None or not hasattr(interval, "end") or ahead <= 0.0:
        return None
    if v * float(interval.end) * dt >= ahead:
        return None  # at its start speed it is there in time
    middle = max(0.5 * (float(interval.start) + float(interval.end)) * dt, dt)
    speed = ahead / middle
    velocity = getattr(state, "velocity", None)
    if velocity is not None and hasattr(velocity, "end"):
        speed = min(max(speed, float(velocity.start)), float(velocity.end))
    return round(speed, 6) if speed > 0.0 else None


def _vehicles(cr: Any, problems: Any, frame: Any) -> list[_Vehicle]:
    out = []
    for pid, problem in sorted(problems.planning_problem_dict.items()):
        s = problem.initial_state
        x, y, phi, v = _pose(s, frame)
        goal, speed = None, None
        for state in problem.goal.state_list:
            shape = getattr(state, "position", None)
            if shape is not None and hasattr(shape, "center"):
                gx, gy, _ = frame.to_muacp(shape.center, 0.0)
                goal = (gx, gy)
                speed = goal_speed(state, gx - x, v, float(cr.dt))
                break
        length, width = 4.508, 1.61  # CommonRoad's default ego, the BMW 320i
        out.append(_Vehicle(f"ego{pid}", x, y, phi, v, length, width, goal, speed))
    for obstacle in sorted(cr.dynamic_obstacles, key=lambda o: o.obstacle_id):
        s = obstacle.initial_state
        if s.time_step != 0 or not hasattr(obstacle.obstacle_shape, "length"):
            continue
        x, y, phi, v = _pose(s, frame)
        shape = obstacle.obstacle_shape
        out.append(
            _Vehicle(
                f"obs{obstacle.obstacle_id}",
                x,
                y,
                phi,
                v,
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


def planner_step(recorded_dt: float, steps: int) -> tuple[float, int]:
    """The step [s] and episode length [steps] muacp plans a benchmark recorded at
    ``recorded_dt`` for ``steps`` steps with: :data:`PLANNER_DT` when the recorded step is a
    whole multiple of it (the recorded times are then planner steps), else the recorded step."""
    ratio = recorded_dt / PLANNER_DT
    if ratio >= 1.0 and abs(ratio - round(ratio)) < 1e-9:
        return PLANNER_DT, steps * round(ratio)
    return recorded_dt, steps


def _is_muacp_export(cr: Any) -> bool:
    """The file was written by ``muacp export commonroad``."""
    return str(getattr(cr, "source", "") or "").startswith("muacp run of")


def _start_position(cr: Any, problems: Any) -> Any:
    """Where the carriageway of a curved road is looked for: the first ego's start, else the
    first vehicle's."""
    for _, problem in sorted(problems.planning_problem_dict.items()):
        return problem.initial_state.position
    for obstacle in sorted(cr.dynamic_obstacles, key=lambda o: o.obstacle_id):
        return obstacle.initial_state.position
    raise ValueError("no planning problem and no vehicle at time step 0")


def _read_road(cr: Any, problems: Any, tolerance: float) -> tuple[Road, Any, str]:
    """The road, its frame and a note for ``description``: straight when the network is,
    else curved (:func:`curved_road_of`)."""
    try:
        road, frame = road_of(cr.lanelet_network, tolerance)
        return road, frame, ""
    except ValueError as straight:
        if "not straight" not in str(straight) and "not parallel" not in str(straight):
            raise
    road, curved, read = curved_road_of(
        cr.lanelet_network, _start_position(cr, problems), 3 * tolerance
    )
    low, high = read["widths"]
    each = "/".join(f"{w:.2f}" for w in read["lane_widths"])
    note = (
        f"; curved road of lanelets {read['lanelets'][0]}..., {read['length']:.0f} m, "
        f"lane widths read as {each} m (its lanelets {low:.2f}-{high:.2f} m wide)"
    )
    for lane, begin, end, ids in read["side"]:
        note += f"; lane {lane} (lanelets {ids}) from {begin:.0f} to {end:.0f} m"
    for lane, pieces, ids in read["oncoming"]:
        note += f"; oncoming lane {lane} (lanelets {ids})"
        if any(m.lane == lane for m in (*road.lane_starts, *road.lane_ends)):
            note += " from " + ", ".join(f"{b:.0f} to {a:.0f} m" for a, b in pieces[::-1])
    if read["oncoming_left_out"]:
        note += f"; oncoming lanes left out ({read['oncoming_left_out']})"
    return road, curved, note


def _split_fleet(
    cr: Any, found: list[_Vehicle], fleet: int | None, frame: Any
) -> tuple[list[_Vehicle], list[RecordedVehicle]]:
    """The vehicles muacp plans and the recorded ones it replays (``fleet``: see
    :func:`scenario_from_commonroad`)."""
    egos = [v for v in found if v.key.startswith("ego")]
    if fleet is None:
        fleet = 1 if egos and not _is_muacp_export(cr) else len(found)
    if not 1 <= fleet <= len(found):
        raise ValueError(f"--fleet: must be in [1, {len(found)}], got {fleet}")
    if fleet == len(found):
        return found, []
    first = egos[0] if egos else found[0]
    others = sorted(
        (v for v in found if v not in egos),
        key=lambda v: math.hypot(v.x - first.x, v.y - first.y),
    )
    planned = {v.key for v in [*egos, *others][: max(fleet, len(egos))]}
    by_key = {f"obs{o.obstacle_id}": o for o in cr.dynamic_obstacles}
    recorded = [_record(by_key[v.key], frame, float(cr.dt)) for v in found if v.key not in planned]
    return [v for v in found if v.key in planned], recorded


def _fleet_specs(road: Road, found: list[_Vehicle], benchmark: bool) -> list[VehicleSpec]:
    """One fleet per driving direction; its front-most vehicle leads, in a benchmark its ego
    (the vehicles taken over form up behind it in its goal lane)."""
    specs = []
    for direction in (1, -1):
        group = [v for v in found if road.direction(road.lane_of(v.y)) == direction]
        if not group:
            continue
        lead = max(group, key=lambda v: direction * v.x)
        egos = [v for v in group if v.key.startswith("ego")]
        if benchmark and egos:
            lead = egos[0]
        for v in sorted(group, key=lambda v: -direction * v.x):
            lane = road.lane_of(v.y)
            try:
                spec = VehicleSpec(
                    id=v.key,
                    role="LV" if v is lead else "FV",
                    lane=lane,
                    x=round(v.x, 6),
                    v=round(v.v, 6),
                    fleet="A" if direction > 0 else "B",
                    target_lane=None if v.goal is None else road.lane_of(v.goal[1]),
                    speed=v.speed if v is lead else None,
                    y_offset=round(v.y - road.lane_centre(lane), 6),
                    heading=round(math.remainder(v.phi - road.heading(lane), 2 * math.pi), 9),
                    geometry=scaled_geometry(v.length, v.width),
                )
            except ValueError as exc:
                raise ValueError(f"{v.key}: {exc}") from None
            specs.append(spec)
    return specs


def scenario_from_commonroad(
    path: Path | str, tolerance: float = 0.2, fleet: int | None = None
) -> Scenario:
    """The muacp scenario of the CommonRoad file ``path`` (module docstring).

    :param fleet: how many vehicles muacp plans: the planning problems' egos and the recorded
        vehicles nearest the first ego; every other recorded vehicle is replayed. None: 1 for
        a benchmark with a planning problem, every vehicle for a file muacp exported (or one
        without a planning problem)
    :raises ValueError: commonroad-io missing, an unreadable file, a road muacp cannot
        model, no vehicle, or a vehicle muacp cannot start (naming it)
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
        road, frame, note = _read_road(cr, problems, tolerance)
        found = _vehicles(cr, problems, frame)
        if not found:
            raise ValueError("no planning problem and no vehicle at time step 0")
        found, recorded = _split_fleet(cr, found, fleet, frame)
        benchmark = bool(recorded) or (
            any(v.key.startswith("ego") for v in found) and not _is_muacp_export(cr)
        )
        specs = _fleet_specs(road, found, benchmark)
    except (ValueError, TypeError, AttributeError) as exc:  # naming the lanelet or vehicle
        raise ValueError(f"{path}: {exc}") from None
    if recorded:
        note += f"; {len(recorded)} recorded vehicles replayed"
    v_max = max([Limits().v_max] + [math.ceil(v.v) for v in found])
    dt, steps = float(cr.dt), _steps(cr, problems, float(cr.dt))
    if benchmark:  # a benchmark: the planner's own step, the records interpolated to it
        dt, steps = planner_step(dt, steps)
    try:
        return Scenario(
            name=scenario_name(str(cr.scenario_id)),
            vehicles=tuple(specs),
            road=road,
            dt=dt,
            steps=steps,
            limits=Limits(v_max=float(v_max)),
            description=f"imported from CommonRoad {cr.scenario_id} ({Path(path).name}){note}",
            recorded=tuple(recorded),
        )
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None
