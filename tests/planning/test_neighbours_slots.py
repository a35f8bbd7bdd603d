"""Which neighbours win the MPC's OBCA slots: the nearest now, or (``planner.slot_rank:
approach``) those the ego's path comes closest to, so that a stopped car ahead wins a slot
before the cars level with the ego in the next lanes."""

from __future__ import annotations

import numpy as np
import pytest

from muacp.planning.neighbours import Neighbours, SlotAssigner, closest_approach
from muacp.scenario import ScenarioError, load_scenario
from muacp.sensing import Detection

N, DT = 30, 0.05


def _moving(x, y, v):
    """A prediction ``(N+1, 4)`` at constant speed ``v`` along ``x`` from ``(x, y)``."""
    t = np.arange(N + 1) * DT
    return np.column_stack([x + v * t, np.full(N + 1, y), np.zeros(N + 1), np.full(N + 1, v)])


def _scene():
    """The ego at 6 m/s in lane 1 (y = 5.55); a stopped car 11 m ahead of it; two cars level
    with it in the next lanes (3.7 m beside, at its speed) and one just behind."""
    preds = {
        "stopped": _moving(11.0, 5.55, 0.0),
        "left": _moving(1.0, 9.25, 6.0),
        "right": _moving(-1.0, 1.85, 6.0),
        "behind": _moving(-8.0, 5.55, 6.0),
    }
    dets = tuple(Detection(k, p[0], 4.5, 1.8, 1.0, "v2v") for k, p in preds.items())
    predictions = np.array(list(preds.values()))
    nbrs = Neighbours(dets, predictions, np.full((len(dets), N), 0.5), None)
    return nbrs, _moving(0.0, 5.55, 6.0)


def test_closest_approach_by_hand():
    nbrs, path = _scene()
    gaps = closest_approach(path, nbrs.predictions)
    # the ego covers 6 m/s * 1.5 s = 9 m of the stopped car's 11 m: 2 m at the last step;
    # the others keep their distance
    assert gaps == pytest.approx([2.0, np.hypot(1.0, 3.7), np.hypot(1.0, 3.7), 8.0])


def test_approach_gives_the_stopped_car_ahead_a_slot_the_nearest_rule_does_not():
    nbrs, path = _scene()
    ego = path[0]
    nearest = SlotAssigner(2, 60.0).fill(ego, path[0], nbrs, N, path)
    approach = SlotAssigner(2, 60.0, "approach").fill(ego, path[0], nbrs, N, path)
    step = 6.0 * DT  # slot poses start at step 1
    held = sorted(nearest.poses[:, 0, 0].round(2))
    assert held == [round(-1.0 + step, 2), round(1.0 + step, 2)]  # the two level cars
    assert 11.0 in approach.poses[:, 0, 0].round(2)  # the stopped car ahead


def test_an_unknown_slot_rank_is_one_line():
    with pytest.raises(ScenarioError, match=r"^planner\.slot_rank: must be one of distance, "):
        load_scenario("lane_change_3", {"planner.slot_rank": "closest"})
