"""The formation manager: the paper's high-level planner that makes the references (SPEC 3).

The paper leaves the high-level planner open. Where vehicles start crowded it must do what
a platoon manager does; this module holds that logic as pure functions, all in the driving
frame (:mod:`muacp.models.frames`), run by each fleet's LV and broadcast over V2V.

* **Spacing** (CACC-style constant time gap): the centre of the vehicle in slot ``k`` is
  ``(L_(k-1) + L_k) / 2 + s_0 + T_g v`` behind the centre of the one in slot ``k - 1``
  (slot 0 the LV), with ``s_0`` the standstill bumper gap, ``T_g`` the time gap and ``v`` the
  formation speed, so bodies never overlap whatever their lengths (trucks included).
* **Slot assignment** from the current states, not from the nominal order: the FVs' predicted
  positions ``x_i + v_i t_a`` are matched to the slots by
  :func:`scipy.optimize.linear_sum_assignment` on the squared distance; the order held so
  far stands unless the new one is better by more than a swap of two vehicles ``h`` metres
  out of order would be (hysteresis, so the order does not flicker); a vehicle outside the
  target lane level with one inside it takes the slot behind it. Vehicles that share a lane
  cannot pass each other: their slots are then reordered to match their order in that lane.
  An FV that has waited outside the target lane while the FV of the next slot is in that
  lane ahead of it takes the later slot (:func:`yield_slots`) rather than wait forever.
* **Gap acceptance** (the merge order): a vehicle moves across only when, over the
  predicted horizon, every vehicle in the lanes it crosses or enters keeps a bumper gap of
  at least ``margin + s_0 + max(T_a v_b + (v_b^2 - v_f^2) / (2 b), h v_b)`` to it (an
  RSS-style rule, :func:`acceptance_gap`: ``T_a`` the response time, ``b`` the braking of
  both, ``v_b`` and ``v_f`` the speeds of the one behind and the one in front, ``h`` the
  MPC's headway, the least it asks); predictions are
  the neighbours' broadcast plans, or with the link down its own fused detections at
  constant velocity, inflated by their (confidence-driven) margins, so with every link lost
  the FVs still merge, more conservatively, never blindly. Vehicles already in the target
  lane open the gaps by tracking their slots, which are spaced for the merging ones.
* **Parallel gap creation** (:func:`muacp.planning.stretch.stretch_schedule`): FVs packed
  ahead of their slots fall back on one schedule, each in proportion to how far it is from
  its place in the merge configuration, so every gap the merges need opens at once.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import linear_sum_assignment

ARRIVAL_TIME = 2.0
"""Look-ahead ``t_a`` of the predicted positions the slots are matched to [s]."""
HYSTERESIS = 4.0
"""How far ``h`` two vehicles must be out of their held order before they swap slots [m]."""
OUT_OF_LANE_BIAS = 2.0
"""Vehicles outside the target lane are matched as if this much further back [m]: level with
one inside it, they take the slot behind."""


@dataclass(frozen=True)
class Member:
    """One FV as the formation manager sees it (driving frame).

    :param id: the vehicle
    :param x: longitudinal position [m]
    :param v: speed [m/s]
    :param length: body length [m]
    :param lane: the lane it is in now
    """

    id: str
    x: float
    v: float
    length: float
    lane: int


def slot_spacing(
    front_length: float, back_length: float, speed: float, standstill_gap: float, time_gap: float
) -> float:
    """Centre-to-centre distance between two consecutive slots [m]:
    ``(L_front + L_back) / 2 + s_0 + T_g max(v, 0)``."""
    return 0.5 * (front_length + back_length) + standstill_gap + time_gap * max(speed, 0.0)


def slot_offsets(
    lengths: Sequence[float],
    leader_length: float,
    speed: float,
    standstill_gap: float,
    time_gap: float,
) -> np.ndarray:
    """Distances [m] from the LV's centre back to the centre of each slot, for the
    vehicles ``lengths`` in slot order (front first)."""
    fronts = np.concatenate([[leader_length], np.asarray(lengths, dtype=float)[:-1]])
    gaps = [
        slot_spacing(f, b, speed, standstill_gap, time_gap)
        for f, b in zip(fronts, lengths, strict=True)
    ]
    return np.cumsum(gaps)


def assign_slots(
    leader_x: float,
    leader_length: float,
    members: Sequence[Member],
    target_lane: int,
    spacing: tuple[float, float, float],
    previous: Sequence[str] = (),
) -> tuple[str, ...]:
    """The FVs' ids in slot order (front first), matched to the slots behind the LV.

    Vehicles of ``previous`` that are not among ``members`` (not seen this step) keep their
    slots; the members share the others.

    :param leader_x: the LV's position [m]
    :param leader_length: the LV's length [m]
    :param members: the FVs seen this step
    :param target_lane: the formation's lane
    :param spacing: ``(speed [m/s], standstill gap [m], time gap [s])`` of the slots
    :param previous: the last order (ids), kept unless clearly worse (hysteresis)
    """
    if not members:
        return tuple(previous)
    ids = {m.id for m in members}
    unseen = {k: vid for k, vid in enumerate(previous) if vid not in ids}
    total = len(members) + len(unseen)
    free = [k for k in range(total) if k not in unseen]
    speed, s0, tg = spacing
    lengths = np.array([m.length for m in members], dtype=float)
    nominal = float(np.add.reduce(lengths) / lengths.size)  # np.mean, without its wrapper
    slot_x = leader_x - slot_offsets([nominal] * total, leader_length, speed, s0, tg)[free]
    outside = np.array([m.lane != target_lane for m in members], dtype=float)
    ahead = np.array([m.x + (m.v - speed) * ARRIVAL_TIME for m in members])
    ahead -= OUT_OF_LANE_BIAS * outside
    cost = (ahead[:, None] - slot_x[None, :]) ** 2
    rows, cols = linear_sum_assignment(cost)
    best = {members[i].id: free[k] for i, k in zip(rows, cols, strict=True)}
    held = {vid: k for k, vid in enumerate(previous) if vid in ids}
    if sorted(held.values()) == free:
        # keep the held order unless the new one gains more than a swap of two neighbours
        # that are HYSTERESIS metres out of order would (2 S h, S the slot spacing)
        index = {m.id: i for i, m in enumerate(members)}
        kept = sum(cost[index[vid], free.index(k)] for vid, k in held.items())
        swap = 2.0 * slot_spacing(nominal, nominal, speed, s0, tg) * HYSTERESIS
        if kept - cost[rows, cols].sum() <= swap:
            best = held
    slot_of = {**_keep_lane_order(members, best), **{vid: k for k, vid in unseen.items()}}
    return tuple(sorted(slot_of, key=slot_of.__getitem__))


def yield_slots(
    order: Sequence[str],
    members: Sequence[Member],
    target_lane: int,
    waited: dict[str, float],
    patience: float,
) -> tuple[str, ...]:
    """Slot reassignment that breaks a wait: an FV outside the target lane that has waited
    ``patience`` [s] (``waited``: how long each FV has gone without gaining a lane) while
    the FV of the next slot is in the target lane ahead of it takes that later slot (the
    two swap, and it may go on down the order): merging in front of it would mean passing
    it first, and the assignment's hysteresis can hold such an order.

    :param order: the FV ids in slot order
    :param members: the FVs seen this step
    """
    at = {m.id: m for m in members}
    out = list(order)
    for k in range(len(out) - 1):
        a, b = at.get(out[k]), at.get(out[k + 1])
        if a is None or b is None or waited.get(a.id, 0.0) < patience:
            continue
        if a.lane != target_lane and b.lane == target_lane and b.x > a.x:
            out[k], out[k + 1] = out[k + 1], out[k]
    return tuple(out)


def _keep_lane_order(members: Sequence[Member], slot_of: dict[str, int]) -> dict[str, int]:
    """Reassign the slots held by the vehicles of each lane in their order along the lane
    (front vehicle, front slot): vehicles in one lane cannot pass each other."""
    slot_of = dict(slot_of)
    for lane in {m.lane for m in members}:
        group = sorted((m for m in members if m.lane == lane), key=lambda m: -m.x)
        slots = sorted(slot_of[m.id] for m in group)
        for m, k in zip(group, slots, strict=True):
            slot_of[m.id] = k
    return slot_of


@dataclass(frozen=True)
class LaneOccupant:
    """A vehicle in a lane the ego may enter, with its prediction (driving frame).

    :param states: predicted states ``(K, 4)`` on the ego's steps ``0..K-1``
    :param length: body length [m]
    :param margin: safety margin the ego keeps to it [m] (eq. 21)
    :param cooperative: a member of the ego's fleet: it broadcasts its plan and keeps its
        own headway rows, so the rule's braking-distance term (for vehicles that do not
        coordinate) does not apply to it (:func:`gap_is_open`)
    """

    states: np.ndarray
    length: float
    margin: float
    cooperative: bool = False


def acceptance_gap(
    v_behind: np.ndarray | float,
    v_front: np.ndarray | float,
    margin: np.ndarray | float,
    rule: Acceptance,
) -> np.ndarray:
    """The bumper gap [m] a merge needs between a vehicle behind at ``v_behind`` and one in
    front at ``v_front`` [m/s], an RSS-style longitudinal rule with both braking alike at
    ``b``: ``margin + s_0 + max(T_a v_b + (v_b^2 - v_f^2) / (2 b), h v_b)``: the margin,
    the standstill gap, the response time ``T_a`` at the rear vehicle's speed and the
    difference of the two braking distances (more room when the rear one is faster, less
    when the gap is opening), never below the time headway ``h v_b`` that the MPC's
    headway rows keep once the two share a lane. Without ``b`` the rule is the fixed time
    gap ``margin + s_0 + T_a v_b``."""
    v_b = np.maximum(np.asarray(v_behind, dtype=float), 0.0)
    need = rule.accept_time * v_b
    if rule.brake is not None:
        v_f = np.maximum(np.asarray(v_front, dtype=float), 0.0)
        need = np.maximum(need + (v_b**2 - v_f**2) / (2.0 * rule.brake), rule.headway * v_b)
    return np.asarray(margin, dtype=float) + rule.standstill_gap + need


@dataclass(frozen=True)
class Acceptance:
    """The merge's gap acceptance rule (:func:`acceptance_gap`), as the planner and the
    metrics both apply it.

    :param standstill_gap: ``s_0`` [m]
    :param accept_time: response time ``T_a`` [s]
    :param brake: braking deceleration ``b`` of both vehicles [m/s^2] (None: the fixed time
        gap)
    :param headway: the MPC's time headway ``h``, the least the rule asks [s]
    """

    standstill_gap: float
    accept_time: float
    brake: float | None = None
    headway: float = 0.0

    def need(
        self, v_behind: np.ndarray | float, v_front: np.ndarray | float, margin=0.0
    ) -> np.ndarray:
        """:func:`acceptance_gap` under this rule [m]."""
        return acceptance_gap(v_behind, v_front, margin, self)


def gap_is_open(
    ego_x: np.ndarray,
    ego_speed: np.ndarray,
    ego_length: float,
    occupants: Sequence[LaneOccupant],
    rule: Acceptance,
) -> bool:
    """Gap acceptance: every occupant keeps a bumper gap of at least
    :func:`acceptance_gap` to the ego at every predicted step, behind or in front of it. For
    a fleet member (``cooperative``) the braking-distance term only ever lowers what is
    asked (a gap that opens), never raises it above the fixed time gap: the member follows a
    broadcast plan and keeps its own headway, while the term's extra room covers vehicles
    that do not coordinate (human drivers, recorded and outside traffic).

    :param ego_x: the ego's predicted positions ``(K,)`` [m]
    :param ego_speed: its predicted speeds ``(K,)`` [m/s]
    :param ego_length: its length [m]
    :param occupants: the vehicles in the lanes it would cross or enter
    :param rule: the acceptance rule
    """
    plain = replace(rule, brake=None)

    def relaxed(v_behind: np.ndarray, v_front: np.ndarray, margin: float) -> np.ndarray:
        return np.minimum(
            rule.need(v_behind, v_front, margin), plain.need(v_behind, v_front, margin)
        )

    for occ in occupants:
        need = relaxed if occ.cooperative else rule.need
        k = min(len(ego_x), len(occ.states))
        dx = occ.states[:k, 0] - ego_x[:k]
        bumper = np.abs(dx) - 0.5 * (ego_length + occ.length)
        front = dx >= 0.0
        behind_speed = np.where(front, ego_speed[:k], occ.states[:k, 3])
        front_speed = np.where(front, occ.states[:k, 3], ego_speed[:k])
        if np.any(bumper < need(behind_speed, front_speed, occ.margin)):
            return False
    return True


def in_band(y: np.ndarray, width: np.ndarray | float, band: tuple[float, float]) -> np.ndarray:
    """Whether a body of ``width`` centred at ``y`` overlaps the lateral band ``(lo, hi)``."""
    half = 0.5 * np.asarray(width, dtype=float)
    return (y + half > band[0]) & (y - half < band[1])


@dataclass(frozen=True)
class Neighbour:
    """A neighbour as the merge decision sees it (driving frame).

    :param states: predicted states ``(K, 4)`` on the ego's steps ``0..K-1``
    :param length: body length [m]
    :param width: body width [m]
    :param margin: safety margin the ego keeps to it [m]
    :param rank: its slot in the ego's formation (0 the LV), None when not of the fleet
    :param bound_for: for a fleet member with no broadcast plan that has yet to reach the
        fleet's target lane, the lateral span ``(lo, hi)`` [m] from its centre to that lane's
        centre, which the formation will send it across; None otherwise
    """

    states: np.ndarray
    length: float
    width: float
    margin: float
    rank: int | None = None
    bound_for: tuple[float, float] | None = None


def merge_is_open(
    ego_x: np.ndarray,
    ego_speed: np.ndarray,
    ego: tuple[float, int],
    band: tuple[float, float],
    neighbours: Sequence[Neighbour],
    rule: Acceptance,
) -> bool:
    """May the ego move into the lateral ``band`` now (the lanes it crosses or enters)?

    Vehicles in the band now count, and so do those whose prediction enters it if they are
    not of the fleet or hold an earlier slot (later slots yield: a fixed merge order, so two
    FVs never wait for each other). A fleet member with no broadcast plan (no V2V) is
    predicted along its lane, so its merge does not show in its prediction: one with an
    earlier slot counts when its way to the target lane (``bound_for``) crosses the band,
    so two FVs merging from both sides into one gap do not both go. Fleet members in the
    band must lie on the side of the ego their slot says (earlier slots ahead): merging past
    them would leave the ego out of order in a lane where it cannot overtake. Then every one
    of them must leave the gap of :func:`gap_is_open`.

    :param ego_x: the ego's predicted positions ``(K,)`` [m]
    :param ego_speed: its predicted speeds ``(K,)`` [m/s]
    :param ego: ``(length [m], rank)`` of the ego
    :param band: ``(lo, hi)`` lateral band [m]
    :param neighbours: every neighbour
    :param rule: the gap acceptance rule
    """
    length, rank = ego
    occupants = []
    for nb in neighbours:
        inside = in_band(nb.states[:, 1], nb.width, band)
        now = bool(inside[0])
        enters = bool(inside.any()) or (
            nb.bound_for is not None and _spans(nb.bound_for, nb.width, band)
        )
        if not (now or (enters and (nb.rank is None or nb.rank < rank))):
            continue
        if now and nb.rank is not None and (nb.states[0, 0] > ego_x[0]) != (nb.rank < rank):
            return False
        occupants.append(LaneOccupant(nb.states, nb.length, nb.margin, nb.rank is not None))
    return gap_is_open(ego_x, ego_speed, length, occupants, rule)


def _spans(span: tuple[float, float], width: float, band: tuple[float, float]) -> bool:
    """Whether a body of ``width`` whose centre sweeps ``span`` overlaps ``band``."""
    return span[1] + 0.5 * width > band[0] and span[0] - 0.5 * width < band[1]


def merge_goal(current: int, target: int, is_open) -> int:
    """The farthest lane from ``current`` towards ``target`` whose way is open:
    ``is_open(lane)`` is asked for each lane crossed or entered, nearest first, and the
    move stops before the first closed one (``current`` when the next lane is closed)."""
    step = 1 if target > current else -1
    goal = current
    for lane in range(current + step, target + step, step):
        if not is_open(lane):
            break
        goal = lane
    return goal


def headway_margins(
    ego_ref: np.ndarray,
    ego_width: float,
    neighbours: np.ndarray,
    widths: np.ndarray,
    headway: float,
    brake: float | None = None,
    speed: float | None = None,
) -> np.ndarray:
    """Extra margins ``(J, N)`` [m] for steps ``1..N`` towards every neighbour that is ahead
    of the ego's reference in its lane (their bodies overlap laterally), 0 towards the
    others: the time headway ``h v_ref``, so the OBCA distance of eq. (14) keeps a headway
    as well as the margin of eq. (21), and, with ``brake`` ``b`` [m/s^2], the distance the
    ego needs to brake from its speed now ``v_0`` to the
    neighbour's predicted speed, ``max(v_0^2 - v_j^2, 0) / (2 b)``: a follower closing
    fast keeps room to match the speed of the vehicle ahead even if that one brakes as
    hard as it can (the RSS rule with equal braking).

    :param ego_ref: the ego's reference ``(N+1, 4)`` (driving frame)
    :param neighbours: their predictions ``(J, N+1, 4)`` on the same steps
    :param widths: their widths ``(J,)`` [m]
    :param headway: ``h`` [s]
    :param brake: ``b`` [m/s^2]; None leaves the closing term out
    :param speed: ``v_0`` [m/s] (default: the reference's row 0)
    """
    if len(neighbours) == 0:
        return np.zeros((0, len(ego_ref) - 1))
    dx = neighbours[:, 1:, 0] - ego_ref[None, 1:, 0]
    dy = np.abs(neighbours[:, 1:, 1] - ego_ref[None, 1:, 1])
    overlap = dy < 0.5 * (ego_width + np.asarray(widths, dtype=float)[:, None])
    extra = headway * np.maximum(ego_ref[None, 1:, 3], 0.0)
    if brake is not None:
        v0 = max(float(ego_ref[0, 3] if speed is None else speed), 0.0)
        v_ahead = np.maximum(neighbours[:, 1:, 3], 0.0)
        extra = extra + np.maximum(v0**2 - v_ahead**2, 0.0) / (2.0 * brake)
    return np.where((dx > 0.0) & overlap, extra, 0.0)
