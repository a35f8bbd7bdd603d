"""The parts of an episode's metrics (:mod:`muacp.experiments.measures.metrics`), each from
the simulator's ground truth or the planners' outputs: smoothness, planning-time statistics,
the per-vehicle entries, the fault and human-traffic blocks, and the fleets at the last step
(lane and formation faults, deadlock, headway, navigation averages)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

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
    min_time_to_collision,
    traffic_distances,
)
from muacp.models.frames import wrap_angle
from muacp.planning.interface import PlannerOutput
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
    geometry = [episode.traffic_geometry[i] for i in episode.traffic_ids]
    traffic = (
        episode.traffic_ids,
        episode.traffic_states(),
        np.array([[g.length, g.width] for g in geometry]).reshape(-1, 2),
    )
    deadlock = deadlock_of(sc, episode.states(), broadcast, traffic)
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
