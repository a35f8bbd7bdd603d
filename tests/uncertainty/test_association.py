"""Association of anonymous boxes: ids kept through a pass, swapped when two boxes cross
inside the gate, ghosts never confirmed, tracks coasting then lost, binding to V2V ids,
relayed boxes fused by position; anonymous sensors hide the true ids."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from muacp.models.road import Road
from muacp.models.vehicle import VehicleGeometry
from muacp.sensing import Detection, Message, PerfectPerception
from muacp.uncertainty.association import CONFIRM, MAX_COAST, Associator
from muacp.uncertainty.sensor_failures import FailingPerception
from muacp.uncertainty.settings import SensorFailures

DT = 0.05
EGO = np.array([-50.0, 1.85, 0.0, 20.0])


def _box(x, y, v=20.0, label="?", rho=0.9):
    return Detection(label, np.array([x, y, 0.0, v]), 4.5, 1.8, rho, "ego")


def _labels_by_lane(out):
    return {round(d.state[1], 2): d.id for d in out}


def test_ids_are_kept_through_a_pass():
    """B (lane 1, 25 m/s) passes A (lane 0, 20 m/s); boxes come in a random order."""
    assoc = Associator("ego", DT)
    rng = np.random.default_rng(0)
    seen = []
    for step in range(120):
        a = _box(0.0 + 20.0 * step * DT, 1.85, 20.0)
        b = _box(-20.0 + 25.0 * step * DT, 5.55, 25.0)
        boxes = [a, b] if rng.random() < 0.5 else [b, a]
        out, _ = assoc.step(step, EGO, tuple(boxes))
        if step >= CONFIRM - 1:
            seen.append(_labels_by_lane(out))
    assert len(seen[0]) == 2
    assert all(s == seen[0] for s in seen)  # each lane's car keeps its label throughout


def test_two_boxes_crossing_inside_the_gate_swap_ids():
    """Two boxes with no speed jump past each other laterally (0.4 m -> 0.6 m and back)
    within one step: each track takes the box nearest its prediction, so their labels
    swap, as a real tracker's would."""
    assoc = Associator("ego", DT)
    for step in range(3):
        out, _ = assoc.step(step, EGO, (_box(0.0, 2.0, 0.0), _box(0.0, 3.0, 0.0)))
    before = _labels_by_lane(out)
    out, _ = assoc.step(3, EGO, (_box(0.0, 2.6, 0.0), _box(0.0, 2.4, 0.0)))
    after = _labels_by_lane(out)
    assert after[2.4] == before[2.0] and after[2.6] == before[3.0]  # nearest wins
    # the true identities were: the box at 2.0 moved to 2.6, so its label went to the other car
    out, _ = assoc.step(4, EGO, (_box(0.0, 3.2, 0.0), _box(0.0, 1.8, 0.0)))
    final = _labels_by_lane(out)
    assert final[1.8] == before[2.0]  # the car now at 1.8 started at 3.0: a swap


def test_ghosts_are_not_confirmed_and_lost_tracks_coast_then_drop():
    assoc = Associator("ego", DT)
    out, _ = assoc.step(0, EGO, (_box(0.0, 1.85), _box(30.0, 9.0)))
    assert out == ()  # nothing confirmed on the first sighting
    out, _ = assoc.step(1, EGO, (_box(1.0, 1.85),))  # the ghost at 30 m is gone
    assert len(out) == 1
    label = out[0].id
    for k in range(1, MAX_COAST + 1):  # unseen: coasting on its prediction
        out, _ = assoc.step(1 + k, EGO, ())
        assert [d.id for d in out] == [label]
        assert out[0].state[0] == pytest.approx(1.0 + 20.0 * k * DT)
        assert out[0].confidence == pytest.approx(0.9 * 0.8**k)
    out, _ = assoc.step(2 + MAX_COAST, EGO, ())
    assert out == ()  # lost


def test_v2v_binds_tracks_to_real_ids_and_relayed_boxes_fuse_by_position():
    assoc = Associator("ego", DT)
    plan = np.array([[9.0, 1.85, 0.0, 20.0], [10.0, 1.85, 0.0, 20.0], [11.0, 1.85, 0.0, 20.0]])
    assoc.step(0, EGO, (_box(9.0, 1.85), _box(40.0, 5.55)))
    # fv1 (at 10 m) broadcasts; it relays a box of the car at 40 m, one of the ego, and one
    # of a car the ego does not see
    relayed = (
        _box(39.0, 5.55, label="d0"),
        _box(EGO[0] - 1.0, EGO[1], label="d1"),
        _box(80.0, 9.25, label="d2"),
    )
    msg = Message("fv1", 0, plan[0], plan, relayed)
    out, msgs = assoc.step(1, EGO, (_box(40.0 + 1.0, 5.55), _box(10.0, 1.85)), (msg,))
    labels = {d.id for d in out}
    assert "fv1" in labels and any(x.startswith("#") for x in labels)
    other = next(d.id for d in out if d.id != "fv1")
    assert [d.id for d in msgs[0].detections] == [other, "fv1/d2"]  # the ego's box dropped


def test_an_anonymous_sensor_reports_no_true_ids():
    truth = {
        "ego": EGO,
        "lv": np.array([-30.0, 1.85, 0.0, 20.0]),
        "h1": np.array([-35.0, 5.55, 0.0, 20.0]),
    }
    geometry = {k: VehicleGeometry() for k in truth}
    sensor = FailingPerception(
        PerfectPerception(), SensorFailures(anonymous=True), 60.0, Road(lanes=3)
    )
    rng = np.random.default_rng(0)
    orders = set()
    for _ in range(20):
        dets = sensor.detect("ego", truth, geometry, rng)
        assert sorted(d.id for d in dets) == ["d0", "d1"]
        orders.add(tuple(round(d.state[0]) for d in dets))
    assert len(orders) == 2  # the labels say nothing about who is who


def test_anonymous_episode_binds_the_fleet_and_keeps_humans_anonymous():
    from tests.helpers import make_scenario

    from muacp.config import TrafficSettings
    from muacp.experiments.running.run import run_episode
    from muacp.uncertainty.settings import PerceptionSettings

    sc = make_scenario(
        [
            {"id": "lv", "role": "LV", "lane": 0, "x": 30.0, "v": 15.0},
            {"id": "fv", "role": "FV", "lane": 1, "x": 15.0, "v": 15.0},
            {"id": "h1", "role": "HV", "lane": 2, "x": 22.0, "v": 15.0},
        ],
        steps=20,
        traffic=TrafficSettings(),
    )
    sc = replace(sc, perception=PerceptionSettings(failures=SensorFailures(anonymous=True)))
    episode, metrics = run_episode(sc, "muacp")
    assert not metrics.collision
    last = episode.records[-1].vehicles
    fv = next(v for v in last if v.id == "fv")
    assert "lv" in fv.output.margins  # bound to the LV's real id through V2V
    assert "h1" not in fv.output.margins and any(k.startswith("#") for k in fv.output.margins)
