"""References made by the leader: formation slots and smooth lane changes (SPEC section 3).

The LV drives its target lane at its cruise speed; FV ``k`` with slot ``n`` gets the pose
``n * gap`` behind the LV's predicted trajectory, in the LV's target lane, heading along the
lane, at the LV's speed. The reference is made *dynamically sensible* so that ``Q_y = 100``
cannot drive the MPC into the road edge:

* lateral: a quintic from the vehicle's current lateral position, velocity and acceleration
  to the target lane centre (at rest laterally), over the shortest duration ``T >= T_min``
  whose peak jerk and acceleration stay within ``1/factor`` of the lateral jerk
  ``J = v^2 ddelta_max / (lf + lr)`` and acceleration ``v^2 delta_max / (lf + lr)`` that
  the steering limits allow (acceleration capped by the comfort setting), and whose lateral
  speed stays below ``v tan(phi_lc)`` (the lane-change heading setting); heading follows the
  lateral velocity, ``phi_ref = atan(vy_ref / v_ref)``;
* longitudinal: the slot error ``e`` is closed with time constant ``tau``,
  ``v_ref = v_slot + clip(e / tau) exp(-t / tau)``, ``x_ref`` the integral of ``v_ref``;
  behind a vehicle ahead in the lane and short of its slot (``e > 0``), with ``tau`` at
  least ``v / b + T`` (:func:`following_time_constant`), so that the closing speed it asks
  for stays within the braking-distance rows of the headway
  (:func:`muacp.planning.formation.headway_margins`); past its slot it falls back with the
  plain ``tau`` (opening the gap asks for no closing speed).

All functions work in the driving frame (see :mod:`muacp.models.frames`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from muacp.config import PlannerSettings
from muacp.models.limits import Limits
from muacp.models.prediction import idm_acceleration
from muacp.models.vehicle import VehicleGeometry

MIN_LANE_CHANGE_TIME = 1.0
"""Shortest lane-change reference [s], so that the last centimetres are not rushed."""
MIN_SPEED_OFFSET = 2.0
"""Least of the largest speed offsets used to close a slot error [m/s] (at low speeds)."""


@dataclass(frozen=True)
class ReferenceSettings:
    """What shapes one vehicle's reference; fixed for its planner.

    :param dt: step [s]
    :param geometry: the vehicle's geometry (its wheelbase sets the lateral limits)
    :param limits: actuator and state limits
    :param lane_change_factor: lane-change duration over the jerk-limited minimum [-]
    :param gap_time_constant: time constant ``tau`` for closing a slot error [s]
    :param lane_change_heading: largest heading the lane change asks for [rad]
    :param lane_change_accel: largest lateral acceleration the lane change asks for [m/s^2]
    :param slot_catch_up: largest speed offset used to close a slot error, as a fraction of
        the slot's speed (at least ``MIN_SPEED_OFFSET``) [-]
    """

    dt: float
    geometry: VehicleGeometry
    limits: Limits
    lane_change_factor: float = 1.6
    gap_time_constant: float = 1.0
    lane_change_heading: float = 0.25
    lane_change_accel: float = 3.0
    slot_catch_up: float = 0.4

    @classmethod
    def of(
        cls, settings: PlannerSettings, geometry: VehicleGeometry, limits: Limits, dt: float
    ) -> ReferenceSettings:
        """The reference settings of a planner's ``settings``."""
        return cls(
            dt=dt,
            geometry=geometry,
            limits=limits,
            lane_change_factor=settings.lane_change_factor,
            gap_time_constant=settings.gap_time_constant,
            slot_catch_up=settings.slot_catch_up,
            lane_change_heading=settings.lane_change_heading,
            lane_change_accel=settings.lane_change_accel,
        )


def _quintic_coeffs(
    y0: np.ndarray | float,
    vy0: float,
    ay0: float,
    y1: float,
    T: np.ndarray | float,
    powers: tuple[np.ndarray, ...] | None = None,
) -> tuple[np.ndarray, ...]:
    """The quintic's coefficients ``c3, c4, c5``; ``powers``: ``T**2 .. T**5`` when known."""
    T2, T3, T4, T5 = (T**2, T**3, T**4, T**5) if powers is None else powers
    d = y1 - y0 - vy0 * T - 0.5 * ay0 * T2
    dv = -vy0 - ay0 * T
    da = -ay0
    c3 = (10 * d - 4 * dv * T + 0.5 * da * T2) / T3
    c4 = (-15 * d + 7 * dv * T - da * T2) / T4
    c5 = (6 * d - 3 * dv * T + 0.5 * da * T2) / T5
    return c3, c4, c5


def quintic(
    y0: float, vy0: float, ay0: float, y1: float, duration: float, times: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position, velocity and acceleration of the quintic from ``(y0, vy0, ay0)`` to
    ``(y1, 0, 0)``.

    :param duration: manoeuvre time ``T`` [s]; after it the curve stays at ``y1``
    :param times: sample times from now [s]
    """
    T = max(duration, 1e-6)
    c3, c4, c5 = _quintic_coeffs(y0, vy0, ay0, y1, T)
    t = np.minimum(times, T)
    pos = y0 + vy0 * t + 0.5 * ay0 * t**2 + c3 * t**3 + c4 * t**4 + c5 * t**5
    vel = vy0 + ay0 * t + 3 * c3 * t**2 + 4 * c4 * t**3 + 5 * c5 * t**4
    acc = ay0 + 6 * c3 * t + 12 * c4 * t**2 + 20 * c5 * t**3
    inside = times < T
    return pos, np.where(inside, vel, 0.0), np.where(inside, acc, 0.0)


CANDIDATE_DURATIONS = np.arange(0.5, 12.0001, 0.1)
"""Durations [s] tried for a lane-change quintic, shortest first."""
_TOO_SHORT = CANDIDATE_DURATIONS < MIN_LANE_CHANGE_TIME
"""The candidates below the shortest lane change."""
_CANDIDATE_POWERS = tuple(CANDIDATE_DURATIONS**p for p in (2, 3, 4, 5))
"""``T**2 .. T**5`` of the candidate durations (computed once)."""
_POWERS = np.linspace(0.0, 1.0, 25)[None, :] ** np.arange(5)[:, None]
"""``s^p`` for p = 0..4 at the 25 fractions of a duration where the peaks are sampled."""


def lane_change_duration(
    start: tuple[float, float, float], y1: float, v: float, settings: ReferenceSettings
) -> float:
    """Shortest quintic duration [s] from the lateral state ``start = (y0, vy0, ay0)``
    [m, m/s, m/s^2] to ``y1`` [m] whose peak lateral jerk and acceleration stay within
    ``1 / factor`` of what the steering limits allow at speed ``v`` [m/s]
    (``J = v^2 ddelta_max / (lf + lr)``, ``a_lat = v^2 delta_max / (lf + lr)``, the latter
    also capped at ``lane_change_accel``) and whose lateral speed stays below
    ``v tan(lane_change_heading)``. When no duration qualifies, the one that exceeds the
    limits least is taken.

    Searching from the current lateral velocity and acceleration (not from rest) keeps the
    receding reference consistent while a lane change is under way.
    """
    y0, vy0, ay0 = start
    geometry, limits, factor = settings.geometry, settings.limits, settings.lane_change_factor
    heading_max, accel_max = settings.lane_change_heading, settings.lane_change_accel
    if abs(y1 - y0) < 1e-9 and abs(vy0) < 1e-9 and abs(ay0) < 1e-9:
        return float(CANDIDATE_DURATIONS[np.argmax(CANDIDATE_DURATIONS >= MIN_LANE_CHANGE_TIME)])
    v_eff = max(v, 5.0)
    jerk_max = v_eff**2 * limits.ddelta_max / geometry.wheelbase / factor
    acc_max = min(v_eff**2 * limits.delta_max / geometry.wheelbase / factor, accel_max)
    vel_max = max(v, 1.0) * np.tan(heading_max)
    T = CANDIDATE_DURATIONS
    T2, T3, T4, _T5 = _CANDIDATE_POWERS
    c3, c4, c5 = _quintic_coeffs(y0, vy0, ay0, y1, T, _CANDIDATE_POWERS)
    # at t = T s, s in [0, 1]: each profile is a polynomial in s, coefficients per duration
    jerk = np.stack([6 * c3, 24 * c4 * T, 60 * c5 * T2], 1) @ _POWERS[:3]
    acc = np.stack([np.full_like(T, ay0), 6 * c3 * T, 12 * c4 * T2, 20 * c5 * T3], 1)
    vel = np.stack([np.full_like(T, vy0), ay0 * T, 3 * c3 * T2, 4 * c4 * T3, 5 * c5 * T4], 1)
    score = np.maximum.reduce(
        [
            np.abs(jerk).max(axis=1) / jerk_max,
            np.abs(acc @ _POWERS[:4]).max(axis=1) / max(acc_max, abs(ay0)),
            np.abs(vel @ _POWERS).max(axis=1) / max(vel_max, abs(vy0)),
        ]
    )
    score[_TOO_SHORT] = np.inf
    ok = score <= 1.0
    return float(
        CANDIDATE_DURATIONS[np.argmax(ok)] if ok.any() else CANDIDATE_DURATIONS[np.argmin(score)]
    )


def lateral_state(z: np.ndarray, delta: float, geometry: VehicleGeometry) -> tuple[float, float]:
    """Lateral velocity and acceleration [m/s, m/s^2] of state ``z`` under steering ``delta``."""
    beta = np.arctan(np.tan(delta) * geometry.lr / geometry.wheelbase)
    vy = z[3] * np.sin(z[2] + beta)
    yaw_rate = z[3] * np.cos(beta) * np.tan(delta) / geometry.wheelbase
    return float(vy), float(z[3] * np.cos(z[2] + beta) * yaw_rate)


def lateral_start(
    z0: np.ndarray,
    delta0: float,
    previous: tuple[float, float, float] | None,
    geometry: VehicleGeometry,
    reset_distance: float,
) -> tuple[float, float, float]:
    """Where this step's lateral reference starts: ``(y, vy, ay)``.

    The reference continues from where the previous step's reference said the vehicle
    would be now (``previous``), as a trajectory generator does; it restarts from the
    measured state when there is none or the vehicle is more than ``reset_distance`` [m]
    off it. Restarting from the measured state every step would let any tracking error
    feed back into the reference and grow.
    """
    if previous is not None and abs(previous[0] - z0[1]) <= reset_distance:
        return previous
    vy0, ay0 = lateral_state(z0, delta0, geometry)
    return float(z0[1]), vy0, ay0


def reference(
    z0: np.ndarray,
    start: tuple[float, float, float],
    y_target: float,
    slot_x: np.ndarray,
    slot_v: np.ndarray,
    settings: ReferenceSettings,
    v_cap: np.ndarray | None = None,
    time_constant: float | None = None,
) -> tuple[np.ndarray, tuple[float, float, float]]:
    """The ``(N+1, 4)`` reference ``[x, y, phi, v]`` for one vehicle, and the lateral state
    ``(y, vy, ay)`` the reference has one step ahead (the next step's ``previous``).

    :param z0: current state (driving frame)
    :param start: lateral start ``(y, vy, ay)`` from :func:`lateral_start`
    :param y_target: lateral position of the target lane centre [m]
    :param slot_x: the slot's longitudinal position over the horizon ``(N+1,)`` [m]
    :param slot_v: the slot's speed over the horizon ``(N+1,)`` [m/s]
    :param settings: step, geometry, limits and the lane-change settings
    :param v_cap: a speed cap over the horizon ``(N+1,)`` (see :func:`following_speed`)
    :param time_constant: the slot error's time constant ``tau`` [s] while the ego is
        behind its slot (default the settings'; :func:`following_time_constant` behind a
        vehicle in the lane); a slot behind the ego is always approached with the
        settings' ``tau``: falling back asks for no closing speed
    """
    dt, limits = settings.dt, settings.limits
    n1 = len(slot_x)
    times = np.arange(n1) * dt
    y0, vy0, ay0 = start
    duration = lane_change_duration(start, y_target, z0[3], settings)
    y_ref, vy_ref, ay_ref = quintic(y0, vy0, ay0, y_target, duration, times)
    error = float(slot_x[0] - z0[0])
    gap_time_constant = settings.gap_time_constant
    if time_constant is not None and error > 0.0:  # closing in: within the headway rows
        gap_time_constant = time_constant
    most = max(MIN_SPEED_OFFSET, settings.slot_catch_up * float(slot_v[0]))
    offset = min(max(error / gap_time_constant, -most), most)  # np.clip, on a float
    v_ref = np.clip(slot_v + offset * np.exp(-times / gap_time_constant), 0.0, limits.v_max)
    if v_cap is not None:
        v_ref = np.minimum(v_ref, v_cap)
    x_ref = z0[0] + np.concatenate([[0.0], np.cumsum(v_ref[:-1] * dt)])
    phi_ref = np.clip(np.arctan2(vy_ref, np.maximum(v_ref, 1.0)), -limits.phi_max, limits.phi_max)
    ahead = min(1, n1 - 1)
    nxt = (float(y_ref[ahead]), float(vy_ref[ahead]), float(ay_ref[ahead]))
    return np.stack([x_ref, y_ref, phi_ref, v_ref], axis=1), nxt


def following_speed(
    v0: float,
    a0: float,
    v_des: float,
    gap: float,
    lead_v: float,
    n1: int,
    dt: float,
    limits: Limits,
) -> np.ndarray:
    """Speed cap ``(n1,)`` [m/s] behind an uncooperative vehicle ahead: the Intelligent
    Driver Model (:func:`muacp.planning.safety.idm_acceleration`) rolled over the horizon
    with the leader at constant speed ``lead_v``, from bumper gap ``gap`` [m].

    Its accelerations start from the last command ``a0`` and respect the limits of eq.
    (8)-(9) (range and rate), so the capped speeds are reachable by the MPC."""
    v = np.empty(n1)
    v[0] = v0
    a = a0
    for k in range(1, n1):
        wanted = idm_acceleration(v[k - 1], v_des, gap, lead_v, limits)
        # clip_command's acceleration, in scalars: the rate around a, then the range
        a = min(max(wanted, a - limits.da_max), a + limits.da_max)
        a = float(min(max(a, limits.a_min), limits.a_max))
        v[k] = max(v[k - 1] + a * dt, 0.0)
        gap += (lead_v - 0.5 * (v[k] + v[k - 1])) * dt
    return v


def cruise_slot(
    x0: float, v0: float, v_des: float, n1: int, dt: float, tau: float
) -> tuple[np.ndarray, np.ndarray]:
    """An LV's own 'slot': cruise speed approached from ``v0`` with time constant ``tau``."""
    times = np.arange(n1) * dt
    v = v_des + (v0 - v_des) * np.exp(-times / tau)
    x = x0 + np.concatenate([[0.0], np.cumsum(v[:-1] * dt)])
    return x, v


def in_lane_ahead(ego: np.ndarray, ego_width: float, other: np.ndarray, other_width: float) -> bool:
    """Whether ``other``'s state is ahead of ``ego``'s with the bodies overlapping
    laterally (driving frame): the one the ego follows in its lane."""
    return bool(other[0] > ego[0] and abs(other[1] - ego[1]) < 0.5 * (ego_width + other_width))


def following_time_constant(tau: float, speed: float, brake: float, horizon: float) -> float:
    """The slot error's time constant behind a vehicle ahead in the lane when the headway
    rows keep the distance to brake down to its speed (``FormationSettings.closing``):
    ``max(tau, v / b + T)`` [s], ``v`` the ego's speed [m/s], ``b`` the braking
    deceleration [m/s^2], ``T`` the horizon [s].

    Closing an error ``e`` as ``v_ref = v_slot + (e / tau) exp(-t / tau)`` asks for the
    closing speed ``dv = e / tau`` now, whose braking distance ``v dv / b`` every row of
    the horizon keeps, while the gap shrinks by ``dv tau (1 - exp(-T / tau))``: the rows
    stay feasible for every ``e`` when ``exp(-T / tau) >= v / (b tau)``, which
    ``tau >= v / b + T`` satisfies (``1 - T / tau >= v / (b tau)``). With ``tau`` = 1 s,
    as the free slot error uses, a follower closing on its predecessor at 17 m/s asked
    for more than the rows allow: its soft solutions slid it sideways and it ended out of
    its lane (docs/results/table1.md)."""
    return max(tau, speed / brake + horizon)


def nearer_slot(
    slot: tuple[np.ndarray, np.ndarray], behind: tuple[np.ndarray, np.ndarray]
) -> tuple[np.ndarray, np.ndarray]:
    """Step by step the nearer of two slot trajectories ``(x, v)`` (driving frame): the
    slot from the LV's plan, and the slot ``behind`` the predecessor. A follower whose
    predecessor is still short of its own slot then closes up to the predecessor at its
    speed instead of running at the LV's slot through the predecessor's headway rows, or
    waiting beside it in the next lane (a CACC takes the predecessor's state, not only the
    leader's)."""
    x, v = slot
    bx, bv = behind
    nearer = bx < x
    return np.where(nearer, bx, x), np.where(nearer, bv, v)
