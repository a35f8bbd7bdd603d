"""Planners for every vehicle of a scenario, by method name."""

from __future__ import annotations

from muacp.config import Scenario, formation_slots
from muacp.planning.interface import Planner
from muacp.planning.profiles import PROFILES
from muacp.planning.rcmpc import RCMPCPlanner
from muacp.planning.setup import PlannerSetup, VehicleTask

METHODS = PROFILES
"""Planning methods by the name ``--method`` takes: ``muacp``, ``tcm``, ``sem`` (Table I)
and ``cov`` (tracker and covariance margins, extra ``muacp[tracking]``)."""


def check_method(method: str) -> None:
    """``method`` is known and what it needs is installed (``cov``: filterpy).

    :raises ValueError: naming the method
    """
    if method not in METHODS:
        raise ValueError(f"method: unknown {method!r} (choose from {', '.join(METHODS)})")
    if METHODS[method].tracking:
        try:
            import filterpy  # noqa: F401
        except ImportError:
            raise ValueError(
                f"method: {method} needs filterpy; install it with: pip install 'muacp[tracking]'"
            ) from None


def vehicle_tasks(scenario: Scenario) -> dict[str, VehicleTask]:
    """The task of every vehicle: role, leader, slot, target lane and cruise speed."""
    slots = formation_slots(scenario)
    road = scenario.road
    cooperative = frozenset(v.id for v in scenario.vehicles)
    tasks = {}
    for spec in scenario.vehicles:
        leader = scenario.leader_of(spec)
        fleet = sorted(
            (v.id for v in scenario.vehicles if v.fleet == spec.fleet and v.role == "FV"),
            key=slots.__getitem__,
        )
        tasks[spec.id] = VehicleTask(
            id=spec.id,
            role=spec.role,
            leader=leader.id,
            slot=slots.get(spec.id, 0),
            target_y=road.lane_centre(scenario.target_lane(spec)),
            direction=road.direction(spec.lane),
            cruise_speed=leader.speed if leader.speed is not None else leader.v,
            geometry=spec.geometry,
            cooperative=cooperative,
            lane_width=road.width_of(scenario.target_lane(spec)),
            fleet=tuple(fleet),
        )
    return tasks


def make_planners(scenario: Scenario, method: str = "muacp") -> dict[str, Planner]:
    """One planner per vehicle; each MPC is built here, once, before the episode.

    :raises ValueError: unknown ``method``
    """
    check_method(method)
    profile = METHODS[method]
    others = len(scenario.vehicles) - 1 + len(scenario.humans) + scenario.traffic.vehicles
    if scenario.traffic.density > 0:  # how many is drawn per run: as many slots as allowed
        others = scenario.planner.max_neighbours
    slots = min(scenario.planner.max_neighbours, max(others, 1))
    rain = any(v > 0 for _, v in scenario.weather.rain.points)
    return {
        vid: RCMPCPlanner(
            PlannerSetup(
                task=task,
                road=scenario.road,
                limits=scenario.limits,
                weights=scenario.weights,
                planner=scenario.planner,
                solver=scenario.solver,
                dt=scenario.dt,
                slots=slots,
                profile=profile,
                regularizer=rain,
                formation=scenario.formation,
                tracking=scenario.tracking,
                rain_ref=scenario.weather.rain_ref,
                anonymous=scenario.perception.failures.anonymous,
            )
        )
        for vid, task in vehicle_tasks(scenario).items()
    }
