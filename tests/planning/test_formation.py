"""The formation manager: slot spacing, slot assignment and gap acceptance."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from muacp.planning.formation import (
    Acceptance,
    LaneOccupant,
    Member,
    Neighbour,
    assign_slots,
    gap_is_open,
    headway_margins,
    merge_goal,
    merge_is_open,
    slot_offsets,
    slot_spacing,
    yield_slots,
)

SPACING = (20.0, 2.0, 0.6)  # speed [m/s], standstill gap [m], time gap [s]


def test_slot_spacing_by_hand() -> None:
    # (4.5 + 12) / 2 + 2 + 0.6 * 20 = 8.25 + 14
    assert slot_spacing(4.5, 12.0, 20.0, 2.0, 0.6) == pytest.approx(22.25)
    assert slot_spacing(4.5, 4.5, -1.0, 2.0, 0.6) == pytest.approx(6.5)  # no negative speed


def test_a_truck_platoon_gets_slots_that_fit() -> None:
    lengths = [12.0, 4.5, 12.0, 12.0]
    offsets = slot_offsets(lengths, 12.0, 15.0, 2.0, 0.6)
    centres = np.concatenate([[0.0], -offsets])
    sizes = [12.0, *lengths]
    for k in range(len(lengths)):
        bumper = centres[k] - centres[k + 1] - 0.5 * (sizes[k] + sizes[k + 1])
        assert bumper == pytest.approx(2.0 + 0.6 * 15.0)


@pytest.mark.parametrize("seed", range(5))
def test_slots_follow_the_states_not_the_listing_order(seed: int) -> None:
    """A scrambled start: the FVs listed in random order, each in its own lane; the slots go
    by where they are, front first."""
    rng = np.random.default_rng(seed)
    xs = np.sort(rng.uniform(-60.0, 0.0, 5))[::-1]
    members = [Member(f"fv{k}", float(x), 20.0, 4.5, lane=int(k % 3)) for k, x in enumerate(xs)]
    scrambled = [members[i] for i in rng.permutation(5)]
    order = assign_slots(10.0, 4.5, scrambled, 0, SPACING)
    assert order == tuple(m.id for m in members)


def test_faster_vehicles_are_matched_where_they_will_be() -> None:
    slow = Member("slow", -20.0, 12.0, 4.5, lane=1)
    fast = Member("fast", -22.0, 26.0, 4.5, lane=2)
    assert assign_slots(0.0, 4.5, [slow, fast], 0, SPACING) == ("fast", "slow")


def test_level_with_a_vehicle_in_the_target_lane_the_merging_one_goes_behind() -> None:
    inside = Member("inside", -20.0, 20.0, 4.5, lane=0)
    outside = Member("outside", -20.0, 20.0, 4.5, lane=1)
    for members in itertools.permutations([inside, outside]):
        assert assign_slots(0.0, 4.5, members, 0, SPACING) == ("inside", "outside")


def test_vehicles_in_one_lane_keep_their_order() -> None:
    """The front one of a lane is much faster, so by arrival alone it would go behind the
    one in front of it; they cannot pass in one lane, so the lane order stands."""
    front = Member("front", -15.0, 12.0, 4.5, lane=1)
    back = Member("back", -25.0, 28.0, 4.5, lane=1)
    assert assign_slots(0.0, 4.5, [back, front], 0, SPACING) == ("front", "back")


def test_the_slot_held_is_kept_when_the_states_barely_disagree() -> None:
    a = Member("a", -20.0, 20.0, 4.5, lane=1)
    b = Member("b", -19.0, 20.0, 4.5, lane=2)
    assert assign_slots(0.0, 4.5, [a, b], 0, SPACING) == ("b", "a")
    assert assign_slots(0.0, 4.5, [a, b], 0, SPACING, previous=("a", "b")) == ("a", "b")
    far = Member("b", -12.0, 20.0, 4.5, lane=2)  # 8 m ahead, beyond h: the order changes
    assert assign_slots(0.0, 4.5, [a, far], 0, SPACING, previous=("a", "b")) == ("b", "a")


def _cruise(x0: float, v: float, steps: int = 21, dt: float = 0.05) -> np.ndarray:
    t = np.arange(steps) * dt
    return np.stack([x0 + v * t, np.zeros(steps), np.zeros(steps), np.full(steps, v)], axis=1)


def test_a_merge_waits_for_a_closed_gap_and_goes_when_it_opens() -> None:
    """The ego (20 m/s) beside a car in the target lane 6 m ahead: closed. That car pulls
    away at 25 m/s; once the bumper gap clears margin + s0 + T_a v the gap is open."""
    ego = _cruise(0.0, 20.0)
    need = 0.5 + 2.0 + 0.3 * 20.0  # margin + s0 + T_a v of the ego behind
    opened = None
    for k in range(200):
        t = k * 0.05
        ahead = LaneOccupant(_cruise(6.0 + 25.0 * t, 25.0), 4.5, 0.5)
        if gap_is_open(ego[:, 0] + 20.0 * t, ego[:, 3], 4.5, [ahead], Acceptance(2.0, 0.3)):
            opened = t
            break
    assert opened is not None
    # the gap at the moment it opened (first step of the horizon) is just past the need
    bumper = 6.0 + 5.0 * opened - 4.5
    assert need <= bumper < need + 5.0 * 0.05 + 1e-9


def test_the_gap_must_stay_open_over_the_horizon() -> None:
    """Open now, but the car behind in the target lane closes in at 10 m/s faster."""
    ego = _cruise(0.0, 20.0)
    behind_now_far = LaneOccupant(_cruise(-17.0, 30.0), 4.5, 0.5)  # 12.5 m now, 11.5 needed
    assert not gap_is_open(ego[:, 0], ego[:, 3], 4.5, [behind_now_far], Acceptance(2.0, 0.3))
    assert gap_is_open(ego[:1, 0], ego[:1, 3], 4.5, [behind_now_far], Acceptance(2.0, 0.3))


def test_a_larger_margin_makes_the_acceptance_stricter() -> None:
    """With the link down, the fused detection's lower confidence means a larger margin."""
    ego = _cruise(0.0, 20.0)
    ahead = [LaneOccupant(_cruise(13.5, 20.0), 4.5, 0.5)]  # 9 m bumper gap, need 8.5 m
    assert gap_is_open(ego[:, 0], ego[:, 3], 4.5, ahead, Acceptance(2.0, 0.3))
    unsure = [LaneOccupant(_cruise(13.5, 20.0), 4.5, 1.1)]  # need 9.1 m
    assert not gap_is_open(ego[:, 0], ego[:, 3], 4.5, unsure, Acceptance(2.0, 0.3))


def _at(x0: float, y: float, v: float, steps: int = 21) -> np.ndarray:
    s = _cruise(x0, v, steps)
    s[:, 1] = y
    return s


def test_a_merge_goes_only_into_the_gap_its_slot_says() -> None:
    """The ego (rank 2) beside lane 0 with the rank-1 FV 20 m ahead and the rank-3 FV 20 m
    behind in it: open. Were the rank-1 FV behind the ego, merging would put them out of
    order in one lane: closed, however large the gap."""
    ego_x, ego_v = _cruise(0.0, 20.0)[:, 0], np.full(21, 20.0)
    band = (0.0, 3.7)
    good = [Neighbour(_at(20.0, 1.85, 20.0), 4.5, 1.8, 0.5, 1),
            Neighbour(_at(-20.0, 1.85, 20.0), 4.5, 1.8, 0.5, 3)]  # fmt: skip
    assert merge_is_open(ego_x, ego_v, (4.5, 2), band, good, Acceptance(2.0, 0.3))
    swapped = [Neighbour(_at(-20.0, 1.85, 20.0), 4.5, 1.8, 0.5, 1)]
    assert not merge_is_open(ego_x, ego_v, (4.5, 2), band, swapped, Acceptance(2.0, 0.3))


def test_later_slots_yield_to_earlier_ones() -> None:
    """Two FVs level in lanes 1 and 2, both heading for lane 1's band... the one with the
    later slot counts the other's entering plan; the earlier one ignores the later one's."""
    ego_x, ego_v = _cruise(0.0, 20.0)[:, 0], np.full(21, 20.0)
    entering = _at(1.0, 9.25, 20.0)
    entering[:, 1] = np.linspace(9.25, 5.55, 21)  # its plan crosses into lane 1
    band = (3.7, 7.4)
    earlier = [Neighbour(entering, 4.5, 1.8, 0.5, 1)]
    later = [Neighbour(entering, 4.5, 1.8, 0.5, 3)]
    assert not merge_is_open(ego_x, ego_v, (4.5, 2), band, earlier, Acceptance(2.0, 0.3))
    assert merge_is_open(ego_x, ego_v, (4.5, 2), band, later, Acceptance(2.0, 0.3))
    traffic = [Neighbour(entering, 4.5, 1.8, 0.5, None)]  # not of the fleet: always counts
    assert not merge_is_open(ego_x, ego_v, (4.5, 2), band, traffic, Acceptance(2.0, 0.3))


def test_an_earlier_slot_without_a_plan_counts_on_its_way_to_the_target_lane() -> None:
    """No V2V: the rank-1 FV in lane 0, 1 m ahead of the ego (rank 2, lane 2), is predicted
    along its lane and never enters lane 1's band. Bound for the fleet's target lane 1
    (``bound_for`` from its centre to lane 1's), it counts: the ego does not merge beside
    it. A later slot bound the same way, or a span that stops short of the band, does not."""
    ego_x, ego_v = _cruise(0.0, 20.0)[:, 0], np.full(21, 20.0)
    along_lane = _at(1.0, 1.85, 20.0)
    band = (3.7, 7.4)
    silent = [Neighbour(along_lane, 4.5, 1.8, 0.5, 1)]
    assert merge_is_open(ego_x, ego_v, (4.5, 2), band, silent, Acceptance(2.0, 0.3))
    bound = [Neighbour(along_lane, 4.5, 1.8, 0.5, 1, (1.85, 5.55))]
    assert not merge_is_open(ego_x, ego_v, (4.5, 2), band, bound, Acceptance(2.0, 0.3))
    later = [Neighbour(along_lane, 4.5, 1.8, 0.5, 3, (1.85, 5.55))]
    assert merge_is_open(ego_x, ego_v, (4.5, 2), band, later, Acceptance(2.0, 0.3))
    # its body (half width 0.9 m) stops 0.05 m short of the band: not in the way
    short = [Neighbour(along_lane, 4.5, 1.8, 0.5, 1, (1.85, 3.7 - 0.95))]
    assert merge_is_open(ego_x, ego_v, (4.5, 2), band, short, Acceptance(2.0, 0.3))
    # far enough ahead, the gap is open again: the ego merges behind it
    ahead = [Neighbour(_at(15.0, 1.85, 20.0), 4.5, 1.8, 0.5, 1, (1.85, 5.55))]
    assert merge_is_open(ego_x, ego_v, (4.5, 2), band, ahead, Acceptance(2.0, 0.3))


def test_merge_goal_stops_before_the_first_closed_lane() -> None:
    assert merge_goal(2, 0, lambda lane: True) == 0
    assert merge_goal(2, 0, lambda lane: lane != 0) == 1
    assert merge_goal(2, 0, lambda lane: lane != 1) == 2  # never jumps a closed lane
    assert merge_goal(0, 3, lambda lane: lane < 3) == 2
    assert merge_goal(1, 1, lambda lane: False) == 1


def test_headway_margins_only_ahead_in_the_lane() -> None:
    ref = _cruise(0.0, 20.0)
    ahead = _at(15.0, 0.3, 20.0)  # in the lane (0.3 m lateral offset), ahead
    beside = _at(15.0, 3.7, 20.0)  # next lane
    behind = _at(-15.0, 0.0, 20.0)
    extra = headway_margins(ref, 1.8, np.stack([ahead, beside, behind]), np.full(3, 1.8), 0.3)
    assert extra.shape == (3, 20)
    assert np.allclose(extra[0], 0.3 * 20.0) and np.allclose(extra[1:], 0.0)
    assert headway_margins(ref, 1.8, np.zeros((0, 21, 4)), np.zeros(0), 0.3).shape == (0, 20)


def test_a_vehicle_out_of_sight_keeps_its_slot():
    """The LV loses sight of the FV in slot 2 (hidden behind another): the others are
    matched to the remaining slots and the hidden one keeps slot 2."""
    a = Member("a", -20.0, 20.0, 4.5, lane=1)
    c = Member("c", -60.0, 20.0, 4.5, lane=2)
    order = assign_slots(0.0, 4.5, [c, a], 0, SPACING, previous=("a", "b", "c"))
    assert order == ("a", "b", "c")
    # even where 'c' alone would be matched to slot 2 by position
    near = Member("c", -40.0, 20.0, 4.5, lane=2)
    assert assign_slots(0.0, 4.5, [near, a], 0, SPACING, previous=("a", "b", "c"))[1] == "b"


def test_headway_margins_add_the_distance_to_brake_down_to_a_slower_vehicle() -> None:
    """Ego at 20 m/s now, a car ahead in its lane at 12 m/s, braking b = 4 m/s^2: the
    RSS-style closing term adds (20^2 - 12^2) / (2 * 4) = 32 m to the 0.3 s headway; a
    faster car ahead adds nothing; without ``brake`` the term is off."""
    ref = _cruise(0.0, 20.0)
    slow, fast = _at(15.0, 0.0, 12.0), _at(15.0, 0.0, 25.0)
    extra = headway_margins(ref, 1.8, np.stack([slow, fast]), np.full(2, 1.8), 0.3, 4.0, 20.0)
    assert np.allclose(extra[0], 0.3 * 20.0 + 32.0)
    assert np.allclose(extra[1], 0.3 * 20.0)
    plain = headway_margins(ref, 1.8, np.stack([slow]), np.full(1, 1.8), 0.3)
    assert np.allclose(plain, 0.3 * 20.0)
    # the ego's speed now, not the reference's, sets the term: at 12 m/s it vanishes
    level = headway_margins(ref, 1.8, np.stack([slow]), np.full(1, 1.8), 0.3, 4.0, 12.0)
    assert np.allclose(level, 0.3 * 20.0)


def test_an_fv_that_waited_behind_a_later_slot_takes_that_slot():
    """f1 (slot 1) waits in lane 0 for 3 s, 2 m behind f2 (slot 2), which is in the target
    lane 1: f1 takes slot 2; one that has not waited that long, or that is ahead of f2,
    or whose follower is not in the target lane, keeps its slot."""
    f1 = Member("f1", 48.0, 20.0, 4.5, 0)
    f2 = Member("f2", 50.0, 20.0, 4.5, 1)
    f3 = Member("f3", 20.0, 20.0, 4.5, 1)
    order = ("f1", "f2", "f3")
    assert yield_slots(order, [f1, f2, f3], 1, {"f1": 3.0}, 2.5) == ("f2", "f1", "f3")
    assert yield_slots(order, [f1, f2, f3], 1, {"f1": 2.0}, 2.5) == order
    ahead = Member("f1", 52.0, 20.0, 4.5, 0)
    assert yield_slots(order, [ahead, f2, f3], 1, {"f1": 3.0}, 2.5) == order
    outside = Member("f2", 50.0, 20.0, 4.5, 2)
    assert yield_slots(order, [f1, outside, f3], 1, {"f1": 3.0}, 2.5) == order
    # it goes on down the order while the next one is in the lane ahead of it
    f3_ahead = Member("f3", 49.0, 20.0, 4.5, 1)
    assert yield_slots(order, [f1, f2, f3_ahead], 1, {"f1": 3.0}, 2.5) == ("f2", "f3", "f1")


def test_the_braking_term_applies_to_traffic_not_to_the_fleet() -> None:
    """A car closing from behind at 16 m/s on an ego at 12 m/s, 14 m back: the fixed
    0.4 s time gap leaves room (2 + 0.4 * 16 = 8.4 m), the braking-distance term does not
    ((16^2 - 12^2) / (2 * 4) = 14 m more). A fleet member keeps its own headway and follows
    its plan: only the time gap applies to it."""
    from muacp.planning.formation import Acceptance, LaneOccupant

    steps = np.arange(5) * 0.05
    ego = np.column_stack([12.0 * steps, np.zeros(5), np.zeros(5), np.full(5, 12.0)])
    car = np.column_stack([-14.0 + 16.0 * steps, np.zeros(5), np.zeros(5), np.full(5, 16.0)])
    rss = Acceptance(2.0, 0.4, brake=4.0, headway=0.3)
    traffic = LaneOccupant(car, 4.5, 0.0)
    member = LaneOccupant(car, 4.5, 0.0, cooperative=True)
    assert not gap_is_open(ego[:, 0], ego[:, 3], 4.5, [traffic], rss)
    assert gap_is_open(ego[:, 0], ego[:, 3], 4.5, [member], rss)
    assert gap_is_open(ego[:, 0], ego[:, 3], 4.5, [traffic], Acceptance(2.0, 0.4))
