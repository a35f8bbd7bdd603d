"""Success as a platoon means it (SPEC section 7), on ground-truth arrays.

At the end of an episode every fleet must be a formation: its FVs in the LV's lane behind
it, in the slot order the formation manager last broadcast, each bumper gap at least the
standstill gap ``s_0`` and each follower's time headway ``gap / v`` at least ``h_min``
(default 0.5 s). A run that is not a success records why, one or more of
:data:`FAILURE_REASONS`.

A formation is in **deadlock** when it makes no progress for ``formation.deadlock_time``
``T_d`` while an FV still waits outside its target lane. Progress (:func:`find_deadlock`):
over the window, an FV gains a lane towards its target lane, or a waiting FV's
*shortfall* falls by more than ``formation.deadlock_gap`` ``X``. An FV's shortfall
(:func:`merge_shortfalls`) is how far the vehicles in the next lane towards its target
lane (bodies overlapping that lane: the fleet's and the traffic's, human drivers and
replayed or SUMO cars alike) are from leaving it the gap that the merge's
acceptance rule needs (:class:`muacp.planning.formation.Acceptance`, with the margin
``d_min``) on the side its slot says (earlier slots ahead; a vehicle of no slot on the side
it is on), summed over them: 0 when its way is open. The vehicles with a positive part are
whom it waits for.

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
from muacp.models.road import Road
from muacp.planning.formation import Acceptance

FAILURE_REASONS = (
    "collision",
    "departure",
    "line",
    "not_merged",
    "timeout",
    "deadlock",
    "order",
    "headway",
)
"""Why a run failed: two footprints intersected; a corner left the road; a corner crossed
the solid centre line; a vehicle never reached its target lane; every vehicle reached its
target lane at some step but they were not all in it at the end; the formation had made no
progress for ``formation.deadlock_time`` when the episode ended (:func:`find_deadlock`,
listed with ``not_merged`` or ``timeout``); the FVs ended out of slot order (or ahead of
their LV); a final bumper gap below ``s_0`` or a time headway below ``h_min``."""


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


@dataclass(frozen=True)
class Wait:
    """An FV that waits outside its target lane.

    :param vehicle: the FV
    :param blockers: the vehicles of the next lane that do not leave it its gap (empty: its
        way is open by the acceptance rule, and it waits all the same)
    :param shortfall: how far they are from leaving it, summed [m]
    """

    vehicle: str
    blockers: tuple[str, ...]
    shortfall: float


@dataclass(frozen=True)
class Deadlock:
    """A formation that made no progress (:func:`find_deadlock`) until the episode ended.

    :param since: start of the stretch without progress [s]
    :param waits: the FVs still waiting at the end, and whom they wait for
    """

    since: float
    waits: tuple[Wait, ...]

    def text(self) -> str:
        """Who waits for whom, e.g. ``fv5<fv4,fv6;fv7<fv6`` (``-``: nobody in its way)."""
        return ";".join(f"{w.vehicle}<{','.join(w.blockers) or '-'}" for w in self.waits)


def merge_shortfalls(
    states: np.ndarray,
    sizes: np.ndarray,
    waiters: Sequence[tuple[int, int, int]],
    ranks: Mapping[int, int],
    road: Road,
    rule: tuple[Acceptance, float],
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per waiting FV and step: lanes still to cross, shortfall [m] and who blocks it.

    :param states: ground truth ``(T+1, V, 4)``
    :param sizes: ``(V, 2)`` lengths and widths [m]
    :param waiters: ``(vehicle index, target lane, direction)`` of each FV
    :param ranks: slot of every vehicle of the waiters' fleet by index (0 its LV)
    :param road: the road (its lane grid)
    :param rule: the acceptance rule and the margin ``d_min`` [m]
    :returns: ``lanes (T+1, W)`` (int), ``shortfall (T+1, W)`` [m] and ``blocked
        (T+1, W, V)`` (bool), for the waiters in order
    """
    acceptance, margin = rule
    edges = road.lane_edges()
    widths = np.array([road.width_of(k) for k in range(road.lanes)])
    steps, count = states.shape[:2]
    lanes = np.zeros((steps, len(waiters)), dtype=int)
    shortfall = np.zeros((steps, len(waiters)))
    blocked = np.zeros((steps, len(waiters), count), dtype=bool)
    for w, (i, target, direction) in enumerate(waiters):
        x, y, v = states[:, i, 0] * direction, states[:, i, 1], states[:, i, 3]
        lane = road.lanes_of(y)
        lanes[:, w] = np.abs(target - lane)
        near = lane + np.sign(target - lane)  # the next lane towards the target
        lo, width = edges[near], widths[near]
        for j in range(count):
            if j == i:
                continue
            xj, yj, vj = states[:, j, 0] * direction, states[:, j, 1], states[:, j, 3]
            half = 0.5 * sizes[j, 1]
            inside = (yj + half > lo) & (yj - half < lo + width)
            # of the fleet: on the side its slot says; else on the side it is on
            ahead = np.full(steps, ranks[j] < ranks[i]) if j in ranks else xj >= x
            sep = np.where(ahead, xj - x, x - xj) - 0.5 * (sizes[i, 0] + sizes[j, 0])
            need = acceptance.need(np.where(ahead, v, vj), np.where(ahead, vj, v), margin)
            short = need - sep
            hit = inside & (short > 0.0) & (lanes[:, w] > 0)
            blocked[:, w, j] = hit
            shortfall[:, w] += np.where(hit, short, 0.0)
    return lanes, shortfall, blocked


def find_deadlock(
    lanes: np.ndarray, shortfall: np.ndarray, window: int, opened: float
) -> int | None:
    """The first step of the stretch without progress that ends the episode, None when the
    last ``window`` steps made progress or no FV waits at the end.

    No progress from step ``s`` to the end: no FV has fewer lanes to cross at the end than
    at ``s``, and no FV waiting at the end has a shortfall more than ``opened`` [m] below
    its shortfall at ``s``.

    :param lanes: ``(T+1, W)`` lanes each FV still has to cross
    :param shortfall: ``(T+1, W)`` its shortfall [m] (:func:`merge_shortfalls`)
    :param window: ``T_d`` [steps]
    :param opened: ``X`` [m]
    """
    end = len(lanes) - 1
    waiting = lanes[end] > 0
    if end < window or not waiting.any():
        return None

    def stalled(s: int) -> bool:
        no_lane = bool(np.all(lanes[end] >= lanes[s]))
        no_gap = bool(np.all(~waiting | (shortfall[end] > shortfall[s] - opened)))
        return no_lane and no_gap

    if not stalled(end - window):
        return None
    since = end - window
    while since > 0 and stalled(since - 1):
        since -= 1
    return since


def deadlock_of(
    scenario: Scenario,
    states: np.ndarray,
    broadcast: Mapping[str, Sequence[str]],
    traffic: tuple[Sequence[str], np.ndarray, np.ndarray] | None = None,
) -> Deadlock | None:
    """The formation's deadlock at the end of the episode (module docstring), None when
    there is none.

    :param states: ground truth ``(T+1, V, 4)``
    :param broadcast: the FV ids in slot order each LV last followed, by LV id
    :param traffic: the vehicles of no fleet (human drivers, replayed and SUMO cars): their
        ids, ground truth ``(T+1, M, 4)`` and ``(M, 2)`` lengths and widths [m]; they block
        a merge as fleet vehicles do, and are named among whom an FV waits for
    """
    sc, form = scenario, scenario.formation
    ids = [v.id for v in sc.vehicles]
    sizes = np.array([[v.geometry.length, v.geometry.width] for v in sc.vehicles])
    if traffic is not None and len(traffic[0]):
        ids += list(traffic[0])
        states = np.concatenate([states, traffic[1]], axis=1)
        sizes = np.concatenate([sizes, np.asarray(traffic[2], float).reshape(-1, 2)])
    brake = -sc.limits.a_min if form.closing else None
    acceptance = Acceptance(form.standstill_gap, form.accept_time, brake, form.headway)
    rule = (acceptance, sc.planner.d_min)
    window = int(round(form.deadlock_time / sc.dt))
    waits: list[Wait] = []
    lane_rows, short_rows, fvs = [], [], []
    for end in fleet_ends(sc, broadcast):
        ranks = {k: r for r, k in enumerate(end.order)}
        waiters = [(k, sc.target_lane(sc.vehicles[k]), end.direction) for k in end.order[1:]]
        lanes, shortfall, blocked = merge_shortfalls(states, sizes, waiters, ranks, sc.road, rule)
        lane_rows.append(lanes)
        short_rows.append(shortfall)
        fvs += [(k, blocked[-1, w]) for w, (k, _, _) in enumerate(waiters)]
    if not fvs:
        return None
    lanes, shortfall = np.concatenate(lane_rows, axis=1), np.concatenate(short_rows, axis=1)
    since = find_deadlock(lanes, shortfall, window, form.deadlock_gap)
    if since is None:
        return None
    for w, (k, hits) in enumerate(fvs):
        if lanes[-1, w] > 0:
            blockers = tuple(ids[j] for j in np.flatnonzero(hits))
            waits.append(Wait(ids[k], blockers, float(shortfall[-1, w])))
    return Deadlock(since * sc.dt, tuple(waits))
