"""Episode metrics (SPEC section 7), all on the simulator's ground truth.

* collision: two exact footprints intersect at some step (Shapely), fleet against fleet or
  against the plant's uncontrolled traffic, or the plant itself reports a crash (highway-env's
  ``crashed`` flag);
* min_gap: smallest distance between two footprints of the fleet over the episode [m];
  min_gap_traffic: smallest distance between a fleet vehicle and a traffic vehicle [m];
* line crossings: steps at which a corner of a vehicle lies beyond the solid centre line,
  on the other direction's side;
* road departures: vehicle-steps at which a corner of a vehicle lies more than
  ``ROAD_TOLERANCE`` beyond the road's outer edges (``y = 0`` and
  ``y = lanes * lane_width``: off the paved road; the planner's road rows keep the corners
  on it, conservatively);
* in target lane: centre within 0.5 m of the target lane centre and heading within 0.05 rad
  of the lane direction; formation time: the first time all vehicles are in their target
  lanes [s]; per vehicle, ``reached_time``: its first time in its target lane [s];
  formation bound: a lower bound on the formation time from the start states and the
  limits (:mod:`~muacp.experiments.measures.formation_bound`) [s];
* navigation time, averaged velocity / heading (the paper's, SPEC 7): over the *tested*
  vehicles (``Scenario.tested_ids``, by default the FVs) that reach their target lanes, the
  mean of each one's first time in its lane, and the means of its speed and of its heading
  relative to its lane direction over its navigation window ``[0, t_nav]`` (negative heading
  = towards lower-numbered lanes for +x traffic); ``navigation_covered``: how many tested
  vehicles they cover (0: all three are None);
* final time headway: at the last step, in every fleet's slot order (the LV, then the FVs in
  the order of the LV's last ``PlannerOutput.formation``, or the nominal
  ``formation_slots`` order when that does not list exactly the fleet's FVs), each moving
  follower's bumper gap to the vehicle before it over its speed; ``final_min_headway`` is
  the smallest [s] (None: no moving follower);
* deadlock: the formation made no progress in its last ``formation.deadlock_time`` while
  an FV waited outside its target lane (a failure reason, with ``not_merged`` or
  ``timeout``): since when, and who waits for whom
  (:func:`~muacp.experiments.measures.formation_check.deadlock_of`); in a row, ``fv5<fv4,fv6``
  per waiting FV, ``;``-separated;
* success: no failure reason, i.e. no collision, no road departure, no line crossing, every
  vehicle in its target lane at the last step, and every fleet a formation at the last step
  (FVs behind their LV in slot order, bumper gaps >= ``formation.standstill_gap``, time
  headways >= ``formation.min_headway``); ``failure_reasons`` lists every reason that
  applies, in the order of
  :data:`~muacp.experiments.measures.formation_check.FAILURE_REASONS` (the road and line conditions
  are our additions to the paper: a vehicle that breaks the traffic rule or leaves the road
  has not done the task either);
* smoothness: RMS heading rate, commanded jerk and steering rate, measured jerk (tested);
* solve time per planning call (median / p95 / p99 / max) [ms], overall and per vehicle: the whole
  call (``solve_time_ms``) and the optimizer alone (``optimizer_time_ms``, the fast path and
  any IPOPT fallback); solver failures, fallbacks, backups;
* humans (only when the run has human-driven vehicles, :mod:`muacp.simulation.humans`):
  the collisions split by who struck whom, each pair counted once at its first contact:
  ``fleet_fleet`` (two fleet vehicles), ``fleet_into_human`` and ``human_into_fleet`` (the
  striker is the vehicle moving faster towards the other's centre at first contact,
  :func:`~muacp.experiments.measures.ground_truth.closing_speeds`), ``human_human`` (reported by the
  plant; not a failure of the fleet, and not in ``collision``); the smallest gap and
  longitudinal time to collision between a fleet vehicle and a human
  (:func:`~muacp.experiments.measures.ground_truth.min_time_to_collision`) [m, s]; in a row, each as
  a ``human_*`` column;
* faults (only for a scenario with a ``faults:`` block, or when a receiver refused a message):
  per kind its counters and the vehicle-steps it acted on, and per vehicle the V2V messages
  its plausibility check rejected (:func:`fault_summary`); in a row, ``fault_steps`` (every
  kind's vehicle-steps together) and ``rejected_messages``.

:func:`episode_metrics` returns them as a frozen :class:`EpisodeMetrics`: ``to_json()`` is
``result.json``, ``row()`` the flat row of an experiment's ``runs.csv``. The geometric
checks and their tolerances live in :mod:`muacp.experiments.measures.ground_truth`, the formation
checks in :mod:`muacp.experiments.measures.formation_check`.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from muacp.experiments.measures.formation_bound import formation_bound
from muacp.experiments.measures.formation_check import (
    FAILURE_REASONS,
    Deadlock,
    NavigationAverages,
    deadlock_of,
    final_min_headway,
    fleet_ends,
    formation_faults,
    lane_faults,
    navigation_averages,
)
from muacp.experiments.measures.ground_truth import (
    closing_speeds,
    first_contacts,
    first_true,
    footprint_polygons,
    in_target_lane,
    line_crossings,
    min_time_to_collision,
    pair_distances,
    road_departures,
    traffic_distances,
)
from muacp.models.frames import wrap_angle
from muacp.planning.interface import PlannerOutput
from muacp.records import json_text
from muacp.simulation.simulator import Episode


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
    :param p99: 99th percentile [ms]
    :param max: maximum [ms]
    """

    median: float
    p95: float
    p99: float
    max: float


def time_stats(times_ms: np.ndarray | list[float]) -> TimeStats:
    """Median, 95th and 99th percentiles and maximum of planning times [ms]."""
    t = np.asarray(times_ms, dtype=float)
    p95, p99 = np.percentile(t, [95, 99])
    return TimeStats(float(np.median(t)), float(p95), float(p99), float(t.max()))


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
    "failure_reasons",
    "deadlock",
    "collision",
    "line_crossings",
    "road_departures",
    "navigation_time",
    "navigation_covered",
    "formation_time",
    "formation_bound",
    "avg_velocity",
    "avg_heading",
    "min_gap",
    "final_min_headway",
    "rms_heading_rate",
    "rms_jerk",
    "rms_steer_rate",
)
"""Fields copied into a row, before the solve times (``failure_reasons`` joined by ``+``,
empty on success; ``deadlock`` as :meth:`Deadlock.text`, empty without one)."""
ROW_COUNTS = ("solver_fallbacks", "solver_failures", "backup_activations", "steps")
"""Fields copied into a row after the solve times."""


@dataclass(frozen=True)
class EpisodeMetrics:
    """The metrics of one episode, in the order ``result.json`` writes them (see the module
    docstring for each).

    :param scenario: scenario name
    :param method: planning method
    :param seed: the run's seed
    :param success: no failure reason
    :param failure_reasons: why the run failed, in the order of ``FAILURE_REASONS`` (empty
        on success)
    :param deadlock: the formation's deadlock at the end, who waits for whom
        (:func:`~muacp.experiments.measures.formation_check.deadlock_of`; None: none)
    :param collision: footprints intersect, or the plant reported a crash
    :param line_crossings: vehicle-steps across the solid centre line
    :param road_departures: vehicle-steps off the road
    :param navigation_time: mean first time of the tested vehicles in their target lanes
        [s] (None: none got there)
    :param navigation_covered: tested vehicles the navigation figures cover
    :param formation_time: first time all vehicles are in their target lanes [s] (None:
        never)
    :param formation_bound: a lower bound on the formation time from the start states and
        the limits (:func:`~muacp.experiments.measures.formation_bound.formation_bound`) [s] (None:
        every vehicle starts in its target lane)
    :param avg_velocity: mean speed of the tested vehicles over their navigation windows
        [m/s] (None: none got there)
    :param avg_heading: mean heading of the tested vehicles relative to their lanes over
        their navigation windows [rad] (None: none got there)
    :param rms_heading_rate: [rad/s], see :class:`Smoothness`
    :param rms_jerk: [m/s^3]
    :param rms_steer_rate: [rad/s]
    :param rms_measured_jerk: [m/s^3]
    :param min_gap: smallest gap between two fleet footprints [m] (None: one vehicle)
    :param min_gap_traffic: smallest gap from the fleet to traffic [m] (None: no traffic)
    :param final_min_headway: smallest follower time headway at the last step [s] (None:
        no moving follower)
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
    :param humans: the collisions split by kind and the closest approach to human-driven
        vehicles (module docstring); None, and left out of ``result.json`` and the row,
        without humans
    :param faults: what injected faults did and the messages receivers rejected
        (:func:`fault_summary`); None, and left out of ``result.json`` and the row, when
        the scenario has no faults and no message was rejected
    """

    scenario: str
    method: str
    seed: int
    success: bool
    failure_reasons: tuple[str, ...]
    deadlock: Deadlock | None
    collision: bool
    line_crossings: int
    road_departures: int
    navigation_time: float | None
    navigation_covered: int
    formation_time: float | None
    formation_bound: float | None
    avg_velocity: float | None
    avg_heading: float | None
    rms_heading_rate: float
    rms_jerk: float
    rms_steer_rate: float
    rms_measured_jerk: float
    min_gap: float | None
    min_gap_traffic: float | None
    final_min_headway: float | None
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
    faults: dict[str, Any] | None = None
    humans: dict[str, Any] | None = None

    def as_dict(self) -> dict[str, Any]:
        """The nested mapping of ``result.json``, keys in field order (``faults`` only when
        there is something to say)."""
        out = asdict(self)
        for key in ("faults", "humans"):
            if out[key] is None:
                del out[key]
        return out

    def to_json(self) -> str:
        """The text of ``result.json`` (strict JSON: a NaN or infinity is written as null)."""
        return json_text(self.as_dict())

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
            "failure_reasons": "+".join(self.failure_reasons),
            "deadlock": "" if self.deadlock is None else self.deadlock.text(),
            "solve_ms_median": self.solve_time_ms.median,
            "solve_ms_p95": self.solve_time_ms.p95,
            "solve_ms_p99": self.solve_time_ms.p99,
            "solve_ms_max": self.solve_time_ms.max,
            "optimizer_ms_median": self.optimizer_time_ms.median,
            **{k: getattr(self, k) for k in ROW_COUNTS},
            **fault_columns(self.faults),
            **{f"human_{k}": v for k, v in (self.humans or {}).items()},
        }


def fault_columns(faults: dict[str, Any] | None) -> dict[str, int]:
    """The row's fault columns: none without faults."""
    if faults is None:
        return {}
    return {
        "fault_steps": sum(faults["vehicle_steps"].values()),
        "rejected_messages": sum(faults["rejected_messages"].values()),
    }


def fault_summary(episode: Episode, outputs: list[list[PlannerOutput]]) -> dict[str, Any] | None:
    """``{"kinds": {kind: counters}, "vehicle_steps": {kind: n}, "rejected_messages":
    {vehicle: n}}``, or None when the scenario has no faults and no message was rejected.

    :param outputs: planner outputs ``[step][vehicle]``
    """
    ids = episode.ids
    rejected = {vid: int(sum(len(row[k].rejected) for row in outputs)) for k, vid in enumerate(ids)}
    record = episode.faults
    if record is None and not any(rejected.values()):
        return None
    return {
        "kinds": {} if record is None else {k: dict(c) for k, c in record.counts.items()},
        "vehicle_steps": {} if record is None else record.vehicle_steps(),
        "rejected_messages": rejected,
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


@dataclass(frozen=True)
class FormationEnd:
    """The fleets at the last step (:func:`formation_end`).

    :param faults: lane and formation faults (``not_merged`` / ``timeout``, ``deadlock``,
        ``order``, ``headway``), in the order of ``FAILURE_REASONS``
    :param min_headway: smallest follower time headway [s] (None: no moving follower)
    :param deadlock: the formation's deadlock at the end (None: none)
    """

    faults: tuple[str, ...]
    min_headway: float | None
    deadlock: Deadlock | None = None


def last_formations(episode: Episode) -> dict[str, tuple[str, ...]]:
    """Every vehicle's last ``PlannerOutput.formation`` (the FV ids in slot order), by id."""
    if not episode.records:
        return {}
    return {v.id: tuple(v.output.formation) for v in episode.records[-1].vehicles}


def formation_end(episode: Episode, in_lane: np.ndarray, lengths: np.ndarray) -> FormationEnd:
    """Lane faults (``in_lane (T+1, V)`` from :func:`in_target_lane`) and every fleet's
    formation faults at the last step, in the slot order its LV last broadcast.

    :param lengths: body lengths ``(V,)`` in scenario order [m]
    """
    sc = episode.scenario
    final = episode.states()[-1]
    broadcast = last_formations(episode)
    fleets = fleet_ends(sc, broadcast)
    form = sc.formation
    found = lane_faults(in_lane) + formation_faults(
        final, lengths, fleets, form.standstill_gap, form.min_headway
    )
    deadlock = deadlock_of(sc, episode.states(), broadcast)
    if deadlock is not None:
        found += ("deadlock",)
    return FormationEnd(
        tuple(r for r in FAILURE_REASONS if r in found),
        final_min_headway(final, lengths, fleets),
        deadlock,
    )


def tested_navigation(episode: Episode, in_lane: np.ndarray) -> NavigationAverages:
    """The paper's navigation time, averaged velocity and heading over the tested vehicles'
    navigation windows (:func:`~muacp.experiments.measures.formation_check.navigation_averages`).

    :param in_lane: ``(T+1, V)`` from :func:`in_target_lane`
    """
    sc = episode.scenario
    states = episode.states()
    tested = [k for k, v in enumerate(sc.vehicles) if v.id in sc.tested_ids()]
    heading = np.stack(
        [wrap_angle(states[:, k, 2] - sc.road.heading(sc.vehicles[k].lane)) for k in tested],
        axis=1,
    ).reshape(states.shape[0], len(tested))
    return navigation_averages(states[:, tested, 3], heading, in_lane[:, tested], sc.dt)


def episode_metrics(episode: Episode) -> EpisodeMetrics:
    """The metrics of ``result.json`` (see the module docstring)."""
    sc = episode.scenario
    dt = sc.dt
    states = episode.states()
    lengths = np.array([v.geometry.length for v in sc.vehicles])
    widths = np.array([v.geometry.width for v in sc.vehicles])
    polys = footprint_polygons(states, lengths, widths, sc.road)
    dists = pair_distances(polys)
    to_traffic = traffic_distances(episode, polys)
    footprint_collision = bool(
        (dists.size and np.any(dists <= 0.0)) or (to_traffic.size and np.any(to_traffic <= 0.0))
    )
    collision = footprint_collision or bool(list(episode.plant_events.get("crashed", [])))
    crossings = line_crossings(episode)
    departures = road_departures(episode)
    in_lane = in_target_lane(episode)
    formation_step = first_true(in_lane.all(axis=1))
    end = formation_end(episode, in_lane, lengths)
    flags = {"collision": collision, "departure": departures > 0, "line": crossings > 0}
    found = {r for r, hit in flags.items() if hit} | set(end.faults)
    reasons = tuple(r for r in FAILURE_REASONS if r in found)
    nav = tested_navigation(episode, in_lane)

    tested = [i for i, v in enumerate(sc.vehicles) if v.id in sc.tested_ids()]
    outputs = [[v.output for v in r.vehicles] for r in episode.records]
    flat = [o for row in outputs for o in row]
    return EpisodeMetrics(
        scenario=sc.name,
        method=episode.method,
        seed=episode.seed,
        success=not reasons,
        failure_reasons=reasons,
        deadlock=end.deadlock,
        collision=collision,
        line_crossings=int(crossings),
        road_departures=departures,
        navigation_time=nav.navigation_time,
        navigation_covered=nav.covered,
        formation_time=None if formation_step is None else formation_step * dt,
        formation_bound=formation_bound(sc, states[0], last_formations(episode)),
        avg_velocity=nav.avg_velocity,
        avg_heading=nav.avg_heading,
        **asdict(smoothness(episode, tested)),
        min_gap=float(dists.min()) if dists.size else None,
        min_gap_traffic=float(to_traffic.min()) if to_traffic.size else None,
        final_min_headway=end.min_headway,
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
        faults=fault_summary(episode, outputs),
        humans=human_summary(episode, states, dists),
    )


def human_summary(
    episode: Episode, states: np.ndarray, fleet_distances: np.ndarray
) -> dict[str, Any] | None:
    """The ``humans`` block of the metrics (module docstring); None when the plant has no
    human-driven vehicles (its events carry ``human_collisions`` when it has).

    :param states: the fleet's ground truth ``(T+1, V, 4)``
    :param fleet_distances: fleet pair distances ``(T+1, P)``
    """
    if "human_collisions" not in episode.plant_events:
        return None
    sc = episode.scenario
    sizes = np.array([[v.geometry.length, v.geometry.width] for v in sc.vehicles])
    ids = episode.traffic_ids
    traffic = episode.traffic_states()
    traffic_sizes = np.array(
        [[episode.traffic_geometry[i].length, episode.traffic_geometry[i].width] for i in ids]
    ).reshape(len(ids), 2)
    polys = footprint_polygons(states, sizes[:, 0], sizes[:, 1], sc.road)
    to_traffic = traffic_distances(episode, polys)
    into_human = into_fleet = 0
    for pair, step in first_contacts(to_traffic):
        k, m = divmod(pair, len(ids))
        fleet_speed, human_speed = closing_speeds(states[step, k], traffic[step, m])
        if fleet_speed >= human_speed:
            into_human += 1
        else:
            into_fleet += 1
    return {
        "vehicles": len(ids),
        "fleet_fleet": len(first_contacts(fleet_distances)),
        "fleet_into_human": into_human,
        "human_into_fleet": into_fleet,
        "human_human": len(episode.plant_events["human_collisions"]),
        "min_gap": float(to_traffic.min()) if to_traffic.size else None,
        "min_ttc": min_time_to_collision(states, sizes, traffic, traffic_sizes),
    }
