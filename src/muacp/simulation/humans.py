"""Human-driven vehicles of the embedded 2D simulator (SPEC section 8).

A scenario's ``role: HV`` vehicles and the cars of its ``traffic:`` block belong to no
fleet: they never send or hear V2V, and the fleet knows them only through perception. Each
is driven by its own driver (:mod:`muacp.models.driver`):

* **Longitudinal, IDM.** The leader of a vehicle is the nearest vehicle ahead (fleet or
  human) whose body reaches at least :data:`LANE_INTRUSION` into the vehicle's lane; while
  it changes lanes, the lane it leaves and the lane it enters both count (the harder
  braking wins). A human reacts to a fleet vehicle exactly as to another human.
* **Yielding.** A vehicle in a neighbouring lane, ahead, moving towards the driver's lane
  faster than :data:`INTENT_SPEED` is *merging*. The driver brakes for it before it is in
  the lane only when that costs at most ``politeness * decel`` (politeness 0: never).
* **Lane changes, MOBIL**, decided every :data:`DECISION_INTERVAL` when not changing lanes,
  to the neighbouring lanes of the same direction; every acceleration in the criterion by
  the IDM with the driver's own parameters (its model of the others); a change is also
  refused when either new neighbour's body already overlaps the driver's. The lateral
  path is a quintic from lane centre to lane centre over the driver's
  ``lane_change_time``, followed by pure pursuit (look-ahead ``max(v * 1 s, 5 m)``); a
  change is aborted back to the lane it left when, before half way, the new follower
  would have to brake harder than ``safe_decel``.
* **Motion.** The commands ``[a, delta]`` (``a`` within ``[-max_brake, accel]``,
  ``delta`` within the scenario's ``limits.delta_max``) move the exact kinematic bicycle
  of eq. (2) by ``dt``, speed kept ``>= 0``. Humans take no grip noise (rain): their
  motion draws nothing from the run's random streams, so the fleet's draws are those of
  the same run without humans.

Every human decides from the states at the start of the step (fleet and humans alike),
then all move. Placement (:func:`place_humans`) draws from the run's start stream, after
the fleet's start jitter, and only when there are humans.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np

from muacp.config import Scenario
from muacp.models.driver import (
    DriverParams,
    MobilAccelerations,
    idm,
    mobil_incentive,
    mobil_safe,
)
from muacp.models.footprint import polygon
from muacp.models.vehicle import VehicleGeometry, exact_step
from muacp.planning.lane_ends import (
    CLOSURE_INSET,
    CLOSURE_LENGTH,
    closure_name,
    closure_states,
)
from muacp.simulation.human_placement import PLACEMENT_TRIES as PLACEMENT_TRIES
from muacp.simulation.human_placement import SEPARATION_TOLERANCE as SEPARATION_TOLERANCE
from muacp.simulation.human_placement import START_CLEARANCE as START_CLEARANCE
from muacp.simulation.human_placement import (
    HumanStart,
    _Body,
    separated,
)
from muacp.simulation.human_placement import place_humans as place_humans

LANE_INTRUSION = 0.3
"""How far a body must reach into a lane to occupy it (be a leader or follower there) [m]."""
INTENT_SPEED = 0.3
"""Lateral speed towards a lane above which a vehicle next to it counts as merging [m/s]."""
DECISION_INTERVAL = 0.5
"""Time between two MOBIL decisions of one driver [s]."""
LOOKAHEAD_TIME = 1.0
"""Pure pursuit's look-ahead time [s] (at least :data:`MIN_LOOKAHEAD`)."""
MIN_LOOKAHEAD = 5.0
"""Shortest pure-pursuit look-ahead distance [m]."""


@dataclass
class _Driver:
    """The mutable state of one human driver."""

    start: HumanStart
    state: np.ndarray
    lane: int
    target: int  # == lane unless changing lanes
    change_start: float = 0.0
    change_from_y: float = 0.0
    change_duration: float = 0.0
    next_decision: float = 0.0


def quintic(s: float) -> float:
    """The smooth blend ``10 s^3 - 15 s^4 + 6 s^5`` of ``s`` clipped to ``[0, 1]``: zero
    slope and curvature at both ends."""
    s = min(max(s, 0.0), 1.0)
    return s**3 * (10.0 - 15.0 * s + 6.0 * s * s)


def pure_pursuit(
    state: Sequence[float], target: Sequence[float], lookahead: float, wheelbase: float
) -> float:
    """Steering angle [rad] that puts the bicycle's arc at ``state`` ``(x, y, phi, ...)``
    through ``target`` ``(x, y)``:
    ``atan(2 L sin(alpha) / l_d)``, ``alpha`` the bearing of the target from the heading."""
    dx, dy = target[0] - state[0], target[1] - state[1]
    alpha = math.atan2(dy, dx) - state[2]
    alpha = math.atan2(math.sin(alpha), math.cos(alpha))
    return math.atan(2.0 * wheelbase * math.sin(alpha) / lookahead)


class Scene:
    """Every vehicle at the start of a step as the drivers see it, per lane: whether each
    body occupies the lane (reaches :data:`LANE_INTRUSION` into it), its position and speed
    along the lane's direction. Built once a step, with every body's nearest neighbour
    ahead and behind in every lane and the vehicles merging towards each lane in front of
    it (one array operation over all pairs); every driver's searches read it."""

    def __init__(self, road, bodies: list[_Body]) -> None:
        self.road = road
        self.bodies = bodies
        self.index = {b.id: k for k, b in enumerate(bodies)}
        z = np.array([b.state for b in bodies], dtype=float).reshape(len(bodies), 4)
        self.length = np.array([b.length for b in bodies], dtype=float)
        width = np.array([b.width for b in bodies], dtype=float)
        lanes = range(road.lanes)
        heading = np.array([road.heading(k) for k in lanes])
        direction = np.array([road.direction(k) for k in lanes], dtype=float)
        centre = np.array([road.lane_centre(k) for k in lanes])
        lane_width = np.array([road.width_of(k) for k in lanes])[None, :]  # (1, L)
        rel = z[:, 2:3] - heading[None, :]  # (B, L)
        extent = 0.5 * (
            width[:, None] * np.abs(np.cos(rel)) + self.length[:, None] * np.abs(np.sin(rel))
        )
        reach = 0.5 * lane_width + extent - LANE_INTRUSION
        self.occupied = np.abs(z[:, 1:2] - centre[None, :]) < reach  # (B, L)
        self.along = direction[None, :] * z[:, 0:1]  # (B, L)
        self.speed = z[:, 3:4] * np.cos(rel)  # (B, L)
        self.y = z[:, 1]
        self.lateral = z[:, 3:4] * np.sin(rel) * direction[None, :]  # (B, L) to its left
        # every pair at once: ds[l, i, j] = along[j, l] - along[i, l]
        along = self.along.T
        self.ds = along[:, None, :] - along[:, :, None]  # (L, B, B)
        other = ~np.eye(len(bodies), dtype=bool)
        bumper = 0.5 * (self.length[:, None] + self.length[None, :])  # (B, B)
        occupying = self.occupied.T[:, None, :]  # (L, 1, B): body j in lane l
        self._nearest = {
            ahead: self._nearest_of(occupying & (ds > 0.0) & other, ds - bumper)
            for ahead, ds in ((True, self.ds), (False, -self.ds))
        }
        # bodies beside a lane (not in it, within 1.5 of its widths) moving towards it
        offset = self.y[:, None] - centre[None, :]  # (B, L)
        towards = -np.sign(offset) * self.lateral  # lateral speed towards the lane
        beside = ~self.occupied & (np.abs(offset) <= 1.5 * lane_width) & (towards > INTENT_SPEED)
        self.merging = beside.T[:, None, :] & (self.ds > 0.0) & other  # (L, B, B)
        self._any_merging = self.merging.any(axis=2).tolist()  # (L, B)

    def _nearest_of(self, mask: np.ndarray, gaps: np.ndarray) -> list[list]:
        """Per lane and body, ``(gap, speed, index)`` of the nearest body among ``mask``
        ``(L, B, B)`` by bumper gap ``gaps`` (the first of equal ones), None: none."""
        gap = np.where(mask, gaps, np.inf)
        j = np.argmin(gap, axis=2)  # (L, B)
        found = mask.any(axis=2).tolist()
        best = np.take_along_axis(gap, j[..., None], axis=2)[..., 0].tolist()
        speed = np.take_along_axis(self.speed.T, j, axis=1).tolist()  # speed[j, l]
        j = j.tolist()
        return [
            [
                (best[lane][i], speed[lane][i], j[lane][i]) if found[lane][i] else None
                for i in range(len(self.bodies))
            ]
            for lane in range(len(j))
        ]

    def neighbour(self, i: int, lane: int, ahead: bool) -> tuple[float, float, int] | None:
        """Bumper gap [m], speed along the lane [m/s] and index of the nearest vehicle
        ahead of (or behind) vehicle ``i`` among those occupying ``lane``; None: none."""
        return self._nearest[ahead][lane][i]

    def merging_ahead(self, i: int, lane: int) -> np.ndarray:
        """Indices of the vehicles ahead of vehicle ``i`` (along ``lane``) that are beside
        ``lane``, within 1.5 of its widths of its centre, and move towards it faster than
        :data:`INTENT_SPEED`."""
        if not self._any_merging[lane][i]:
            return np.zeros(0, int)
        return np.flatnonzero(self.merging[lane, i])


class HumanTraffic:
    """The human-driven vehicles of one run, stepped by their drivers (module docstring)."""

    def __init__(self, scenario: Scenario, starts: list[HumanStart]) -> None:
        self.scenario = scenario
        self.road = scenario.road
        self.drivers = {s.id: _Driver(s, np.array(s.state, float), s.lane, s.lane) for s in starts}
        self.contacts: list[tuple[str, str, float]] = []
        self._touching: set[tuple[str, str]] = set()
        lanes = range(self.road.lanes)
        self._centre = [self.road.lane_centre(k) for k in lanes]
        self._direction = [self.road.direction(k) for k in lanes]
        self._size = np.array(
            [[d.start.geometry.length, d.start.geometry.width] for d in self.drivers.values()]
        ).reshape(len(self.drivers), 2)

    @property
    def geometry(self) -> dict[str, VehicleGeometry]:
        return {i: d.start.geometry for i, d in self.drivers.items()}

    def states(self) -> dict[str, np.ndarray]:
        return {i: d.state.copy() for i, d in self.drivers.items()}

    def step(
        self,
        fleet: Mapping[str, np.ndarray],
        fleet_geometry: Mapping[str, VehicleGeometry],
        time: float,
    ) -> None:
        """Move every human by one ``dt`` from the states at ``time`` (fleet: ``fleet``)."""
        bodies = [
            _Body(i, np.asarray(z, float), fleet_geometry[i].length, fleet_geometry[i].width)
            for i, z in fleet.items()
        ] + [
            _Body(i, d.state, d.start.geometry.length, d.start.geometry.width)
            for i, d in self.drivers.items()
        ]
        for end, state in closure_states(self.road):  # a lane's end: a car that never moves
            width = self.road.width_of(end.lane) - 2 * CLOSURE_INSET
            bodies.append(_Body(closure_name(self.road, end), state, CLOSURE_LENGTH, width))
        scene = Scene(self.road, bodies)
        commands = {i: self._command(d, scene, time) for i, d in self.drivers.items()}
        dt = self.scenario.dt
        for i, d in self.drivers.items():
            z = exact_step(d.state, commands[i], d.start.geometry, dt)
            z[3] = max(float(z[3]), 0.0)
            d.state = np.asarray(z, float)
        self._record_contacts(time + dt)

    # -- the driver ------------------------------------------------------------------

    def _command(self, d: _Driver, scene: Scene, time: float) -> np.ndarray:
        p, me = d.start.params, self._body(d)
        if d.target == d.lane and time >= d.next_decision:
            d.next_decision = time + DECISION_INTERVAL
            self._decide(d, me, scene, time)
        elif d.target != d.lane:
            self._maybe_abort(d, me, scene, time)
        lanes = {d.lane, d.target}
        a = min(self._idm(p, me, self.leader(me, lane, scene)) for lane in lanes)
        a = min(a, self._yield(p, me, d.lane, scene))
        a = min(max(a, -p.max_brake), p.accel)
        return np.array([a, self._steer(d, time)])

    def _body(self, d: _Driver) -> _Body:
        g = d.start.geometry
        return _Body(d.start.id, d.state, g.length, g.width)

    def leader(self, me: _Body, lane: int, scene: Scene) -> tuple[float, float] | None:
        """Bumper gap [m] and speed [m/s] of the nearest vehicle ahead of ``me`` in
        ``lane`` (None: a free road)."""
        found = scene.neighbour(scene.index[me.id], lane, ahead=True)
        return None if found is None else found[:2]

    def follower(self, me: _Body, lane: int, scene: Scene) -> tuple[float, float, _Body] | None:
        """Bumper gap, speed and body of the nearest vehicle behind ``me`` in ``lane``."""
        found = scene.neighbour(scene.index[me.id], lane, ahead=False)
        return None if found is None else (found[0], found[1], scene.bodies[found[2]])

    @staticmethod
    def _idm(p: DriverParams, me: _Body, lead: tuple[float, float] | None) -> float:
        v = float(me.state[3])
        if lead is None:
            return idm(v, None, 0.0, p)
        return idm(v, lead[0], lead[1], p)

    def _yield(self, p: DriverParams, me: _Body, lane: int, scene: Scene) -> float:
        """The IDM acceleration towards the merging vehicles it yields to (``inf``: none)."""
        i = scene.index[me.id]
        out = math.inf
        for j in scene.merging_ahead(i, lane):
            gap = float(scene.ds[lane, i, j] - 0.5 * (me.length + scene.length[j]))
            a = self._idm(p, me, (gap, float(scene.speed[j, lane])))
            if a >= -p.politeness * p.decel:
                out = min(out, a)
        return out

    def _lanes_beside(self, lane: int) -> list[int]:
        direction = self.road.direction(lane)
        return [
            k
            for k in (lane - 1, lane + 1)
            if 0 <= k < self.road.lanes and self.road.direction(k) == direction
        ]

    def mobil(self, d: _Driver, me: _Body, lane: int, scene: Scene) -> float | None:
        """MOBIL's incentive [m/s^2] of a change of ``d`` to ``lane``, None when it is not
        safe or a new neighbour already overlaps."""
        p = d.start.params
        new_lead = self.leader(me, lane, scene)
        new_follow = self.follower(me, lane, scene)
        if (new_lead is not None and new_lead[0] <= 0.0) or (
            new_follow is not None and new_follow[0] <= 0.0
        ):
            return None
        old_lead = self.leader(me, d.lane, scene)
        old_follow = self.follower(me, d.lane, scene)
        v_me = float(me.state[3])
        acc = MobilAccelerations(
            own=self._idm(p, me, old_lead),
            own_after=self._idm(p, me, new_lead),
        )
        if new_follow is not None:
            gap_n, _v_n, body_n = new_follow
            to_lead = None if new_lead is None else (gap_n + me.length + new_lead[0], new_lead[1])
            acc = replace(acc, new_follower=self._idm(p, body_n, to_lead))
            acc = replace(acc, new_follower_after=self._idm(p, body_n, (gap_n, v_me)))
        if old_follow is not None:
            gap_o, _v_o, body_o = old_follow
            to_lead = None if old_lead is None else (gap_o + me.length + old_lead[0], old_lead[1])
            acc = replace(acc, old_follower=self._idm(p, body_o, (gap_o, v_me)))
            acc = replace(acc, old_follower_after=self._idm(p, body_o, to_lead))
        if not mobil_safe(acc, p.safe_decel):
            return None
        return mobil_incentive(acc, p.politeness)

    def _decide(self, d: _Driver, me: _Body, scene: Scene, time: float) -> None:
        best, choice = d.start.params.threshold, None
        for lane in self._lanes_beside(d.lane):
            if not self.road.is_open(lane, float(me.state[0])):
                continue  # that lane has ended or not begun here: no road to change to
            gain = self.mobil(d, me, lane, scene)
            if gain is not None and gain > best:
                best, choice = gain, lane
        if choice is not None:
            self._begin(d, choice, time)

    def _begin(self, d: _Driver, lane: int, time: float) -> None:
        d.target = lane
        d.change_start = time
        d.change_from_y = float(d.state[1])
        d.change_duration = d.start.params.lane_change_time

    def _maybe_abort(self, d: _Driver, me: _Body, scene: Scene, time: float) -> None:
        progress = (time - d.change_start) / d.change_duration
        if progress >= 0.5:
            return
        follow = self.follower(me, d.target, scene)
        if follow is None:
            return
        gap, _v, body = follow
        a = self._idm(d.start.params, body, (max(gap, 0.0), float(me.state[3])))
        if a < -d.start.params.safe_decel:
            d.lane, d.target = d.target, d.lane  # back to the lane it left
            d.change_start = time
            d.change_from_y = float(d.state[1])
            d.change_duration = max(progress, 0.2) * d.start.params.lane_change_time

    def _reference_y(self, d: _Driver, time: float) -> float:
        end = self._centre[d.target]
        if d.target == d.lane:
            return end
        s = (time - d.change_start) / d.change_duration
        return d.change_from_y + (end - d.change_from_y) * quintic(s)

    def _steer(self, d: _Driver, time: float) -> float:
        x, y, phi, v = d.state.tolist()
        if (
            d.target != d.lane
            and time - d.change_start >= d.change_duration
            and abs(y - self._centre[d.target]) < 0.3
        ):
            d.lane = d.target
        lookahead = max(v * LOOKAHEAD_TIME, MIN_LOOKAHEAD)
        ahead = lookahead / max(v, 1.0)
        target = (x + self._direction[d.target] * lookahead, self._reference_y(d, time + ahead))
        delta = pure_pursuit((x, y, phi), target, lookahead, d.start.geometry.wheelbase)
        limit = self.scenario.limits.delta_max
        return min(max(delta, -limit), limit)

    def _record_contacts(self, time: float) -> None:
        """Human-human contacts, each pair once per touch (the fleet's are the metrics'):
        exact footprints for the pairs whose bounding circles meet and that no axis of
        either box separates by more than :data:`SEPARATION_TOLERANCE`."""
        ids = list(self.drivers)
        if len(ids) < 2:
            return
        z = np.array([self.drivers[i].state for i in ids])
        size = self._size
        radius = 0.5 * np.hypot(size[:, 0], size[:, 1])
        centre = np.hypot(z[:, None, 0] - z[None, :, 0], z[:, None, 1] - z[None, :, 1])
        near = np.triu(centre <= radius[:, None] + radius[None, :], k=1)
        first, second = np.nonzero(near)
        keep = ~separated(z[first], size[first], z[second], size[second])
        touching: set[tuple[str, str]] = set()
        for k, m in zip(first[keep], second[keep], strict=True):
            poly = polygon(*z[k, :3], size[k, 0], size[k, 1])
            if poly.intersects(polygon(*z[m, :3], size[m, 0], size[m, 1])):
                pair = (ids[k], ids[m])
                touching.add(pair)
                if pair not in self._touching:
                    self.contacts.append((ids[k], ids[m], round(time, 9)))
        self._touching = touching


# -- placement ----------------------------------------------------------------------
