"""A lower bound on the formation time, from the start states and the limits alone.

Each vehicle that starts outside its target lane must (a) have room in that lane before it
moves across, since the merge's gap acceptance (:func:`muacp.planning.formation.acceptance_gap`)
holds it until then, and (b) change lanes. Its bound is the sum of the shortest times of
the two at the limits of eq. (8)-(9); the formation's bound is the largest over its
vehicles:

* **lane change** (:func:`lane_change_time`): rest to rest laterally over the distance from
  its start to within the in-lane tolerance (0.5 m) of the target lane's centre, as a
  triple integrator under the lateral jerk ``v^2 ddelta_max / (lf + lr)``, acceleration
  ``v^2 delta_max / (lf + lr)`` and speed ``v sin(phi_max)`` the steering and heading
  limits allow at ``v``, the larger of its start speed and its LV's cruise speed (the
  small-angle bicycle; at 15 m/s and 3.7 m it is 1.89 s, the exact model's minimum
  :func:`muacp.experiments.measures.lane_change_bound.min_lane_change_time` 1.90 s);
* **room** (:func:`opening_time`): the FV in slot ``k`` (the LV's last broadcast order)
  needs, behind its LV's centre, the bodies of the ``k`` vehicles up to it and, between
  each two, the least the acceptance rule ever asks (``d_min + s_0 + h v``, ``h`` the
  headway, ``v`` the LV's cruise speed); the distance it lacks at the start is closed
  relative to the LV (which keeps its speed) from the start's relative speed, under the
  braking ``-a_min`` and the jerk ``da_max / dt`` (:func:`fall_back_time`; it need not
  come back to relative rest: it may move across while still falling back); an FV that
  closes in on its room needs that much more room as its constant-velocity prediction
  over the acceptance's look-ahead (the MPC's horizon) closes in.

Each part is a shortest time under the limits, and the acceptance rule lets no vehicle
start across before it has the room, so no planner that keeps the limits and the rule
forms faster; the bound ignores that the vehicles share the road (each has the road to
itself), so it is optimistic where they queue for the same gaps.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from muacp.config import Scenario, formation_slots
from muacp.experiments.measures.ground_truth import LANE_TOLERANCE
from muacp.models.limits import Limits
from muacp.models.vehicle import VehicleGeometry


def rest_to_rest_time(distance: float, jerk: float, accel: float, speed: float = math.inf) -> float:
    """Shortest time [s] to move ``distance`` [m] from rest to rest with
    ``|jerk| <= jerk`` [m/s^3], ``|a| <= accel`` [m/s^2] and ``|v| <= speed`` [m/s] (the
    time-optimal S-curve of a triple integrator).

    With peak speed ``v_p``, each half (speeding up, slowing down) lasts
    ``t(v_p) = 2 sqrt(v_p / J)`` while ``v_p <= A^2 / J`` (the acceleration never reaches
    ``A``), else ``A / J + v_p / A``, and covers ``v_p t(v_p) / 2`` (symmetry); the peak
    solves ``v_p t(v_p) = d`` unless ``speed`` caps it first, when the rest is cruised."""
    if distance <= 0.0:
        return 0.0

    def half(v: float) -> float:
        return 2.0 * math.sqrt(v / jerk) if v <= accel**2 / jerk else accel / jerk + v / accel

    if speed * half(speed) <= distance:  # the speed limit is reached: cruise the rest
        return 2.0 * half(speed) + (distance - speed * half(speed)) / speed
    knee = accel**2 / jerk  # the peak speed at which the acceleration just reaches A
    if knee * half(knee) >= distance:  # jerk alone: d = v_p 2 sqrt(v_p / J)
        peak = (distance**2 * jerk / 4.0) ** (1.0 / 3.0)
    else:  # v_p^2 / A + v_p A / J = d
        b = accel / jerk
        peak = 0.5 * accel * (-b + math.sqrt(b * b + 4.0 * distance / accel))
    return 2.0 * half(peak)


def lane_change_time(
    lateral: float, speed: float, geometry: VehicleGeometry, limits: Limits
) -> float:
    """Shortest lane change [s] over ``lateral`` [m] at ``speed`` [m/s] (module docstring):
    infinite at rest."""
    if lateral <= 0.0:
        return 0.0
    if speed <= 0.0:
        return math.inf
    scale = speed**2 / geometry.wheelbase
    return rest_to_rest_time(
        lateral,
        scale * limits.ddelta_max,
        scale * limits.delta_max,
        speed * math.sin(limits.phi_max),
    )


SCAN_STEP = 0.01
"""Step [s] of the scan for the first time the room holds while the faller closes in."""


def fall_back_time(
    distance: float,
    jerk: float,
    accel: float,
    speed: float,
    start: float = 0.0,
    check: float = 0.0,
) -> float:
    """Shortest time [s] to fall back ``distance`` [m] relative to a vehicle at constant
    speed, from the relative speed ``start`` [m/s] (positive: already falling back) and
    no relative acceleration, the relative acceleration rising at most at ``jerk``
    [m/s^3] up to ``accel`` [m/s^2] and the relative speed at most ``speed`` [m/s] (the
    other vehicle's speed: the faller cannot reverse). Nothing asks it to end at relative
    rest: it may move across while still falling back, so that is no part of a lower
    bound. While it still closes in (relative speed ``w < 0``), it must have fallen back
    ``-w check`` more: the gap acceptance checks its constant-velocity prediction over
    ``check`` [s]. The motion is the largest braking from the start (jerk, then the
    acceleration held, then the relative speed held at ``speed``), which covers the most
    distance and closes in the slowest at every instant, so no motion meets the room
    sooner; the first time it does is found by bisection (after a scan in steps of
    ``SCAN_STEP`` while it closes in)."""
    ramp = accel / jerk
    gain = max(speed - start, 0.0)  # the relative speed it may still gain

    def moved(t: float) -> float:  # distance covered by the gain alone, uncapped
        if t <= ramp:
            return jerk * t**3 / 6.0
        return (
            jerk * ramp**3 / 6.0 + 0.5 * accel * ramp * (t - ramp) + 0.5 * accel * (t - ramp) ** 2
        )

    def gained(t: float) -> float:
        return 0.5 * jerk * t * t if t <= ramp else 0.5 * accel * ramp + accel * (t - ramp)

    if 0.5 * accel * ramp >= gain:  # the cap is reached during the ramp
        capped = math.sqrt(2.0 * gain / jerk)
    else:
        capped = ramp + (gain - 0.5 * accel * ramp) / accel

    def short(t: float) -> float:  # how far it is from the room at ``t`` (<= 0: there)
        extra = moved(t) if t <= capped else moved(capped) + gain * (t - capped)
        rate = start + min(gained(t), gain)
        return distance + max(-rate, 0.0) * check - (start * t + extra)

    if short(0.0) <= 0.0:
        return 0.0
    lo, hi = 0.0, SCAN_STEP
    while start + min(gained(lo), gain) < 0.0 and short(hi) > 0.0:  # closing in: scan
        lo, hi = hi, hi + SCAN_STEP
    while short(hi) > 0.0:
        lo, hi = hi, 2.0 * hi
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if short(mid) > 0.0 else (lo, mid)
    return hi


def opening_time(
    lacking: float,
    limits: Limits,
    dt: float,
    speed: float,
    start: float = 0.0,
    check: float = 0.0,
) -> float:
    """Shortest time [s] to fall back ``lacking`` [m] relative to an LV at ``speed``
    [m/s], from the relative speed ``start`` [m/s] (the LV's speed less the FV's),
    braking at most ``-a_min`` with jerk at most ``da_max / dt``, with the gap
    acceptance's ``check`` horizon [s] while it closes in (:func:`fall_back_time`)."""
    speed = max(speed, 1e-9)
    jerk, brake = limits.da_max / dt, -limits.a_min
    return fall_back_time(lacking, jerk, brake, speed, min(start, speed), check)


def formation_bound(
    scenario: Scenario, start: np.ndarray, broadcast: dict[str, Sequence[str]] | None = None
) -> float | None:
    """The lower bound [s] on the formation time (module docstring) from the start states
    ``start (V, 4)``; None when every vehicle starts in its target lane.

    :param broadcast: the FV ids in slot order each LV last followed, by LV id (default or
        when it does not list exactly its fleet's FVs: the nominal slots)
    """
    sc = scenario
    index = {v.id: k for k, v in enumerate(sc.vehicles)}
    slots = formation_slots(sc)
    form, limits = sc.formation, sc.limits
    check = sc.planner.horizon * sc.dt  # the gap acceptance's look-ahead
    bounds = []
    for leader in (v for v in sc.vehicles if v.role == "LV"):
        fvs = [v.id for v in sc.vehicles if v.role == "FV" and v.fleet == leader.fleet]
        order = list((broadcast or {}).get(leader.id, ()))
        if sorted(order) != sorted(fvs):
            order = sorted(fvs, key=lambda i: slots[i])
        cruise = leader.speed if leader.speed is not None else leader.v
        direction = sc.road.direction(leader.lane)
        lv = start[index[leader.id]]
        needed = 0.0
        front = leader.geometry.length
        for vid in [leader.id, *order]:
            spec = sc.vehicles[index[vid]]
            z = start[index[vid]]
            if vid != leader.id:
                needed += 0.5 * (front + spec.geometry.length)
                needed += sc.planner.d_min + form.standstill_gap + form.headway * cruise
                front = spec.geometry.length
            lateral = abs(sc.road.lane_centre(sc.target_lane(spec)) - z[1]) - LANE_TOLERANCE
            if lateral <= 0.0:
                continue
            lacking = needed - (lv[0] - z[0]) * direction
            relative = float(lv[3] - z[3])
            room = opening_time(lacking, limits, sc.dt, cruise, relative, check)
            speed = max(float(z[3]), cruise)
            bounds.append(room + lane_change_time(lateral, speed, spec.geometry, limits))
    return max(bounds) if bounds else None
