"""Where the human-driven vehicles of the embedded 2D simulator start
(:mod:`muacp.simulation.humans` drives them): :func:`place_humans` draws their places from
the run's start stream, after the fleet's start jitter, each clear of the fleet and of the
humans already placed (:func:`separated`)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from muacp.config import TRUCK, Scenario
from muacp.models.driver import (
    DriverParams,
    DriverSettings,
)
from muacp.models.footprint import polygon
from muacp.models.vehicle import VehicleGeometry

START_CLEARANCE = 1.0
"""Least gap between two start footprints [m] (the fleet's start rule)."""


PLACEMENT_TRIES = 50
"""Draws of a position for one traffic car before it is left out."""


@dataclass(frozen=True)
class HumanStart:
    """A human-driven vehicle at the start of a run.

    :param id: its id (never a fleet vehicle's)
    :param state: ``[x, y, phi, v]``
    :param geometry: its body
    :param params: its driver
    :param lane: the lane it starts in
    """

    id: str
    state: np.ndarray
    geometry: VehicleGeometry
    params: DriverParams
    lane: int


@dataclass(frozen=True)
class _Body:
    """A vehicle as a driver sees it."""

    id: str
    state: np.ndarray
    length: float
    width: float


SEPARATION_TOLERANCE = 1.0e-6
"""Least gap along a box's axis [m] that :func:`separated` takes as proof of no contact (far
above the rounding of the projections)."""


def separated(z1: np.ndarray, size1: np.ndarray, z2: np.ndarray, size2: np.ndarray) -> np.ndarray:
    """Per pair ``(K,)``: whether an axis of one of the two boxes (states ``(K, >=3)``,
    ``[length, width]`` ``(K, 2)``) separates them by more than
    :data:`SEPARATION_TOLERANCE` (the separating axis theorem; False proves nothing)."""
    axes = []
    for phi in (z1[:, 2], z2[:, 2]):
        c, s = np.cos(phi), np.sin(phi)
        axes += [np.stack([c, s], -1), np.stack([-s, c], -1)]
    d = z2[:, :2] - z1[:, :2]
    out = np.zeros(len(d), bool)
    for axis in axes:
        reach = np.zeros(len(d))
        for z, size in ((z1, size1), (z2, size2)):
            c, s = np.cos(z[:, 2]), np.sin(z[:, 2])
            along = np.abs(c * axis[:, 0] + s * axis[:, 1])
            across = np.abs(-s * axis[:, 0] + c * axis[:, 1])
            reach += 0.5 * (size[:, 0] * along + size[:, 1] * across)
        out |= np.abs(np.sum(d * axis, axis=1)) - reach > SEPARATION_TOLERANCE
    return out


def _fits(
    road,
    candidate: _Body,
    lane: int,
    placed: list[tuple[_Body, int]],
    min_gap: float,
    headway: float,
) -> bool:
    """A car at ``candidate`` keeps the start rules against every placed body, starts
    before the end of its lane (if it ends) by ``min_gap`` at least, and wholly past the
    lane's start (if it begins)."""
    direction = road.direction(lane)
    end = road.end_of(lane, float(candidate.state[0]))
    if not road.is_open(lane, float(candidate.state[0])):
        return False
    if (
        end is not None
        and direction * (end - candidate.state[0]) < 0.5 * candidate.length + min_gap
    ):
        return False
    start = road.start_of(lane, float(candidate.state[0]))
    if start is not None and direction * (candidate.state[0] - start) < 0.5 * candidate.length:
        return False  # not before the lane begins
    poly = None
    for other, other_lane in placed:
        dx = abs(candidate.state[0] - other.state[0])
        dy = abs(candidate.state[1] - other.state[1])
        if other_lane == lane:
            s_c, s_o = direction * candidate.state[0], direction * other.state[0]
            gap = abs(s_c - s_o) - 0.5 * (candidate.length + other.length)
            behind_speed = other.state[3] if s_o < s_c else candidate.state[3]
            if gap < min_gap + headway * behind_speed:
                return False
        if (
            dx > 0.5 * (candidate.length + other.length) + 2.0
            or dy > 0.5 * (candidate.width + other.width) + 2.0
        ):
            continue
        poly = poly or polygon(*candidate.state[:3], candidate.length, candidate.width)
        other_poly = polygon(*other.state[:3], other.length, other.width)
        if poly.distance(other_poly) < START_CLEARANCE:
            return False
    return True


def place_humans(
    scenario: Scenario, fleet: Mapping[str, np.ndarray], rng: np.random.Generator
) -> tuple[list[HumanStart], int]:
    """The human-driven vehicles of a run: the scenario's HVs (with its start jitter) and
    the ``traffic:`` block's cars, placed by the block's rules (:class:`TrafficSettings`);
    returns them and how many traffic cars found no place.

    :param fleet: the fleet's start states (after their jitter)
    """
    road, traffic, jitter = scenario.road, scenario.traffic, scenario.start_jitter
    geometry = {v.id: v.geometry for v in scenario.vehicles}
    placed: list[tuple[_Body, int]] = [
        (
            _Body(i, np.asarray(z, float), geometry[i].length, geometry[i].width),
            road.lane_of(float(z[1])),
        )
        for i, z in fleet.items()
    ]
    out: list[HumanStart] = []
    for spec in scenario.humans:
        y = road.lane_centre(spec.lane) + road.direction(spec.lane) * spec.y_offset
        base = np.array([spec.x, y, road.heading(spec.lane) + spec.heading, spec.v])
        body = _Body(spec.id, base, spec.geometry.length, spec.geometry.width)
        if jitter.active:
            for _ in range(100):
                z = base.copy()
                z[0] += math.cos(z[2]) * rng.uniform(-jitter.x, jitter.x)
                z[3] = max(z[3] + rng.uniform(-jitter.v, jitter.v), 0.0)
                trial = _Body(spec.id, z, body.length, body.width)
                if _fits(road, trial, -1, placed, 0.0, 0.0):
                    body = trial
                    break
        driver = spec.driver or DriverSettings()
        desired = spec.speed if spec.speed is not None else spec.v
        out.append(
            HumanStart(spec.id, body.state, spec.geometry, driver.params(desired), spec.lane)
        )
        placed.append((body, spec.lane))
    if not traffic.active:
        return out, 0
    lanes = traffic.lanes if traffic.lanes is not None else tuple(range(road.lanes))
    taken = {*geometry, *(h.id for h in out)}
    counter = 0
    per_lane = _lane_counts(scenario, fleet, lanes, rng)
    unplaced = 0
    for lane in per_lane:
        direction = road.direction(lane)
        s_fleet = [direction * z[0] for z in _same_direction(road, fleet, direction)]
        lo, hi = min(s_fleet) - traffic.extent[0], max(s_fleet) + traffic.extent[1]
        speeds = [z[3] for z in _same_direction(road, fleet, direction)]
        if traffic.speed_offset is not None:
            v = float(np.mean(speeds)) + rng.uniform(*traffic.speed_offset)
        else:
            v = float(rng.uniform(*traffic.speed))
        v = max(v, 0.0)
        truck = traffic.trucks > 0 and rng.random() < traffic.trucks
        g = TRUCK if truck else VehicleGeometry()
        params = traffic.driver.draw(v, rng)
        counter += 1
        while f"h{counter}" in taken:
            counter += 1
        vid = f"h{counter}"
        for _ in range(PLACEMENT_TRIES):
            s = rng.uniform(lo, hi)
            z = np.array([direction * s, road.lane_centre(lane), road.heading(lane), v])
            body = _Body(vid, z, g.length, g.width)
            if _fits(road, body, lane, placed, traffic.min_start_gap, traffic.start_headway):
                out.append(HumanStart(vid, z, g, params, lane))
                placed.append((body, lane))
                taken.add(vid)
                break
        else:
            unplaced += 1
    return out, unplaced


def _same_direction(road, fleet: Mapping[str, np.ndarray], direction: int) -> list[np.ndarray]:
    """The fleet's start states in lanes of ``direction`` (all of them when none is)."""
    same = [z for z in fleet.values() if road.direction(road.lane_of(float(z[1]))) == direction]
    return same or list(fleet.values())


def _lane_counts(
    scenario: Scenario,
    fleet: Mapping[str, np.ndarray],
    lanes: tuple[int, ...],
    rng: np.random.Generator,
) -> list[int]:
    """The lane of each traffic car to place, in placement order: ``density`` per km of
    every lane's stretch (rounded), or ``vehicles`` cars over uniformly drawn lanes."""
    road, traffic = scenario.road, scenario.traffic
    if traffic.vehicles > 0:
        return [int(lanes[k]) for k in rng.integers(0, len(lanes), traffic.vehicles)]
    out = []
    for lane in lanes:
        direction = road.direction(lane)
        s_fleet = [direction * z[0] for z in _same_direction(road, fleet, direction)]
        length = max(s_fleet) - min(s_fleet) + sum(traffic.extent)
        out += [lane] * int(round(traffic.density * length / 1000.0))
    return out
