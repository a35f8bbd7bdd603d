"""Success as a platoon means it (SPEC section 7), on ground-truth arrays.

At the end of an episode every fleet must be a formation: its FVs in the LV's lane behind
it, in the slot order the formation manager last broadcast, each bumper gap at least the
standstill gap ``s_0`` and each follower's time headway ``gap / v`` at least ``h_min``
(default 0.5 s). A run that is not a success records why, one or more of
:data:`FAILURE_REASONS`.

The paper's metrics are per *tested* vehicle (the middle-lane FVs): navigation time is the
first time it is in its target lane; averaged velocity and heading are taken over its
navigation window ``[0, t_nav]`` (the paper's figures are consistent with that, not with
the whole episode).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from muacp.config import Scenario, formation_slots

FAILURE_REASONS = (
    "collision",
    "departure",
    "line",
    "not_merged",
    "timeout",
    "order",
    "headway",
)
"""Why a run failed: two footprints intersected; a corner left the road; a corner crossed
the solid centre line; a vehicle never reached its target lane; every vehicle reached its
target lane at some step but they were not all in it at the end; the FVs ended out of slot
order (or ahead of their LV); a final bumper gap below ``s_0`` or a time headway below
``h_min``."""


@dataclass(frozen=True)
class FleetEnd:
    """One fleet at the last step (driving frame not needed: ``direction`` says which way).

    :param order: state indices of the LV then its FVs in slot order
    :param direction: ``+1`` or ``-1``, the fleet's driving direction
    """

    order: tuple[int, ...]
    direction: int


def fleet_ends(scenario: Scenario, broadcast: Mapping[str, Sequence[str]]) -> list[FleetEnd]:
    """Every fleet's slot order at the end: its LV, then its FVs in the order the LV last
    broadcast (``PlannerOutput.formation``), or in the nominal order of
    :func:`muacp.config.formation_slots` when that is empty or does not list exactly the
    fleet's FVs; the direction is the LV's lane's.

    :param broadcast: the FV ids in slot order (front first) each LV last followed, by LV id
    """
    index = {v.id: k for k, v in enumerate(scenario.vehicles)}
    slots = formation_slots(scenario)
    ends = []
    for fleet in dict.fromkeys(v.fleet for v in scenario.vehicles):
        members = [v for v in scenario.vehicles if v.fleet == fleet]
        leader = next(v for v in members if v.role == "LV")
        fvs = [v.id for v in members if v.role == "FV"]
        order = tuple(broadcast.get(leader.id, ()))
        if len(order) != len(fvs) or set(order) != set(fvs):
            order = tuple(sorted(fvs, key=lambda i: slots[i]))
        ends.append(
            FleetEnd(
                (index[leader.id], *(index[i] for i in order)),
                scenario.road.direction(leader.lane),
            )
        )
    return ends


def _bumper_gaps(final: np.ndarray, lengths: np.ndarray, fleet: FleetEnd) -> np.ndarray:
    """Bumper gaps ``(n-1,)`` from each vehicle to the one before it in slot order, along
    the driving direction [m] (negative: the follower is beside or ahead of it)."""
    idx = list(fleet.order)
    x = final[idx, 0] * fleet.direction
    half = 0.5 * lengths[idx]
    return x[:-1] - x[1:] - half[:-1] - half[1:]


AT_REST = 0.1
"""A follower slower than this has no time headway (the standstill gap judges it): a
planner's numerically zero speed (1e-18 m/s) would give ``gap / v`` of +-1e17 s [m/s]."""


def final_min_headway(
    final: np.ndarray, lengths: np.ndarray, fleets: Sequence[FleetEnd]
) -> float | None:
    """Smallest follower time headway ``bumper gap / follower speed`` across the fleets, in
    slot order [s] (negative: a follower ahead of the vehicle before it); None when no
    fleet has a moving follower (followers at rest, below :data:`AT_REST`, have no time
    headway: the standstill gap judges them).

    :param final: final states ``(V, 4)``
    :param lengths: body lengths ``(V,)`` [m]
    :param fleets: every fleet's slot order
    """
    headways = []
    for fleet in fleets:
        v = final[list(fleet.order[1:]), 3]
        moving = v >= AT_REST
        headways += list(_bumper_gaps(final, lengths, fleet)[moving] / v[moving])
    return float(min(headways)) if headways else None


def formation_faults(
    final: np.ndarray,
    lengths: np.ndarray,
    fleets: Sequence[FleetEnd],
    standstill_gap: float,
    min_headway: float,
) -> tuple[str, ...]:
    """``order`` and / or ``headway`` when a fleet's final states ``final (V, 4)`` are not
    a formation (the lane itself is checked by the in-lane test).

    :param lengths: body lengths ``(V,)`` [m]
    :param fleets: every fleet's slot order
    :param standstill_gap: least bumper gap ``s_0`` [m]
    :param min_headway: least time headway ``h_min`` [s]
    """
    faults: set[str] = set()
    for fleet in fleets:
        x = final[list(fleet.order), 0] * fleet.direction
        v = final[list(fleet.order), 3]
        if np.any(np.diff(x) >= 0.0):  # each one must be behind the one before it
            faults.add("order")
            continue
        bumper = _bumper_gaps(final, lengths, fleet)
        follower_v = np.maximum(v[1:], 1e-9)
        if np.any(bumper < standstill_gap) or np.any(bumper / follower_v < min_headway):
            faults.add("headway")
    return tuple(r for r in FAILURE_REASONS if r in faults)


def lane_faults(in_lane: np.ndarray) -> tuple[str, ...]:
    """``not_merged`` when a vehicle is never in its target lane, else ``timeout`` when they
    are not all in it at the last step; ``in_lane`` is ``(T+1, V)``."""
    if not in_lane.any(axis=0).all():
        return ("not_merged",)
    if not in_lane[-1].all():
        return ("timeout",)
    return ()


@dataclass(frozen=True)
class NavigationAverages:
    """The paper's per-vehicle figures over the tested vehicles that reached their lanes.

    :param navigation_time: mean first time in the target lane [s], None if none reached it
    :param avg_velocity: mean speed over their navigation windows [m/s]
    :param avg_heading: mean heading relative to the lane direction over those windows [rad]
    :param covered: how many tested vehicles the averages cover [-]
    """

    navigation_time: float | None
    avg_velocity: float | None
    avg_heading: float | None
    covered: int


def navigation_averages(
    speeds: np.ndarray, headings: np.ndarray, in_lane: np.ndarray, dt: float
) -> NavigationAverages:
    """Averages over the tested vehicles' navigation windows.

    :param speeds: ``(T+1, K)`` speeds of the tested vehicles [m/s]
    :param headings: ``(T+1, K)`` headings relative to their lane direction [rad]
    :param in_lane: ``(T+1, K)`` in-target-lane flags
    :param dt: step [s]
    """
    times, vel, head = [], [], []
    for k in range(in_lane.shape[1]):
        hits = np.flatnonzero(in_lane[:, k])
        if not hits.size:
            continue
        end = int(hits[0])
        times.append(end * dt)
        window = slice(0, end + 1)
        vel.append(float(speeds[window, k].mean()))
        head.append(float(headings[window, k].mean()))
    if not times:
        return NavigationAverages(None, None, None, 0)
    return NavigationAverages(
        float(np.mean(times)), float(np.mean(vel)), float(np.mean(head)), len(times)
    )
