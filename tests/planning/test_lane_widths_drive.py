"""Driving a road of 3.0, 3.5 and 4.0 m lanes: lane changes end on the centre of the target
lane as computed by hand (0 + 3.0 + 3.5 + 4.0 / 2 = 8.5 m), not on a grid of one width."""

from __future__ import annotations

import numpy as np
import pytest

from muacp.experiments.running.run import run_episode
from muacp.scenario import scenario_from_dict

TARGET_CENTRE = 3.0 + 3.5 + 4.0 / 2  # lane 2, by hand [m]


def test_a_lane_change_ends_centred_in_the_target_lane():
    sc = scenario_from_dict(
        {
            "name": "widths",
            "steps": 200,
            "road": {"lanes": 3, "lane_widths": [3.0, 3.5, 4.0]},
            "solver": {"deadline": None},  # the same on a loaded machine
            "vehicles": [
                {"id": "lv", "role": "LV", "lane": 1, "x": 40, "v": 20, "target_lane": 2},
                {"id": "fv", "role": "FV", "lane": 0, "x": 20, "v": 20},
            ],
        }
    )
    episode, metrics = run_episode(sc, "muacp")
    states = episode.states()
    assert states[0, :, 1] == pytest.approx([3.0 + 3.5 / 2, 3.0 / 2])  # started centred
    assert metrics.success and not metrics.collision and metrics.road_departures == 0
    assert metrics.formation_time is not None
    last = states[-20:]  # the last second: both in lane 2, on its centre, along it
    assert np.abs(last[:, :, 1] - TARGET_CENTRE).max() < 0.05
    assert np.abs(last[:, :, 2]).max() < 0.01
