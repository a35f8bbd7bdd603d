"""Episode metrics (SPEC section 7), all on the simulator's ground truth.

* collision: two exact footprints intersect at some step (Shapely), fleet against fleet or
  against the plant's uncontrolled traffic, or the plant itself reports a crash (highway-env's
  ``crashed`` flag);
* min_gap: smallest distance between two footprints of the fleet over the episode [m];
  min_gap_traffic: smallest distance between a fleet vehicle and a traffic vehicle [m];
* line crossings: steps at which a corner of a vehicle lies beyond the solid centre line,
  on the other direction's side;
* road departures: vehicle-steps at which a corner of a vehicle lies more than
  ``ROAD_TOLERANCE`` beyond the road's outer edges (``y = 0`` and ``y = road.width``, the
  sum of the lane widths: off the paved road; the planner's road rows keep the corners on
  it, conservatively);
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

from muacp.experiments.measures.episode_parts import FormationEnd as FormationEnd
from muacp.experiments.measures.episode_parts import Smoothness as Smoothness
from muacp.experiments.measures.episode_parts import (
    TimeStats,
    VehicleMetrics,
    fault_columns,
    fault_summary,
    formation_end,
    human_summary,
    last_formations,
    smoothness,
    tested_navigation,
    time_stats,
    vehicle_metrics,
)
from muacp.experiments.measures.formation_bound import formation_bound
from muacp.experiments.measures.formation_check import (
    FAILURE_REASONS,
    Deadlock,
)
from muacp.experiments.measures.ground_truth import (
    first_true,
    footprint_polygons,
    in_target_lane,
    line_crossings,
    pair_distances,
    road_departures,
    traffic_distances,
)
from muacp.records import json_text
from muacp.simulation.simulator import Episode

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
