"""Recorded vehicles: replayed along their records, or reactive along their recorded paths."""

from __future__ import annotations

import numpy as np
import pytest

from muacp.config import RecordedVehicle, ReplaySettings
from muacp.simulation.replay import Replay, leader_gap


def _approach(mode: str, steps: int = 120, dt: float = 0.1) -> tuple[float, list[float]]:
    """A recorded car at 15 m/s towards a car stopped 60 m ahead in its lane: its smallest
    bumper gap over the run and its offsets."""
    record = RecordedVehicle(
        "r", tuple((15.0 * k * dt, 1.85 + 0.01 * k, 0.0, 15.0) for k in range(steps)), step=dt
    )
    replay = Replay((record,), ReplaySettings(mode=mode))
    stopped = (np.array([60.0, 1.85, 0.0, 0.0]), 4.5, 1.8)
    gaps, offsets = [], []
    for k in range(steps):
        replay.step(k * dt, dt, {"stopped": stopped})
        z = replay.states((k + 1) * dt)["r"]
        gaps.append(60.0 - float(z[0]) - 4.5)
        offsets.append(float(z[1]) - (1.85 + 0.01 * min(z[0] / (15.0 * dt), steps - 1)))
    return min(gaps), offsets


def test_a_reactive_record_stops_behind_a_stopped_car_a_replay_drives_through():
    reactive_gap, offsets = _approach("reactive")
    replay_gap, _ = _approach("replay")
    assert reactive_gap > 1.0  # the IDM's standstill gap, less what a step overshoots
    assert replay_gap < 0.0  # the record knows nothing of the stopped car
    assert max(abs(o) for o in offsets) < 1e-9  # on the recorded path at its own arc length


def test_a_reactive_record_on_a_free_road_keeps_to_its_record():
    dt = 0.1
    record = RecordedVehicle(
        "r", tuple((20.0 * k * dt, 5.0, 0.0, 20.0) for k in range(50)), step=dt
    )
    replay = Replay((record,), ReplaySettings(mode="reactive"))
    for k in range(40):
        replay.step(k * dt, dt, {})
    z = replay.states(4.0)["r"]
    assert z[0] == pytest.approx(80.0, abs=0.5) and z[3] == pytest.approx(20.0, abs=0.2)


def test_the_leader_is_the_nearest_car_ahead_that_overlaps_laterally():
    z = np.array([0.0, 0.0, 0.0, 10.0])
    others = [
        (np.array([30.0, 0.5, 0.0, 8.0]), 4.0, 1.8),
        (np.array([20.0, 2.5, 0.0, 5.0]), 4.0, 1.8),  # beside, no overlap
        (np.array([-10.0, 0.0, 0.0, 5.0]), 4.0, 1.8),  # behind
    ]
    assert leader_gap(z, (4.0, 1.8), others) == (pytest.approx(26.0), 8.0)
    assert leader_gap(z, (4.0, 1.8), others[1:]) == (None, 0.0)


def test_a_recorded_vehicle_cannot_set_its_desired_speed():
    from muacp.models.driver import DriverSettings

    with pytest.raises(ValueError, match="^driver.desired_speed: "):
        ReplaySettings(mode="reactive", driver=DriverSettings(desired_speed=30.0))
    with pytest.raises(ValueError, match="^mode: must be one of replay, reactive"):
        ReplaySettings(mode="ghost")
