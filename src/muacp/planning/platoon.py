"""One vehicle's side of the formation manager: its slot, its merge and its lane corridor.

Each step, before the MPC (paper Fig. 2, the high-level planner; SPEC section 3):

1. **order** (:meth:`PlatoonRole.update_order`): a fleet's LV assigns the slots from the
   states it knows (:func:`muacp.planning.formation.assign_slots`) and broadcasts the order;
   an FV follows the last order its LV's broadcast carried, and, having never heard one
   (no V2V at all, as SEM), assigns the slots itself from its own view; an FV that has
   gone half of ``formation.deadlock_time`` without gaining a lane behind the FV of the
   next slot, already in the target lane, takes that slot
   (:func:`muacp.planning.formation.yield_slots`); an FV also computes the stretch
   schedule (:func:`muacp.planning.stretch.stretch_schedule`) that moves the slots of
   the FVs packed ahead of theirs so that every gap the merges need opens at once;
2. **slot** (:meth:`PlatoonRole.slot_offset`): the slot's position over the horizon,
   ``x_LV,s - o_k(v_LV,s)`` with the offset ``o_k`` of :func:`slot_offsets` at the LV's
   predicted speed (time-gap spacing), or ``k * formation_gap`` when the scenario fixes it;
   along the stretch schedule, an FV ahead of its slot has its slot on itself, moving at
   the schedule's rate relative to the LV over the horizon (:meth:`PlatoonRole.slot_rate`);
   an FV that has lost its LV (out of sight, messages lost) keeps its slot behind the fleet
   member in view with the nearest earlier slot ``j`` (:meth:`PlatoonRole.predecessor`),
   ``x_j,s - (o_k - o_j)(v_j,s)``, and with its LV in view never aims past that slot while
   ``j`` is ahead of it, in any lane (a predecessor still short of its own slot is closed
   up to, not run past through its headway rows or waited beside;
   :func:`muacp.planning.reference.nearer_slot`);
3. **merge** (:meth:`PlatoonRole.lateral_goal`): the lane it steers for: the farthest lane
   towards its target lane whose gap is open (:func:`merge_is_open`, gap acceptance over
   the neighbours' predictions and margins, slot-ordered; a fleet member with an earlier
   slot and no broadcast plan counts in every lane between it and the target lane); a move
   under way is checked with half the acceptance time gap and kept once the body is
   across the lane line;
4. **corridor** (:meth:`PlatoonRole.corridor`): the lateral band its MPC must keep its
   corners in: the lane its centre is in and the lane it steers for (never a third lane),
   widened to its body where the body already reaches beyond them, and the lane of a move
   just given up while it still moves that way, within its
   carriageway less ``EDGE_BUFFER``, as bounds on ``y -+ (L/2) phi``
   (:func:`muacp.planning.problem.corner_row`).

All states in the driving frame (:mod:`muacp.models.frames`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from muacp.config import FormationSettings
from muacp.models.frames import local_bounds, to_global, to_local
from muacp.models.prediction import constant_velocity
from muacp.models.road import Road
from muacp.planning.formation import (
    Acceptance,
    Member,
    Neighbour,
    assign_slots,
    merge_goal,
    merge_is_open,
    slot_offsets,
    yield_slots,
)
from muacp.planning.interface import PlannerInput
from muacp.planning.neighbours import Neighbours
from muacp.planning.reference import MIN_SPEED_OFFSET
from muacp.planning.setup import VehicleTask
from muacp.planning.stretch import Stretch, stretch_schedule

EDGE_BUFFER = 0.1
"""How far inside the road's outer edges and the solid centre line the corridor ends [m]:
the corner rows are linearized, and a neighbour's margin may press the ego to the
corridor's edge."""
LANE_KEEP = 0.3
"""Lateral offset beyond a lane line at which a body counts as in the next lane [m]."""
MERGE_TIME_GAP = 0.5
"""Where the merge configuration's time gap lies between ``min_headway`` and ``time_gap``
(:meth:`PlatoonRole._stretch`): halfway, a formation that is a success (above
``min_headway``) and that the merges' gap acceptance fits in (``accept_time <=
min_headway``) [-]."""


@dataclass(frozen=True)
class Corridor:
    """The lateral band of one step (driving frame).

    :param lanes: ``(low, high)`` lane indices it spans (global numbering)
    :param bounds: bounds on the centre's lateral position at heading 0 [m]
    """

    lanes: tuple[int, int]
    bounds: tuple[float, float]


class PlatoonRole:
    """The formation state of one vehicle: the slot order it follows and the lane it is
    steering for."""

    def __init__(
        self,
        task: VehicleTask,
        road: Road,
        settings: FormationSettings,
        fixed_gap: float | None,
        catch_up: tuple[float, float] = (1.0, 0.4),
        brake: float | None = None,
    ) -> None:
        self.task = task
        self.acceptance = Acceptance(
            settings.standstill_gap, settings.accept_time, brake, settings.headway
        )
        self.catch_up = catch_up  # the reference's tau [s] and slot_catch_up [-]
        self.stretch: Stretch | None = None
        self.dt: float | None = None  # the step, known from the first merge decision
        self._lanes: dict[str, tuple[int, int]] = {}  # FV -> (fewest lanes to go, since)
        self.road = road
        self.settings = settings
        self.fixed_gap = fixed_gap
        self.order: tuple[str, ...] = task.fleet
        self.heard = False  # an order from the LV has arrived
        self.lengths: dict[str, float] = {task.id: task.geometry.length}
        self.target_lane = road.lane_of(task.target_y)
        centre = np.array([0.0, road.lane_centre(self.target_lane), 0.0, 0.0])
        self._target_y = float(to_local(centre, task.direction)[1])  # driving frame
        self.goal: int | None = None
        self.abandoned: int | None = None  # the lane of a move just given up

    # -- 1. order --------------------------------------------------------------------------
    def update_order(self, inp: PlannerInput, nbrs: Neighbours) -> tuple[str, ...]:
        """The slot order this step (FV ids, front first), and the stretch schedule of the
        slots (:func:`muacp.planning.stretch.stretch_schedule`) from the members' positions."""
        order = self._order(inp, nbrs)
        self.stretch = None
        if (
            self.settings.stretch
            and self.task.role == "FV"
            and nbrs.leader is not None
            and self.fixed_gap is None
            and self.order
        ):
            self.stretch = self._stretch(inp, nbrs)
        return order

    def _stretch(self, inp: PlannerInput, nbrs: Neighbours) -> Stretch | None:
        """The stretch schedule from the members this vehicle knows and its LV's state."""
        lead = nbrs.leader[0]
        members = self._positions(inp, nbrs)
        v = max(float(lead[3]), 0.0)
        lengths = [self.lengths.get(vid, self.task.geometry.length) for vid in self.order]
        leader = self.lengths.get(self.task.leader, self.task.geometry.length)
        s0, form = self.settings.standstill_gap, self.settings
        at_rest = slot_offsets(lengths, leader, 0.0, s0, 0.0)
        ranks = np.arange(1, len(self.order) + 1)
        slot = float(lead[0]) - at_rest - ranks * form.time_gap * v
        merge_gap = form.min_headway + MERGE_TIME_GAP * (form.time_gap - form.min_headway)
        merge = float(lead[0]) - at_rest - ranks * merge_gap * v
        errors = {
            vid: (float(slot[k]) - members[vid], float(merge[k]) - members[vid])
            for k, vid in enumerate(self.order)
            if vid in members
        }
        tau = self.catch_up[0]
        return stretch_schedule(errors, max(MIN_SPEED_OFFSET, form.stretch_speed * v), tau)

    def _order(self, inp: PlannerInput, nbrs: Neighbours) -> tuple[str, ...]:
        """The slot order this step (FV ids, front first)."""
        for det in nbrs.detections:
            self.lengths[det.id] = det.length
        if self.task.role == "FV":
            for msg in inp.messages:
                if msg.sender == self.task.leader and msg.formation:
                    self.order, self.heard = tuple(msg.formation), True
            if self.heard:
                return self.order
        if nbrs.leader is None and self.task.role == "FV":
            return self.order  # the leader is unknown this step: keep the order
        lead = self._ego_local(inp) if self.task.role == "LV" else nbrs.leader[0]
        members = self._members(inp, nbrs)
        seen = assign_slots(
            float(lead[0]),
            self.lengths.get(self.task.leader, self.task.geometry.length),
            members,
            self.target_lane,
            (float(lead[3]), self.settings.standstill_gap, self.settings.time_gap),
            self.order,
        )
        if self.dt is not None:  # an FV that cannot merge before its slot takes a later one
            waited = self._waited(inp.step, members)
            seen = yield_slots(
                seen, members, self.target_lane, waited, 0.5 * self.settings.deadlock_time
            )
        self.order = seen
        return self.order

    def _waited(self, step: int, members: list[Member]) -> dict[str, float]:
        """How long [s] each FV outside the target lane has gone without gaining a lane."""
        out = {}
        for m in members:
            lane, since = self._lanes.get(m.id, (None, step))
            gap = abs(m.lane - self.target_lane)
            if lane is None or gap < lane or gap == 0:
                lane, since = gap, step
            self._lanes[m.id] = (min(lane, gap), since)
            out[m.id] = (step - since) * self.dt
        return out

    def _ego_local(self, inp: PlannerInput) -> np.ndarray:
        return to_local(np.asarray(inp.ego, dtype=float), self.task.direction)

    def _members(self, inp: PlannerInput, nbrs: Neighbours) -> list[Member]:
        """The fleet's FVs this vehicle knows now, at any range (the formation reaches
        further back than the neighbour set): itself when an FV, the boxes of the
        neighbour set, the senders of this step's V2V messages (their own state), and its
        other detections."""
        fleet = set(self.task.fleet)
        known: dict[str, tuple[np.ndarray, float]] = {}
        if self.task.id in fleet:
            known[self.task.id] = (self._ego_local(inp), self.task.geometry.length)
        for det, pred in zip(nbrs.detections, nbrs.predictions, strict=True):
            if det.id in fleet:
                known.setdefault(det.id, (pred[0], det.length))
        for msg in inp.messages:
            if msg.sender in fleet and msg.step == inp.step - 1:
                state = to_local(np.asarray(msg.state, dtype=float), self.task.direction)
                known.setdefault(msg.sender, (state, msg.size[0]))
        for det in inp.detections:
            if det.id in fleet:
                state = to_local(np.asarray(det.state, dtype=float), self.task.direction)
                known.setdefault(det.id, (state, det.length))
        return [
            Member(vid, float(z[0]), float(z[3]), length, self._lane(z))
            for vid, (z, length) in known.items()
        ]

    def _positions(self, inp: PlannerInput, nbrs: Neighbours) -> dict[str, float]:
        """The driving-frame positions [m] of the fleet's FVs this vehicle knows now, from
        the sources of :meth:`_members` in its order (one frame change for all)."""
        fleet = set(self.task.fleet)
        known: dict[str, float] = {}
        if self.task.id in fleet:
            known[self.task.id] = float(self._ego_local(inp)[0])
        for det, pred in zip(nbrs.detections, nbrs.predictions, strict=True):
            if det.id in fleet:
                known.setdefault(det.id, float(pred[0, 0]))
        raw: dict[str, tuple[float, ...]] = {}
        for msg in inp.messages:
            if msg.sender in fleet and msg.step == inp.step - 1 and msg.sender not in known:
                raw.setdefault(msg.sender, tuple(msg.state))
        for det in inp.detections:
            if det.id in fleet and det.id not in known:
                raw.setdefault(det.id, tuple(det.state))
        if raw:
            xs = to_local(np.array(list(raw.values()), dtype=float), self.task.direction)[:, 0]
            known.update(zip(raw, (float(x) for x in xs), strict=True))
        return known

    def _lane(self, z_local: np.ndarray) -> int:
        """The lane whose centre is nearest a driving-frame state."""
        return self.road.lane_of(float(to_global(z_local, self.task.direction)[1]))

    # -- 2. slot -----------------------------------------------------------------------------
    def rank(self, vid: str) -> int | None:
        """Slot of ``vid`` in the order (0 the LV), None when not of the fleet."""
        if vid == self.task.leader:
            return 0
        return self.order.index(vid) + 1 if vid in self.order else None

    def slot_offset(self, speed: np.ndarray, rank: int | None = None) -> np.ndarray:
        """Distance from the LV's centre back to the ego's slot (or to slot ``rank``) at LV
        speeds ``speed`` [m], now; along the stretch schedule when there is one
        (:func:`muacp.planning.stretch.stretch_schedule`), the slot of an FV ahead of its
        slot is the FV itself, which then moves at :meth:`slot_rate`."""
        k = (self.rank(self.task.id) or 0) if rank is None else rank
        offset = self._fixed_offset(speed, k)
        if self.stretch is not None and 0 < k <= len(self.order):
            offset = offset + self.stretch.shift(self.order[k - 1])
        return offset

    def slot_rate(self, rank: int | None = None) -> float:
        """The speed of the ego's slot (or of slot ``rank``) relative to the LV along the
        stretch schedule [m/s] (:meth:`muacp.planning.stretch.Stretch.rate`); 0 without
        one. The slot over the horizon is ``x_LV,s - o_k(v_LV,s) + rate * t_s``."""
        k = (self.rank(self.task.id) or 0) if rank is None else rank
        if self.stretch is None or not 0 < k <= len(self.order):
            return 0.0
        return self.stretch.rate(self.order[k - 1])

    def _fixed_offset(self, speed: np.ndarray, k: int) -> np.ndarray:
        """The offset of slot ``k`` itself (no schedule) [m]."""
        if self.fixed_gap is not None:
            return np.full_like(speed, k * self.fixed_gap, dtype=float)
        up_to_ego = [self.lengths.get(v, self.task.geometry.length) for v in self.order[:k]]
        lead = self.lengths.get(self.task.leader, self.task.geometry.length)
        s0 = self.settings.standstill_gap
        at_rest = slot_offsets(up_to_ego, lead, 0.0, s0, 0.0)[-1] if k else 0.0
        return at_rest + k * self.settings.time_gap * np.maximum(speed, 0.0)

    def predecessor(self, nbrs: Neighbours) -> tuple[int, np.ndarray, float] | None:
        """``(rank, predicted states, width [m])`` of the fleet member in view with the
        nearest earlier slot than the ego's (not the LV), None when there is none: whom an
        FV that has lost its LV keeps its slot behind, and whom no FV aims to pass."""
        own = self.rank(self.task.id)
        if not own:
            return None
        best = None
        for det, pred in zip(nbrs.detections, nbrs.predictions, strict=True):
            rank = self.rank(det.id)
            if rank is not None and 0 < rank < own and (best is None or rank > best[0]):
                best = (rank, pred, det.width)
        return best

    # -- 3. merge ----------------------------------------------------------------------------
    def lateral_goal(self, z0: np.ndarray, nbrs: Neighbours, horizon: int, dt: float) -> int:
        """The lane the ego steers for this step (global index).

        A move under way is checked again with half the acceptance time gap (hysteresis, so
        noisy boxes do not make it flicker), and kept whatever the gap once the ego's body
        is across the lane line."""
        self.dt = dt
        current = self._lane(z0)
        target = self.target_lane
        if current == target:
            self.goal = target
            return target
        ego = constant_velocity(z0, horizon, dt)
        others = self._neighbours(nbrs, dt)
        under_way = self.goal is not None and self.goal != current and self._toward(current)
        rule = self.acceptance
        if under_way:  # half the times: hysteresis
            rule = replace(rule, accept_time=0.5 * rule.accept_time, headway=0.5 * rule.headway)

        def is_open(lane: int) -> bool:
            band = local_bounds(self._lane_band(lane), self.task.direction)
            return merge_is_open(
                ego[:, 0],
                ego[:, 3],
                (self.task.geometry.length, self.rank(self.task.id) or 0),
                band,
                others,
                rule,
            )

        goal = merge_goal(current, target, is_open)
        if goal == current and under_way and self._past_line(z0, current):
            goal = self.goal  # committed: its body is already across the lane line
        if under_way and goal != self.goal:
            self.abandoned = self.goal  # given up: the corridor allows for the motion left
        self.goal = goal
        return goal

    def _toward(self, current: int) -> bool:
        return (self.goal - current) * (self.target_lane - current) > 0

    def _past_line(self, z0: np.ndarray, current: int) -> bool:
        """The ego's body already reaches ``LANE_KEEP`` into the lane it steers for."""
        lo, hi = local_bounds(self._lane_band(current), self.task.direction)
        half = 0.5 * self.task.geometry.width
        return bool(z0[1] - half < lo - LANE_KEEP or z0[1] + half > hi + LANE_KEEP)

    def _neighbours(self, nbrs: Neighbours, dt: float) -> list[Neighbour]:
        """The neighbours for the merge decision: along their broadcast plans, or, without
        one, along their lane at their speed (a box's heading error would otherwise sweep
        its constant-velocity prediction across lanes)."""
        out = []
        planned = nbrs.planned or (False,) * len(nbrs.detections)
        target_y = self._target_y
        for det, pred, margin, known in zip(
            nbrs.detections, nbrs.predictions, nbrs.margins, planned, strict=True
        ):
            rank = self.rank(det.id)
            bound_for = None
            if not known:
                pred = constant_velocity(pred[0] * [1.0, 1.0, 0.0, 1.0], len(pred) - 1, dt)
                if rank is not None and self._lane(pred[0]) != self.target_lane:
                    y = float(pred[0, 1])
                    bound_for = (min(y, target_y), max(y, target_y))
            out.append(Neighbour(pred, det.length, det.width, float(margin[0]), rank, bound_for))
        return out

    def _lane_band(self, lane: int) -> tuple[float, float]:
        """Global ``(y_low, y_high)`` of a lane [m]."""
        edges = self.road.lane_edges()
        return float(edges[lane]), float(edges[lane + 1])

    # -- 4. corridor ---------------------------------------------------------------------------
    def corridor(self, z0: np.ndarray, goal: int) -> Corridor:
        """The lane the ego's centre is in, the ``goal`` lane, and, while the ego still moves
        towards it, the lane of a move it has just given up (a move under way cannot stop at
        once), as centre bounds; where the ego's body already reaches beyond those lanes the
        corridor ends at the body, not at the far side of the lane it reaches into (so a
        margin that pushes cannot walk the ego into a third lane step by step)."""
        geometry = self.task.geometry
        y = float(to_global(z0, self.task.direction)[1])
        reach = 0.5 * geometry.width + 0.5 * geometry.length * abs(z0[2])  # as the corner rows
        lanes = [self._lane(z0), goal]
        if self.abandoned is not None:
            towards = self.task.direction * np.sin(z0[2]) * (self.abandoned - self._lane(z0))
            if towards > 0.0:
                lanes.append(self.abandoned)
            else:
                self.abandoned = None
        low, high = min(lanes), max(lanes)
        band = (
            min(self._lane_band(low)[0], y - reach),
            max(self._lane_band(high)[1], y + reach),
        )
        road_lo, road_hi = self.road.carriageway(self.task.direction)
        band = (max(band[0], road_lo + EDGE_BUFFER), min(band[1], road_hi - EDGE_BUFFER))
        lo, hi = local_bounds(band, self.task.direction)
        half = 0.5 * geometry.width
        return Corridor((low, high), (lo + half, hi - half))
