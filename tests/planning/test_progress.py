"""Crowded starts form, and in time: closed-loop episodes on starts that are not bundled
(the LV in an inner lane of four with eight AVs; a slow LV with faster FVs behind it; ten
fast AVs on five lanes)."""

from __future__ import annotations

import pytest

from muacp.experiments.running.run import run_episode
from muacp.scenario import scenario_from_dict


def _start(name: str, lanes: int, vehicles: list[dict], steps: int = 400) -> dict:
    return {
        "name": name,
        "dt": 0.05,
        "steps": steps,
        "seed": 0,
        "road": {"lanes": lanes, "lane_width": 3.7},
        "start_jitter": {"x": 2.0, "v": 1.0},
        "vehicles": vehicles,
    }


FOUR_LANES = _start(
    "four_lanes_lv_in_lane_1",
    4,
    [
        {"id": "lv", "role": "LV", "lane": 1, "x": 120.0, "v": 22.0},
        {"id": "a", "role": "FV", "lane": 0, "x": 116.0, "v": 22.0},
        {"id": "b", "role": "FV", "lane": 2, "x": 112.0, "v": 22.0},
        {"id": "c", "role": "FV", "lane": 3, "x": 104.0, "v": 22.0},
        {"id": "d", "role": "FV", "lane": 1, "x": 92.0, "v": 22.0},
        {"id": "e", "role": "FV", "lane": 0, "x": 88.0, "v": 22.0},
        {"id": "f", "role": "FV", "lane": 2, "x": 80.0, "v": 22.0},
        {"id": "g", "role": "FV", "lane": 3, "x": 70.0, "v": 22.0},
    ],
)
"""Eight AVs on four lanes, the LV in lane 1 (inner): FVs merge from below (lane 0) and
from one and two lanes above, most of them level with another AV."""

SLOW_LV = _start(
    "slow_lv_in_the_middle",
    3,
    [
        {"id": "lv", "role": "LV", "lane": 1, "x": 60.0, "v": 7.0},
        {"id": "a", "role": "FV", "lane": 0, "x": 45.0, "v": 16.0},
        {"id": "b", "role": "FV", "lane": 2, "x": 38.0, "v": 16.0},
        {"id": "c", "role": "FV", "lane": 1, "x": 20.0, "v": 16.0},
        {"id": "d", "role": "FV", "lane": 0, "x": 10.0, "v": 16.0},
    ],
)
"""A slow LV (7 m/s) in the middle lane; four FVs come up from behind at 16 m/s, in both
outer lanes and behind it in its own."""


FIVE_LANES = _start(
    "five_lanes_fast",
    5,
    [
        {"id": "lv", "role": "LV", "lane": 2, "x": 150.0, "v": 28.0},
        {"id": "a", "role": "FV", "lane": 1, "x": 148.0, "v": 28.0},
        {"id": "b", "role": "FV", "lane": 3, "x": 146.0, "v": 28.0},
        {"id": "c", "role": "FV", "lane": 0, "x": 140.0, "v": 28.0},
        {"id": "d", "role": "FV", "lane": 4, "x": 136.0, "v": 28.0},
        {"id": "e", "role": "FV", "lane": 2, "x": 126.0, "v": 28.0},
        {"id": "f", "role": "FV", "lane": 1, "x": 120.0, "v": 28.0},
        {"id": "g", "role": "FV", "lane": 3, "x": 112.0, "v": 28.0},
        {"id": "h", "role": "FV", "lane": 4, "x": 104.0, "v": 28.0},
        {"id": "i", "role": "FV", "lane": 0, "x": 98.0, "v": 28.0},
    ],
)
"""Ten AVs at 28 m/s on five lanes, the LV in the middle one, the FVs packed within 52 m
of it on every lane: two of them must cross two lanes."""


def _run(definition: dict, seed: int):
    _, metrics = run_episode(scenario_from_dict(definition), "muacp", seed=seed)
    return metrics


def _safe(m) -> None:
    assert not m.collision and m.road_departures == 0 and m.line_crossings == 0


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2])
def test_eight_avs_on_four_lanes_with_the_lv_inside_form_within_10_s(seed):
    """About 8.5 and 7.9 s, against lower bounds of 6.9 and 6.8 s."""
    m = _run(FOUR_LANES, seed)
    _safe(m)
    assert m.success, m.failure_reasons
    assert m.formation_time is not None and m.formation_time <= 10.0
    assert m.formation_bound is not None and m.formation_time >= m.formation_bound


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2])
def test_a_slow_lv_with_faster_fvs_behind_forms(seed):
    """About 10.9 s (bound 6.7-6.9 s): the FVs brake from 16 m/s past their slots, fall
    back, then change lanes at 7 m/s."""
    m = _run(SLOW_LV, seed)
    _safe(m)
    assert m.success, m.failure_reasons
    assert m.formation_bound is not None and m.formation_time >= m.formation_bound
    assert m.formation_time is not None and m.formation_time <= 12.5 and m.deadlock is None


@pytest.mark.slow
def test_ten_fast_avs_on_five_lanes_form_within_12_s():
    """About 10 s, against a lower bound of 8.3 s."""
    m = _run(FIVE_LANES, 1)
    _safe(m)
    assert m.success, m.failure_reasons
    assert m.formation_bound is not None and m.formation_time >= m.formation_bound
    assert m.formation_time is not None and m.formation_time <= 12.0
