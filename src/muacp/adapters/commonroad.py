"""A muacp run as a CommonRoad benchmark (optional extra ``muacp[commonroad]``).

:func:`export_run` writes the episode of a run folder (``scenario.yaml``, ``episode.npz``) as

* a CommonRoad scenario (commonroad-io): one straight lanelet per lane of the road, from
  ``x_min - margin`` to ``x_max + margin`` of every position of the episode; lanes in ``+x``
  have their left bound at ``(i + 1) w``, oncoming lanes run ``x_max -> x_min`` with their
  left bound at ``i w``; neighbours are linked as adjacent (across the centre line with
  ``same_direction = False``), outer edges and the centre line are solid, lines between lanes
  of one direction dashed. Every vehicle that is not an FV (the LVs, the plant's traffic) is a
  dynamic obstacle with its whole trajectory;
* one planning problem per FV: its initial state, and as goal its target lane region as
  muacp judges it (centre within 0.5 m of the lane centre, heading within 0.05 rad of the lane
  direction, any time step of the episode);
* a solution (cooperative: one planning-problem solution per FV) with the FVs' trajectories
  for the kinematic single-track model **KS** of the CommonRoad vehicle models with the
  **BMW 320i** (vehicle type 2), and cost function **SM1**. KS is the kinematic bicycle of
  eq. (1) with the rear axle as reference point; the BMW 320i's axle distances (1.156 m,
  1.423 m) are muacp's default ``lf``, ``lr``, the nearest of the four vehicle types. SM1
  weights acceleration, steering angle, steering rate, path length, speed and orientation
  offsets, the nearest of CommonRoad's cost functions to eq. (16) (input, input-rate and
  tracking terms).

A muacp state ``[x, y, phi, v]`` (centre of gravity, its speed) becomes the KS state with the
same position and orientation, the rear-axle speed ``v cos(beta)`` and the steering angle
whose yaw rate is the trajectory's own: ``omega = (phi_{t+1} - phi_t) / dt``,
``sin(beta) = lr omega / v``, ``tan(delta) = (lf + lr) omega / (v cos(beta))`` (the same
relations as eq. (1)-(2); from the yaw rate, not the commanded angle, so that a run in
highway-env, whose bicycle turns less for one angle, exports the angle KS needs).
Orientations are written continuous around the lane direction (an oncoming lane's ``pi``).
"""

from __future__ import annotations

import logging
import math
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from muacp.config import Scenario
from muacp.models.road import Road
from muacp.records import EpisodeFrames, RunFolder

KS_LF = 1.1561957064
"""Centre of gravity to front axle of CommonRoad's BMW 320i (vehicle type 2) [m]."""
KS_LR = 1.4227170936
"""Centre of gravity to rear axle of the BMW 320i [m]."""
ROAD_MARGIN = 50.0
"""Road exported beyond the farthest position of the episode, both ends [m]."""
VERTEX_SPACING = 10.0
"""Longest distance between two vertices of a lanelet bound [m]."""
GOAL_LATERAL = 0.5
"""Half width of the goal band around the target lane centre [m] (muacp's "in lane")."""
GOAL_HEADING = 0.05
"""Half width of the goal's orientation interval [rad]."""
LANELET_ID0, FLEET_ID0, TRAFFIC_ID0, PROBLEM_ID0 = 1000, 2000, 3000, 4000
"""First CommonRoad id of the lanelets, fleet obstacles, traffic obstacles, planning
problems (lane / vehicle / traffic index added)."""
DECIMALS = 6
"""Decimal places of the numbers in the scenario XML (CommonRoad's default 4)."""
TRUCK_LENGTH = 7.0
"""Vehicles longer than this are exported as trucks [m]."""

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class ExportedFiles:
    """What :func:`export_run` wrote.

    :param scenario: the scenario XML (lanelets, obstacles, planning problems)
    :param solution: the solution XML (the FVs' trajectories)
    :param benchmark_id: the scenario's CommonRoad id
    :param problems: planning problem id of each FV
    :param obstacles: obstacle id of each other vehicle (LVs, traffic)
    """

    scenario: Path
    solution: Path
    benchmark_id: str
    problems: dict[str, int]
    obstacles: dict[str, int]


def map_name(name: str) -> str:
    """A CommonRoad map name (letters and digits) of a muacp scenario name."""
    parts = [p for p in "".join(c if c.isalnum() else " " for c in name).split() if p]
    return "".join(p[:1].upper() + p[1:] for p in parts) or "Muacp"


def wrap_near(phi: np.ndarray, heading: float) -> np.ndarray:
    """Angles [rad] shifted by whole turns to within ``pi`` of ``heading``."""
    return heading + np.remainder(np.asarray(phi, float) - heading + math.pi, 2 * math.pi) - math.pi


def ks_track(states: np.ndarray, dt: float, heading: float) -> np.ndarray:
    """``(T+1, 5)`` KS states ``[x, y, phi, v_rear, delta]`` of muacp states ``(T+1, 4)``
    (module docstring; the last step repeats the last yaw rate).

    :param heading: the lane direction the orientations are written around [rad]
    """
    z = np.asarray(states, float)
    phi = wrap_near(np.unwrap(z[:, 2]), heading)
    omega = np.diff(phi) / dt
    omega = np.append(omega, omega[-1:]) if len(omega) else np.zeros(1)
    v = np.maximum(z[:, 3], 0.0)
    moving = v > 1e-3
    sin_beta = np.where(moving, np.clip(KS_LR * omega / np.where(moving, v, 1.0), -1, 1), 0.0)
    v_rear = v * np.sqrt(1.0 - sin_beta**2)
    delta = np.where(
        v_rear > 1e-3,
        np.arctan((KS_LF + KS_LR) * omega / np.where(v_rear > 1e-3, v_rear, 1.0)),
        0.0,
    )
    return np.column_stack([z[:, 0], z[:, 1], phi, v_rear, delta])


def _require() -> None:
    """:raises ValueError: commonroad-io is not installed (the extra is missing)"""
    try:
        import commonroad  # noqa: F401
    except ImportError:
        raise ValueError(
            "commonroad: needs commonroad-io; install it with: pip install 'muacp[commonroad]'"
        ) from None


def _bounds(y_left: float, y_right: float, x_from: float, x_to: float) -> tuple[np.ndarray, ...]:
    """Left, centre and right vertices of a straight lanelet from ``x_from`` to ``x_to``."""
    n = max(2, int(math.ceil(abs(x_to - x_from) / VERTEX_SPACING)) + 1)
    xs = np.linspace(x_from, x_to, n)
    left = np.column_stack([xs, np.full(n, y_left)])
    right = np.column_stack([xs, np.full(n, y_right)])
    return left, 0.5 * (left + right), right


def lanelet_network(road: Road, x_min: float, x_max: float) -> Any:
    """The CommonRoad lanelet network of ``road`` between ``x_min`` and ``x_max`` [m]:
    lanelet ``LANELET_ID0 + i`` is muacp lane ``i`` (module docstring)."""
    from commonroad.scenario.lanelet import (
        Lanelet,
        LaneletNetwork,
        LaneletType,
        LineMarking,
        RoadUser,
    )

    e, n = road.lane_edges(), road.lanes
    solid, dashed = LineMarking.SOLID, LineMarking.DASHED
    lanelets = []
    for i in range(n):
        d = road.direction(i)
        # the driver's left and right neighbours: +x traffic looks up, oncoming down
        left, right = (i + 1, i - 1) if d > 0 else (i - 1, i + 1)
        left = left if 0 <= left < n else None
        right = right if 0 <= right < n else None
        same = {k: k is not None and road.direction(k) == d for k in (left, right)}
        if d > 0:
            verts = _bounds(e[i + 1], e[i], x_min, x_max)
        else:
            verts = _bounds(e[i], e[i + 1], x_max, x_min)
        lanelets.append(
            Lanelet(
                *verts,
                lanelet_id=LANELET_ID0 + i,
                adjacent_left=None if left is None else LANELET_ID0 + left,
                adjacent_left_same_direction=None if left is None else same[left],
                adjacent_right=None if right is None else LANELET_ID0 + right,
                adjacent_right_same_direction=None if right is None else same[right],
                line_marking_left_vertices=dashed if left is not None and same[left] else solid,
                line_marking_right_vertices=dashed if right is not None and same[right] else solid,
                lanelet_type={LaneletType.HIGHWAY},
                user_one_way={RoadUser.VEHICLE},
            )
        )
    return LaneletNetwork.create_from_lanelet_list(lanelets)


def _state(row: np.ndarray, step: int, kind: str = "ks") -> Any:
    """A CommonRoad state of a KS row ``[x, y, phi, v_rear, delta]`` at ``step``."""
    from commonroad.scenario.state import InitialState, KSState

    position = np.array([row[0], row[1]])
    if kind == "initial":
        return InitialState(
            position=position,
            orientation=float(row[2]),
            velocity=float(row[3]),
            acceleration=0.0,
            yaw_rate=0.0,
            slip_angle=0.0,
            time_step=step,
        )
    return KSState(
        position=position,
        orientation=float(row[2]),
        velocity=float(row[3]),
        steering_angle=float(row[4]),
        time_step=step,
    )


def _trajectory(track: np.ndarray, first: int = 0) -> Any:
    """A CommonRoad trajectory of KS rows from time step ``first``."""
    from commonroad.scenario.trajectory import Trajectory

    return Trajectory(first, [_state(row, first + k) for k, row in enumerate(track)])


def dynamic_obstacle(
    obstacle_id: int, track: np.ndarray, length: float, width: float, first: int = 0
) -> Any:
    """A CommonRoad dynamic obstacle driving KS rows ``track`` from time step ``first``."""
    from commonroad.geometry.shape import Rectangle
    from commonroad.prediction.prediction import TrajectoryPrediction
    from commonroad.scenario.obstacle import DynamicObstacle, ObstacleType

    shape = Rectangle(length=float(length), width=float(width))
    kind = ObstacleType.TRUCK if length > TRUCK_LENGTH else ObstacleType.CAR
    return DynamicObstacle(
        obstacle_id,
        kind,
        shape,
        _state(track[0], first, "initial"),
        TrajectoryPrediction(_trajectory(track[1:], first + 1), shape),
    )


@dataclass(frozen=True)
class Tracks:
    """Every vehicle of an episode as KS rows.

    :param fleet: fleet id -> ``(T+1, 5)`` KS rows
    :param traffic: traffic id -> (first step, KS rows of the steps it exists)
    :param sizes: id -> (length, width) [m]
    :param x_range: least and greatest ``x`` of the episode [m]
    """

    fleet: dict[str, np.ndarray]
    traffic: dict[str, tuple[int, np.ndarray]]
    sizes: dict[str, tuple[float, float]]
    x_range: tuple[float, float]


def episode_tracks(scenario: Scenario, frames: EpisodeFrames) -> Tracks:
    """The KS rows of every vehicle of an episode."""
    road, dt = scenario.road, scenario.dt
    fleet, traffic, sizes = {}, {}, {}
    xs = [frames.states[:, :, 0].ravel()]
    for k, vid in enumerate(map(str, frames.ids)):
        heading = road.heading(scenario.vehicle(vid).lane)
        fleet[vid] = ks_track(frames.states[:, k], dt, heading)
        sizes[vid] = (float(frames.sizes[k, 0]), float(frames.sizes[k, 1]))
    for m, tid in enumerate(map(str, frames.traffic_ids)):
        z = frames.traffic_states[:, m]
        alive = np.flatnonzero(np.isfinite(z).all(axis=1))
        if len(alive) < 2:
            continue
        first, last = int(alive[0]), int(alive[-1])
        z = z[first : last + 1]
        heading = 0.0 if math.cos(float(z[0, 2])) >= 0 else math.pi
        traffic[tid] = (first, ks_track(z, dt, heading))
        sizes[tid] = (float(frames.traffic_sizes[m, 0]), float(frames.traffic_sizes[m, 1]))
        xs.append(z[:, 0])
    every = np.concatenate(xs)
    return Tracks(fleet, traffic, sizes, (float(every.min()), float(every.max())))


def _goal(road: Road, lane: int, x_range: tuple[float, float], steps: int) -> Any:
    """The goal region of an FV: muacp's target-lane band, any time of the episode."""
    from commonroad.common.util import AngleInterval, Interval
    from commonroad.geometry.shape import Rectangle
    from commonroad.planning.goal import GoalRegion
    from commonroad.scenario.state import CustomState

    x0, x1 = x_range
    band = Rectangle(
        length=x1 - x0,
        width=2 * GOAL_LATERAL,
        center=np.array([0.5 * (x0 + x1), road.lane_centre(lane)]),
        orientation=0.0,
    )
    h = road.heading(lane)
    state = CustomState(
        position=band,
        orientation=AngleInterval(h - GOAL_HEADING, h + GOAL_HEADING),
        time_step=Interval(0, steps),
    )
    return GoalRegion([state])


def commonroad_scenario(
    scenario: Scenario, tracks: Tracks, fv_as_obstacles: bool = False
) -> tuple[Any, dict[str, int]]:
    """The CommonRoad scenario of an episode and the obstacle id of each vehicle in it.

    :param fv_as_obstacles: the FVs are obstacles too (criticality), not planning problems
    """
    from commonroad.scenario.scenario import Scenario as CRScenario
    from commonroad.scenario.scenario import ScenarioID, Tag

    road = scenario.road
    cr = CRScenario(
        scenario.dt,
        ScenarioID(
            cooperative=True,
            map_name=map_name(scenario.name),
            configuration_id=1,
            obstacle_behavior="T",
            prediction_id=1,
        ),
        author="muacp",
        affiliation="muacp",
        source=f"muacp run of scenario {scenario.name}",
        tags={
            Tag.HIGHWAY,
            Tag.MULTI_LANE,
            Tag.LANE_CHANGE,
            Tag.ONCOMING_TRAFFIC if road.two_way else Tag.NO_ONCOMING_TRAFFIC,
        },
    )
    x0, x1 = tracks.x_range
    cr.add_objects(lanelet_network(road, x0 - ROAD_MARGIN, x1 + ROAD_MARGIN))
    ids: dict[str, int] = {}
    for k, spec in enumerate(scenario.vehicles):
        if spec.role == "FV" and not fv_as_obstacles:
            continue
        ids[spec.id] = FLEET_ID0 + k
        cr.add_objects(
            dynamic_obstacle(ids[spec.id], tracks.fleet[spec.id], *tracks.sizes[spec.id])
        )
    for m, (tid, (first, track)) in enumerate(sorted(tracks.traffic.items())):
        ids[tid] = TRAFFIC_ID0 + m
        cr.add_objects(dynamic_obstacle(ids[tid], track, *tracks.sizes[tid], first=first))
    return cr, ids


def planning_problems(scenario: Scenario, tracks: Tracks) -> tuple[Any, dict[str, int]]:
    """One planning problem per FV (its start, its target lane band) and their ids."""
    from commonroad.planning.planning_problem import PlanningProblem, PlanningProblemSet

    x0, x1 = tracks.x_range
    problems, ids = [], {}
    for k, spec in enumerate(scenario.vehicles):
        if spec.role != "FV":
            continue
        ids[spec.id] = PROBLEM_ID0 + k
        goal = _goal(scenario.road, scenario.target_lane(spec), (x0, x1), scenario.steps)
        start = _state(tracks.fleet[spec.id][0], 0, "initial")
        problems.append(PlanningProblem(ids[spec.id], start, goal))
    return PlanningProblemSet(problems), ids


def solution(benchmark_id: Any, tracks: Tracks, problems: dict[str, int]) -> Any:
    """The cooperative solution: each FV's trajectory, KS / BMW 320i / SM1."""
    from commonroad.common.solution import (
        CostFunction,
        PlanningProblemSolution,
        Solution,
        VehicleModel,
        VehicleType,
    )

    return Solution(
        benchmark_id,
        [
            PlanningProblemSolution(
                planning_problem_id=pid,
                vehicle_model=VehicleModel.KS,
                vehicle_type=VehicleType.BMW_320i,
                cost_function=CostFunction.SM1,
                trajectory=_trajectory(tracks.fleet[vid]),
            )
            for vid, pid in problems.items()
        ],
    )


def export_run(run_dir: Path | str, out_dir: Path | str | None = None) -> ExportedFiles:
    """Write the episode of run folder ``run_dir`` as a CommonRoad scenario and solution.

    :param out_dir: the folder to write (default ``RUN_DIR/commonroad``); it must not exist
        or be empty, and is written whole or not at all
    :raises ValueError: commonroad-io missing, not a run folder, or no FV to plan for
    """
    _require()
    from commonroad.common.file_writer import CommonRoadFileWriter, OverwriteExistingFile
    from commonroad.common.solution import CommonRoadSolutionWriter
    from commonroad.scenario.scenario import Location

    folder = RunFolder.open(run_dir)
    sc, frames = folder.episode()
    if not any(spec.role == "FV" for spec in sc.vehicles):
        raise ValueError(f"RUN_DIR: {folder.path}: no FV, so no planning problem to export")
    out = Path(out_dir) if out_dir is not None else folder.path / "commonroad"
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise ValueError(f"--out: {out} exists and is not an empty folder")
    tracks = episode_tracks(sc, frames)
    cr, obstacles = commonroad_scenario(sc, tracks)
    problem_set, problems = planning_problems(sc, tracks)
    benchmark = str(cr.scenario_id)
    out.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{out.name}-", dir=out.parent))
    try:
        writer = CommonRoadFileWriter(
            cr, problem_set, "muacp", "muacp", cr.source, cr.tags, Location(), DECIMALS
        )
        writer.write_to_file(str(staging / f"{benchmark}.xml"), OverwriteExistingFile.ALWAYS)
        CommonRoadSolutionWriter(solution(cr.scenario_id, tracks, problems)).write_to_file(
            str(staging), f"solution_{benchmark}.xml", overwrite=True
        )
        if out.exists():
            out.rmdir()
        staging.chmod(0o755)
        staging.rename(out)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    log.info(
        "CommonRoad %s: %d lanelets, %d obstacles, %d planning problems, written to %s",
        benchmark,
        sc.road.lanes,
        len(obstacles),
        len(problems),
        out,
    )
    return ExportedFiles(
        out / f"{benchmark}.xml", out / f"solution_{benchmark}.xml", benchmark, problems, obstacles
    )
