"""The safety layer (SPEC section 5): pre-collision check and backup plan.

After each solve, the first ``check_steps`` states of the plan are checked against the exact
rectangles of the neighbours' predicted trajectories: a step whose Shapely distance is below
the margin ``d_kj,t`` (less a small tolerance) predicts a collision. When the solver failed,
or ran past its deadline, or when the plan leaves the vehicle's lane corridor (the margins and
the corridor could not both be kept: the vehicle brakes in its lane rather than leaving it),
or when the check predicts a collision and the backup plan intrudes less into the inflated
neighbours than the plan does (a noisy box that jumped inside the margin cannot be escaped by
braking either), the vehicle takes the backup plan. A vehicle whose body already overlaps a
neighbour's level with it or ahead (:meth:`SafetyLayer.overlaps`: a start that is a
collision, a pile-up) takes it before any solver runs, with status :data:`OVERLAP`: no plan
can keep a margin there, and the optimizer's separating planes are degenerate (its QPs grow
slack rows and take far longer). The backup plan brakes and car-follows in the current
lane, i.e.

* lateral: steer back to the centre of the lane it is in, ``phi_des = -k_y (y - y_lane) / v``
  and ``delta = L k_phi (phi_des - phi) / v``;
* longitudinal: ``a = min(-b, a_IDM)``, with ``a_IDM`` the Intelligent Driver Model towards the
  vehicle ahead in that lane;

every command clipped to the limits of eq. (8)-(9), rolled out over the horizon with the
exact model so the backup is a plan too (and is broadcast like any plan).

The check is speed-aware: the margins it checks include the time headway ``h v`` towards the
vehicle ahead in the ego's lane and the distance to brake from the ego's speed down to that
vehicle's, ``max(v^2 - v_ahead^2, 0) / (2 b)`` (:func:`muacp.planning.formation.headway_margins`),
so a plan that closes to a 0.06 s headway at 21 m/s, or closes fast on a braking car, is
unsafe even where the footprints keep 0.5 m.

On a curved road (:mod:`muacp.models.curvilinear`) the check and the overlap test map the
plan and the predictions to the world frame first, so their footprints and distances stay
exact; the backup's roll-out ignores the curvature (its lane keeping holds it in its lane).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

from muacp.models.footprint import corners_of
from muacp.models.frames import local_bounds, to_global, to_local
from muacp.models.limits import Limits, clip_command
from muacp.models.prediction import idm_acceleration
from muacp.models.road import Road
from muacp.models.vehicle import VehicleGeometry, exact_step
from muacp.planning.interface import Outcome
from muacp.planning.neighbours import Neighbours
from muacp.planning.problem import MPCSolution, corner_row

K_Y = 0.8
"""Lateral gain of the backup's lane keeping [1/s]."""
K_PHI = 2.0
"""Heading gain of the backup's lane keeping [1/s]."""
K_PHI_MAX = 8.0
"""Largest heading gain of the backup's lane keeping, when its drift towards the road's edge
asks for more than :data:`K_PHI` [1/s]."""
OVERLAP = "overlap"
"""Status of a planning call whose ego body overlaps a neighbour's now: no solver ran, the
backup is taken (``backup:collision``)."""


def footprints(states: np.ndarray, length: float, width: float) -> np.ndarray:
    """Shapely polygons of the footprints of ``states (K, >=3)``."""
    return shapely.polygons(corners_of(states, length, width))


def margin_shortfall(
    plan: np.ndarray,
    geometry: VehicleGeometry,
    nb_states: list[np.ndarray] | np.ndarray,
    nb_sizes: list[tuple[float, float]],
    margins: list[np.ndarray],
    check_steps: int,
    tolerance: float,
) -> float:
    """How far [m] the plan intrudes into the margin-inflated neighbours in the checked
    steps: ``max(margin - tolerance - distance)``, ``<= 0`` when it keeps every margin.

    Exact (Shapely distances) whenever it is positive; pairs whose centres are so far
    apart that the two circumscribed circles already keep the margin are not measured, and
    enter with that bound (still ``<= 0``).

    :param plan: ``(N+1, 4)`` planned states, row 0 now
    :param nb_states: per neighbour, ``(N+1, >=3)`` predicted states on the same steps
    :param nb_sizes: per neighbour ``(length, width)`` [m]
    :param margins: per neighbour, ``(N,)`` margins for steps ``1..N`` [m]
    """
    k = min(check_steps, len(plan) - 1)
    if k < 1 or len(nb_states) == 0:
        return -np.inf
    # every neighbour's k states, one after the other, against the ego's k states
    j = len(nb_states)
    if isinstance(nb_states, np.ndarray):  # (J, N+1, >=3) at once
        stacked = nb_states[:, 1 : k + 1, :3].reshape(j * k, 3)
    else:
        stacked = np.concatenate([np.asarray(states)[1 : k + 1, :3] for states in nb_states])
    sizes = np.repeat(np.asarray(nb_sizes, float), k, axis=0)
    ego = np.tile(np.asarray(plan)[1 : k + 1, :3], (j, 1))
    if isinstance(margins, np.ndarray) and margins.ndim == 2:
        need = margins[:, :k].reshape(j * k) - tolerance
    else:
        need = np.concatenate([np.asarray(m, float)[:k] for m in margins]) - tolerance
    # the circumscribed circles' gap: a lower bound on the footprints' distance
    radii = 0.5 * (np.hypot(geometry.length, geometry.width) + np.hypot(sizes[:, 0], sizes[:, 1]))
    bound = np.hypot(*(ego[:, :2] - stacked[:, :2]).T) - radii
    short = need - bound
    close = short > 0.0
    if close.any():  # one Shapely call for every pair the circles do not clear
        gaps = shapely.distance(
            footprints(ego[close], geometry.length, geometry.width),
            shapely.polygons(corners_of(stacked[close], sizes[close, 0], sizes[close, 1])),
        )
        short[close] = need[close] - gaps
    return float(np.max(short))


@dataclass(frozen=True)
class BackupSettings:
    """How the backup plan is rolled out.

    :param geometry: the ego's geometry
    :param limits: actuator and state limits, eq. (7)-(9)
    :param dt: step [s]
    :param horizon: steps of the plan ``N`` [steps]
    :param decel: the least braking while the backup is active [m/s^2]
    """

    geometry: VehicleGeometry
    limits: Limits
    dt: float
    horizon: int
    decel: float


def backup_plan(
    z0: np.ndarray,
    u_prev: np.ndarray,
    lane_y: float,
    leader: tuple[np.ndarray, float] | None,
    settings: BackupSettings,
    band: tuple[float, float] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Brake and follow the lane: ``(states (N+1, 4), inputs (N, 2))`` in the driving frame.

    The heading follows ``phi_des = -K_Y (y - lane_y) / v`` with gain :data:`K_PHI`: a time
    constant of 0.5 s, in which a vehicle taken over mid-way through a lane change drifts
    ``v sin(phi) / K_PHI`` on (1.8 m at 28 m/s and 0.13 rad). Where that drift would carry
    its centre out of ``band``, the gain rises to ``v sin(phi) / room`` (``room`` left to the
    band's edge it heads for), at most :data:`K_PHI_MAX`.

    :param z0: current state [m, m, rad, m/s]
    :param u_prev: previous input [m/s^2, rad]
    :param lane_y: centre of the current lane [m]
    :param leader: ``(predicted states (N+1, 4), length)`` of the vehicle ahead, or None
    :param settings: geometry, limits, step, horizon and braking
    :param band: ``(low, high)`` the centre must keep within (the carriageway less half the
        body's width, driving frame) [m]; None: no edge
    """
    geometry, limits, dt = settings.geometry, settings.limits, settings.dt
    horizon, decel = settings.horizon, settings.decel
    states = [np.asarray(z0, dtype=float)]
    inputs = []
    u_last = np.asarray(u_prev, dtype=float)
    for s in range(horizon):
        z = states[-1]
        v = max(z[3], 1.0)
        phi_des = np.clip(-K_Y * (z[1] - lane_y) / v, -0.2, 0.2)
        gain = K_PHI
        if band is not None:
            drift = z[3] * np.sin(z[2])
            room = band[1] - z[1] if drift > 0 else z[1] - band[0]
            if abs(drift) > K_PHI * room:
                gain = K_PHI_MAX if room <= 0 else min(K_PHI_MAX, abs(drift) / room)
        delta = geometry.wheelbase * gain * (phi_des - z[2]) / v
        gap, v_lead = None, 0.0
        if leader is not None:
            lead_states, lead_length = leader
            lead = lead_states[min(s, len(lead_states) - 1)]
            gap = lead[0] - z[0] - 0.5 * (lead_length + geometry.length)
            v_lead = lead[3]
        a = min(-decel, idm_acceleration(z[3], z[3], gap, v_lead, limits))
        u = clip_command(np.array([a, delta]), limits, u_last, dt)
        nxt = exact_step(z, u, geometry, dt)
        nxt[3] = max(nxt[3], 0.0)
        states.append(nxt)
        inputs.append(u)
        u_last = u
    return np.array(states), np.array(inputs)


@dataclass(frozen=True)
class SafetyLayer:
    """The pre-collision check and the backup plan of one vehicle (SPEC section 5).

    :param backup: how the backup is rolled out
    :param road: the road (the backup keeps the lane the ego is in)
    :param direction: the ego's driving direction, ``+1`` or ``-1``
    :param check_steps: plan steps checked; 0 turns the check off [steps]
    :param tolerance: distance below the margin the check tolerates [m]
    """

    backup: BackupSettings
    road: Road
    direction: int
    check_steps: int
    tolerance: float

    def _world(self, states: np.ndarray) -> np.ndarray:
        """Driving-frame states ``(..., >=3)`` in the world frame on a curved road (where
        footprints and distances are exact), unchanged on the straight one."""
        if not self.road.curved:
            return states
        return self.road.to_world(to_global(np.asarray(states, float), self.direction))

    def shortfall(self, states: np.ndarray, nbrs: Neighbours) -> float:
        """:func:`margin_shortfall` of a plan against the neighbours [m] (in the world frame
        on a curved road)."""
        predictions = nbrs.predictions
        if self.road.curved and len(nbrs.detections):
            states, predictions = self._world(states), self._world(predictions)
        return margin_shortfall(
            states,
            self.backup.geometry,
            predictions,
            nbrs.sizes,
            nbrs.margins,
            self.check_steps,
            self.tolerance,
        )

    def check(
        self,
        solution: MPCSolution,
        z0: np.ndarray,
        u_prev: np.ndarray,
        nbrs: Neighbours,
        corridor: tuple[float, float] | None = None,
    ) -> tuple[Outcome, np.ndarray, np.ndarray]:
        """The plan to execute, ``(outcome, states, inputs)`` (driving frame): the backup
        when the solver failed or ran past its deadline, when the plan leaves the lane
        ``corridor`` (bounds on the centre at heading 0, as the MPC's road rows), or when it
        intrudes into a margin and the backup intrudes less; the solver's plan otherwise."""
        if solution.status == OVERLAP:  # no solver ran: the bodies overlap already
            return (Outcome.BACKUP_COLLISION, *self.backup_for(z0, u_prev, nbrs))
        if not solution.success:
            failed = Outcome.BACKUP_DEADLINE if solution.timed_out else Outcome.BACKUP_SOLVER
            return (failed, *self.backup_for(z0, u_prev, nbrs))
        states, inputs = solution.states, solution.inputs
        if corridor is not None and self.corridor_excess(states, corridor) > self.tolerance:
            return (Outcome.BACKUP_CORRIDOR, *self.backup_for(z0, u_prev, nbrs))
        shortfall = self.shortfall(states, nbrs)
        if shortfall > 0.0:
            b_states, b_inputs = self.backup_for(z0, u_prev, nbrs)
            if self.shortfall(b_states, nbrs) < shortfall:
                return Outcome.BACKUP_COLLISION, b_states, b_inputs
            return Outcome.MARGIN, states, inputs  # the backup would be no safer
        return Outcome.OK, states, inputs

    def overlaps(self, z0: np.ndarray, nbrs: Neighbours) -> bool:
        """Whether the ego's body at ``z0`` (driving frame) overlaps or touches the body of
        a neighbour level with it or ahead (centre not behind the ego's), now: row 0 of its
        prediction, its detected size; exact (Shapely) for the pairs whose circumscribed
        circles meet. A body overlapping from behind does not count: braking, the backup,
        would not end that overlap, the optimizer may."""
        if len(nbrs.detections) == 0:
            return False
        geo = self.backup.geometry
        z0 = np.asarray(z0, float)
        now = np.asarray(nbrs.predictions, float)[:, 0, :3]
        sizes = np.asarray(nbrs.sizes, float)
        radii = 0.5 * (np.hypot(geo.length, geo.width) + np.hypot(sizes[:, 0], sizes[:, 1]))
        close = (np.hypot(*(now[:, :2] - z0[:2]).T) <= radii) & (now[:, 0] >= z0[0])
        if not close.any():
            return False
        ego = footprints(self._world(z0[None, :3]), geo.length, geo.width)[0]
        near = self._world(now[close])
        others = shapely.polygons(corners_of(near, sizes[close, 0], sizes[close, 1]))
        return bool(shapely.intersects(ego, others).any())

    def corridor_excess(self, states: np.ndarray, corridor: tuple[float, float]) -> float:
        """How far [m] a plan reaches beyond the corridor over its whole horizon (a plan
        that means to leave its lane is refused before it gets there), measured on the
        corner rows ``y -+ (L/2) phi`` (:func:`muacp.planning.problem.corner_row`);
        ``<= 0`` inside it, ``-inf`` with the check off."""
        if self.check_steps < 1 or len(states) < 2:
            return -np.inf
        y, phi = states[1:, 1], states[1:, 2]
        rows = np.stack([corner_row(y, phi, side, self.backup.geometry) for side in (1, -1)])
        return float(max(corridor[0] - rows.min(), rows.max() - corridor[1]))

    def backup_for(
        self, z0: np.ndarray, u_prev: np.ndarray, nbrs: Neighbours
    ) -> tuple[np.ndarray, np.ndarray]:
        """The backup plan in the lane the ego is in, behind the nearest vehicle ahead in
        that lane."""
        global_y = to_global(z0, self.direction)[1]
        lane = self.road.lane_of(global_y)
        lane_w = self.road.width_of(lane)
        lane_y = to_local(
            np.array([0.0, self.road.lane_centre(lane), 0.0, 0.0]),
            self.direction,
        )[1]
        leader = None
        best = np.inf
        for det, pred in zip(nbrs.detections, nbrs.predictions, strict=True):
            ahead = pred[0, 0] - z0[0]
            if 0 < ahead < best and abs(pred[0, 1] - lane_y) < lane_w / 2:
                best, leader = ahead, (pred, det.length)
        lo, hi = local_bounds(self.road.carriageway(self.direction), self.direction)
        half = 0.5 * self.backup.geometry.width
        return backup_plan(z0, u_prev, lane_y, leader, self.backup, (lo + half, hi - half))
