"""Where an outside simulator's traffic starts (``traffic:`` of a scenario), for every adapter.

highway-env's ``create_random`` places each new car ahead of every vehicle so far, in a
random lane; on its own that put ``highway_traffic_3``'s first car 13.6 m ahead of the LV at
2.8 m/s less, and three cars in one lane 16 m apart, so the traffic braked to half its
speed in its first two seconds and the LV's speed cap behind it demanded full braking from
the first step (the fast path's fallbacks, docs/results/simulators.md). :func:`traffic_starts`
keeps that rule and adds one: no vehicle starts inside the IDM desired gap of the vehicle
behind it in its lane, using highway-env's IDM constants (the larger gap of highway-env's
and muacp's IDM at every speed).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from muacp.config import Scenario

IDM_DISTANCE_WANTED = 10.0
"""highway-env's ``IDMVehicle.DISTANCE_WANTED``: standstill centre distance, 5 m + its
5 m body [m]."""
IDM_TIME_WANTED = 1.5
"""highway-env's ``IDMVehicle.TIME_WANTED`` [s]."""
IDM_COMFORT_ACC_MAX = 3.0
"""highway-env's ``IDMVehicle.COMFORT_ACC_MAX`` [m/s^2]."""
IDM_COMFORT_ACC_MIN = -5.0
"""highway-env's ``IDMVehicle.COMFORT_ACC_MIN`` [m/s^2]."""
TRAFFIC_LENGTH = 5.0
"""Body length of a traffic car, highway-env's ``Vehicle.LENGTH`` [m]."""


@dataclass(frozen=True)
class TrafficStart:
    """Where one traffic vehicle starts.

    :param lane: muacp lane index
    :param x: longitudinal position of its centre [m]
    :param v: speed, also its IDM's desired speed [m/s]
    """

    lane: int
    x: float
    v: float


def idm_desired_gap(v: float, v_lead: float) -> float:
    """Bumper gap [m] highway-env's IDM wants behind a leader at ``v_lead`` when driving
    at ``v`` [m/s]: ``s* = d0 + v T + v (v - v_lead) / (2 sqrt(a b))`` with its own
    constants (``d0`` less the 5 m body its centre distance includes), at least 0."""
    d0 = IDM_DISTANCE_WANTED - TRAFFIC_LENGTH
    ab = -IDM_COMFORT_ACC_MAX * IDM_COMFORT_ACC_MIN
    return max(d0 + v * IDM_TIME_WANTED + v * (v - v_lead) / (2 * math.sqrt(ab)), 0.0)


def traffic_starts(
    scenario: Scenario,
    start: Mapping[str, np.ndarray],
    rng: np.random.Generator,
    vehicles: int | None = None,
) -> list[TrafficStart]:
    """The starts of the scenario's traffic: highway-env's ``create_random`` rule (a
    random lane of ``traffic.lanes``, a speed drawn from ``traffic.speed``, placed ahead
    of every vehicle so far by ``spacing (12 + v) exp(-5/40 n) U(0.9, 1.1)`` with ``n``
    the lanes of its direction), pushed further ahead where needed so that the vehicle
    behind it in its lane, fleet or traffic, starts at least its IDM desired gap
    (:func:`idm_desired_gap`) behind it.

    :param start: the fleet's start states ``[x, y, phi, v]`` by id
    :param vehicles: how many (default ``traffic.vehicles``)
    """
    road, traffic = scenario.road, scenario.traffic
    lanes = traffic.lanes if traffic.lanes is not None else tuple(range(road.lanes))
    placed = _fleet_places(scenario, start)
    out: list[TrafficStart] = []
    for _ in range(traffic.vehicles if vehicles is None else vehicles):
        lane = int(rng.choice(lanes))
        v = float(rng.uniform(*traffic.speed))
        d = road.direction(lane)
        n = sum(road.direction(i) == d for i in range(road.lanes))
        offset = traffic.spacing * (12.0 + v) * math.exp(-5.0 / 40.0 * n)
        s = max(d * x for _, x, _, _ in placed) + offset * float(rng.uniform(0.9, 1.1))
        behind = [(d * x, vb, length) for ln, x, vb, length in placed if ln == lane]
        if behind:
            s_b, v_b, length_b = max(behind)
            s = max(s, s_b + 0.5 * (length_b + TRAFFIC_LENGTH) + idm_desired_gap(v_b, v))
        placed.append((lane, d * s, v, TRAFFIC_LENGTH))
        out.append(TrafficStart(lane, d * s, v))
    return out


def _fleet_places(
    scenario: Scenario, start: Mapping[str, np.ndarray]
) -> list[tuple[int, float, float, float]]:
    """``(lane, x, v, length)`` of every fleet vehicle at its start."""
    road = scenario.road
    return [
        (
            road.lane_of(float(start[s.id][1])),
            float(start[s.id][0]),
            float(start[s.id][3]),
            s.geometry.length,
        )
        for s in scenario.vehicles
    ]


def traffic_behind(
    scenario: Scenario, start: Mapping[str, np.ndarray], rng: np.random.Generator, vehicles: int
) -> list[TrafficStart]:
    """``vehicles`` traffic starts behind the fleet: :func:`traffic_starts`'s rule mirrored
    (each car behind every vehicle so far in its direction, by the same spacing, and pulled
    further back where needed so that it starts at least its own IDM desired gap behind the
    vehicle ahead of it in its lane)."""
    road, traffic = scenario.road, scenario.traffic
    lanes = traffic.lanes if traffic.lanes is not None else tuple(range(road.lanes))
    placed = _fleet_places(scenario, start)
    out: list[TrafficStart] = []
    for _ in range(vehicles):
        lane = int(rng.choice(lanes))
        v = float(rng.uniform(*traffic.speed))
        d = road.direction(lane)
        n = sum(road.direction(i) == d for i in range(road.lanes))
        offset = traffic.spacing * (12.0 + v) * math.exp(-5.0 / 40.0 * n)
        s = min(d * x for _, x, _, _ in placed) - offset * float(rng.uniform(0.9, 1.1))
        ahead = [(d * x, va, length) for ln, x, va, length in placed if ln == lane]
        if ahead:
            s_a, v_a, length_a = min(ahead)
            s = min(s, s_a - 0.5 * (length_a + TRAFFIC_LENGTH) - idm_desired_gap(v, v_a))
        placed.append((lane, d * s, v, TRAFFIC_LENGTH))
        out.append(TrafficStart(lane, d * s, v))
    return out
