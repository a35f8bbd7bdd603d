"""Episode metrics (SPEC section 7), all on the simulator's ground truth.

* collision: two exact footprints intersect at some step (Shapely), fleet against fleet or
  against the plant's uncontrolled traffic, or the plant itself reports a crash (highway-env's
  ``crashed`` flag);
* min_gap: smallest distance between two footprints of the fleet over the episode [m];
  min_gap_traffic: smallest distance between a fleet vehicle and a traffic vehicle [m];
* line crossings: steps at which a corner of a vehicle lies beyond the solid centre line,
  on the other direction's side;
* road departures: vehicle-steps at which a corner of a vehicle lies more than
  ``ROAD_TOLERANCE`` beyond the road's outer edges (``y = 0`` and ``y = lanes * lane_width``:
  off the paved road; the planner's road rows keep the corners on it, conservatively);
* in target lane: centre within 0.5 m of the target lane centre and heading within 0.05 rad
  of the lane direction; navigation time: the first time all vehicles are in their target
  lanes [s]; success: that happens, with no collision, no line crossing and no road
  departure (the last two are our additions to SPEC 7: a vehicle that breaks the traffic
  rule or leaves the road has not done the task either);
* averaged velocity / heading: means over the tested vehicles and all steps, heading
  relative to the lane direction (negative = towards lower-numbered lanes for +x traffic);
* smoothness: RMS heading rate, commanded jerk and steering rate, measured jerk (tested);
* solve time per planning call (median / p95 / max) [ms], overall and per vehicle: the whole
  call (``solve_time_ms``) and the optimizer alone (``optimizer_time_ms``, the fast path and
  any IPOPT fallback); solver failures, fallbacks, backups.

:func:`episode_metrics` returns them as a frozen :class:`EpisodeMetrics`: ``to_json()`` is
``result.json``, ``row()`` the flat row of an experiment's ``runs.csv``.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from itertools import combinations
from typing import Any

import numpy as np
import shapely

from muacp.models.footprint import corners, corners_of
from muacp.models.frames import wrap_angle
from muacp.planning.interface import PlannerOutput
from muacp.simulation.simulator import Episode

LANE_TOLERANCE = 0.5
"""Largest lateral offset from the target lane centre that counts as in the lane [m]."""
HEADING_TOLERANCE = 0.05
"""Largest heading error that counts as aligned with the lane [rad]."""
ROAD_TOLERANCE = 0.05
"""How far a corner may lie beyond a road edge before it counts as a departure [m]."""


def footprint_polygons(states: np.ndarray, lengths: np.ndarray, widths: np.ndarray) -> np.ndarray:
    """Polygons ``(T, V)`` of all vehicles at all steps from states ``(T, V, 4)``."""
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
    """Vehicle-steps with a corner more than ``ROAD_TOLERANCE`` beyond the outer edges."""
    low, high = -ROAD_TOLERANCE, episode.scenario.road.width + ROAD_TOLERANCE
    states = episode.states()
    count = 0
    for k, spec in enumerate(episode.scenario.vehicles):
        ys = corners_of(states[:, k], spec.geometry.length, spec.geometry.width)[..., 1]
        count += int(np.sum(np.any((ys < low) | (ys > high), axis=1)))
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


@dataclass(frozen=True)
class Smoothness:
    """RMS smoothness of the tested vehicles (:func:`smoothness`).

    :param rms_heading_rate: heading rate [rad/s]
    :param rms_jerk: commanded jerk ``da/dt`` [m/s^3]
    :param rms_steer_rate: commanded steering rate [rad/s]
    :param rms_measured_jerk: second difference of the ground-truth speed [m/s^3]
    """

    rms_heading_rate: float
    rms_jerk: float
    rms_steer_rate: float
    rms_measured_jerk: float


def smoothness(episode: Episode, tested: list[int]) -> Smoothness:
    """RMS over the tested vehicles of the heading rate [rad/s], the commanded jerk
    ``da/dt`` [m/s^3], the commanded steering rate [rad/s] and the measured jerk (second
    difference of the ground-truth speed) [m/s^3]."""
    dt = episode.scenario.dt
    states, controls = episode.states()[:, tested], episode.controls()[:, tested]
    heading_rate = np.diff(np.unwrap(states[..., 2], axis=0), axis=0) / dt
    measured_jerk = np.diff(states[..., 3], n=2, axis=0) / dt**2

    def rms(x: np.ndarray) -> float:
        return float(np.sqrt(np.mean(x**2))) if x.size else 0.0

    return Smoothness(
        rms_heading_rate=rms(heading_rate),
        rms_jerk=rms(np.diff(controls[..., 0], axis=0) / dt),
        rms_steer_rate=rms(np.diff(controls[..., 1], axis=0) / dt),
        rms_measured_jerk=rms(measured_jerk),
    )


@dataclass(frozen=True)
class TimeStats:
    """Summary of per-call planning times.

    :param median: median [ms]
    :param p95: 95th percentile [ms]
    :param max: maximum [ms]
    """

    median: float
    p95: float
    max: float


def time_stats(times_ms: np.ndarray | list[float]) -> TimeStats:
    """Median, 95th percentile and maximum of planning times [ms]."""
    t = np.asarray(times_ms, dtype=float)
    return TimeStats(float(np.median(t)), float(np.percentile(t, 95)), float(t.max()))


@dataclass(frozen=True)
class VehicleMetrics:
    """One vehicle's entry of ``result.json``.

    :param id: the vehicle
    :param role: ``LV`` or ``FV``
    :param fleet: its platoon
    :param target_lane: the lane it is sent to
    :param reached_time: first time it is in its target lane [s] (None: never)
    :param backup_activations: steps at which its backup plan was taken
    :param solver_failures: steps at which no solver returned a usable plan
    :param solve_time_ms: its planning-call times [ms]
    """

    id: str
    role: str
    fleet: str
    target_lane: int
    reached_time: float | None
    backup_activations: int
    solver_failures: int
    solve_time_ms: TimeStats


ROW_FIELDS = (
    "seed",
    "success",
    "collision",
    "line_crossings",
    "road_departures",
    "navigation_time",
    "avg_velocity",
    "avg_heading",
    "min_gap",
    "rms_heading_rate",
    "rms_jerk",
    "rms_steer_rate",
)
"""Fields copied as they are into a row, before the solve times."""
ROW_COUNTS = ("solver_fallbacks", "solver_failures", "backup_activations", "steps")
"""Fields copied into a row after the solve times."""


@dataclass(frozen=True)
class EpisodeMetrics:
    """The metrics of one episode, in the order ``result.json`` writes them (see the module
    docstring for each).

    :param scenario: scenario name
    :param method: planning method
    :param seed: the run's seed
    :param success: all vehicles reached their target lanes, with no collision, no line
        crossing and no road departure
    :param collision: footprints intersect, or the plant reported a crash
    :param line_crossings: vehicle-steps across the solid centre line
    :param road_departures: vehicle-steps off the road
    :param navigation_time: first time all vehicles are in their target lanes [s] (None:
        never)
    :param avg_velocity: mean speed of the tested vehicles [m/s]
    :param avg_heading: mean heading of the tested vehicles relative to their lanes [rad]
    :param rms_heading_rate: [rad/s], see :class:`Smoothness`
    :param rms_jerk: [m/s^3]
    :param rms_steer_rate: [rad/s]
    :param rms_measured_jerk: [m/s^3]
    :param min_gap: smallest gap between two fleet footprints [m] (None: one vehicle)
    :param min_gap_traffic: smallest gap from the fleet to traffic [m] (None: no traffic)
    :param footprint_collision: footprints intersect (the plant's own flag aside)
    :param sim: the simulator that ran
    :param traffic_vehicles: number of the plant's uncontrolled vehicles
    :param plant_events: what the plant reported (e.g. ``crashed``)
    :param solve_time_ms: whole planning calls [ms]
    :param optimizer_time_ms: the optimizer alone [ms]
    :param solver_fallbacks: vehicle-steps at which IPOPT answered for the fast path
    :param solver_failures: vehicle-steps with no usable plan
    :param backup_activations: vehicle-steps at which the backup plan was taken
    :param steps: episode length
    :param dt: step [s]
    :param vehicles: per-vehicle entries, in scenario order
    """

    scenario: str
    method: str
    seed: int
    success: bool
    collision: bool
    line_crossings: int
    road_departures: int
    navigation_time: float | None
    avg_velocity: float
    avg_heading: float
    rms_heading_rate: float
    rms_jerk: float
    rms_steer_rate: float
    rms_measured_jerk: float
    min_gap: float | None
    min_gap_traffic: float | None
    footprint_collision: bool
    sim: str
    traffic_vehicles: int
    plant_events: dict[str, Any]
    solve_time_ms: TimeStats
    optimizer_time_ms: TimeStats
    solver_fallbacks: int
    solver_failures: int
    backup_activations: int
    steps: int
    dt: float
    vehicles: tuple[VehicleMetrics, ...]

    def as_dict(self) -> dict[str, Any]:
        """The nested mapping of ``result.json``, keys in field order."""
        return asdict(self)

    def to_json(self) -> str:
        """The text of ``result.json``."""
        return json.dumps(self.as_dict(), indent=2) + "\n"

    def row(self, run: int | None = None) -> dict[str, Any]:
        """The flat per-episode row of ``runs.csv`` (experiment jobs and tables).

        :param run: the run number within its experiment group, a column after ``sim``
            (None: no such column)
        """
        head: dict[str, Any] = {"scenario": self.scenario, "method": self.method, "sim": self.sim}
        if run is not None:
            head["run"] = run
        return {
            **head,
            **{k: getattr(self, k) for k in ROW_FIELDS},
            "solve_ms_median": self.solve_time_ms.median,
            "solve_ms_p95": self.solve_time_ms.p95,
            "solve_ms_max": self.solve_time_ms.max,
            "optimizer_ms_median": self.optimizer_time_ms.median,
            **{k: getattr(self, k) for k in ROW_COUNTS},
        }


def vehicle_metrics(
    episode: Episode, in_lane: np.ndarray, outputs: list[list[PlannerOutput]]
) -> tuple[VehicleMetrics, ...]:
    """Per-vehicle entries.

    :param in_lane: ``(T+1, V)`` from :func:`in_target_lane`
    :param outputs: planner outputs ``[step][vehicle]``
    """
    sc = episode.scenario
    out = []
    for k, spec in enumerate(sc.vehicles):
        reach = first_true(in_lane[:, k])
        out.append(
            VehicleMetrics(
                id=spec.id,
                role=spec.role,
                fleet=spec.fleet,
                target_lane=sc.target_lane(spec),
                reached_time=None if reach is None else reach * sc.dt,
                backup_activations=int(sum(row[k].backup for row in outputs)),
                solver_failures=int(sum(row[k].status.solver_failed for row in outputs)),
                solve_time_ms=time_stats([row[k].compute_time_s * 1e3 for row in outputs]),
            )
        )
    return tuple(out)


def episode_metrics(episode: Episode) -> EpisodeMetrics:
    """The metrics of ``result.json`` (see the module docstring)."""
    sc = episode.scenario
    dt = sc.dt
    states = episode.states()
    lengths = np.array([v.geometry.length for v in sc.vehicles])
    widths = np.array([v.geometry.width for v in sc.vehicles])
    polys = footprint_polygons(states, lengths, widths)
    dists = pair_distances(polys)
    to_traffic = traffic_distances(episode, polys)
    footprint_collision = bool(
        (dists.size and np.any(dists <= 0.0)) or (to_traffic.size and np.any(to_traffic <= 0.0))
    )
    collision = footprint_collision or bool(list(episode.plant_events.get("crashed", [])))
    crossings = line_crossings(episode)
    departures = road_departures(episode)
    in_lane = in_target_lane(episode)
    nav_step = first_true(in_lane.all(axis=1))
    success = nav_step is not None and not collision and crossings == 0 and departures == 0

    tested = [i for i, v in enumerate(sc.vehicles) if v.id in sc.tested_ids()]
    rel_heading = np.stack(
        [wrap_angle(states[:, k, 2] - sc.road.heading(v.lane)) for k, v in enumerate(sc.vehicles)],
        axis=1,
    )
    outputs = [[v.output for v in r.vehicles] for r in episode.records]
    flat = [o for row in outputs for o in row]
    return EpisodeMetrics(
        scenario=sc.name,
        method=episode.method,
        seed=episode.seed,
        success=bool(success),
        collision=collision,
        line_crossings=int(crossings),
        road_departures=departures,
        navigation_time=None if nav_step is None else nav_step * dt,
        avg_velocity=float(states[:, tested, 3].mean()),
        avg_heading=float(rel_heading[:, tested].mean()),
        **asdict(smoothness(episode, tested)),
        min_gap=float(dists.min()) if dists.size else None,
        min_gap_traffic=float(to_traffic.min()) if to_traffic.size else None,
        footprint_collision=footprint_collision,
        sim=episode.plant,
        traffic_vehicles=len(episode.traffic_ids),
        plant_events=dict(episode.plant_events),
        solve_time_ms=time_stats(np.array([o.compute_time_s * 1e3 for o in flat])),
        optimizer_time_ms=time_stats(np.array([o.solve_time_s * 1e3 for o in flat])),
        solver_fallbacks=int(sum(o.status.fallback for o in flat)),
        solver_failures=int(sum(o.status.solver_failed for o in flat)),
        backup_activations=int(sum(o.backup for o in flat)),
        steps=len(episode.records),
        dt=dt,
        vehicles=vehicle_metrics(episode, in_lane, outputs),
    )
