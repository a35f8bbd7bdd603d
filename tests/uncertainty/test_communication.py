"""V2V links, eq. (18), and max-score late fusion, eq. (newmargin)."""

from __future__ import annotations

import numpy as np
import pytest

from muacp.sensing import Detection, Message
from muacp.uncertainty.communication import BernoulliChannel, advance, max_score_fusion
from muacp.uncertainty.settings import Schedule


def _det(vid, x, rho, source):
    return Detection(vid, np.array([x, 1.85, 0.0, 10.0]), 4.5, 1.8, rho, source)


def test_fusion_takes_the_highest_confidence_box():
    own = (_det("j", 10.0, 0.4, "k"),)
    msgs = (
        Message("l", 4, np.array([0.0, 5.55, 0.0, 10.0]), None, (_det("j", 11.0, 0.9, "l"),)),
        Message("m", 4, np.array([-10.0, 9.25, 0.0, 10.0]), None, (_det("j", 12.0, 0.6, "m"),)),
    )
    fused = max_score_fusion("k", own, msgs, step=5, dt=0.1)
    best = fused["j"].detection
    assert best.source == "l" and best.confidence == pytest.approx(0.9)
    assert best.state[0] == pytest.approx(11.0 + 10.0 * 0.1)  # moved one step ahead
    assert fused["j"].plan is None
    assert {"l", "m"} <= fused.keys()  # senders report themselves with rho = 1
    assert fused["l"].detection.confidence == 1.0


@pytest.mark.parametrize("sigma", [0.0, 0.3, 1.0])
def test_links_are_up_with_probability_sigma(sigma, rng):
    channel = BernoulliChannel(Schedule.constant(sigma))
    msgs = tuple(Message(f"v{i}", 0, np.zeros(4)) for i in range(50))
    delivered = sum(len(channel.deliver("k", msgs, 0.0, rng)) for _ in range(40))
    assert delivered / (50 * 40) == pytest.approx(sigma, abs=0.03)
    assert all(m.sender != "v0" for m in channel.deliver("v0", msgs, 0.0, rng))


def test_schedule_switches_at_its_times():
    s = Schedule(((0.0, 1.0), (2.0, 0.1)))
    assert s.value(0.0) == 1.0 and s.value(1.99) == 1.0 and s.value(2.0) == 0.1
    with pytest.raises(ValueError):
        Schedule(((1.0, 1.0),))


def test_advance_moves_along_heading():
    assert advance(np.array([0.0, 0.0, np.pi / 2, 2.0]), 0.5) == pytest.approx(
        [0.0, 1.0, np.pi / 2, 2.0]
    )


def test_self_report_carries_the_senders_own_size():
    truck = Message("j", 4, np.array([0.0, 1.85, 0.0, 10.0]), None, (), size=(12.0, 2.5))
    fused = max_score_fusion("k", (), (truck,), step=5, dt=0.1)
    det = fused["j"].detection
    assert (det.length, det.width) == (12.0, 2.5) and det.confidence == 1.0


def _reference_fusion(ego, own, messages, step, dt):
    """Eq. (19)-(20) written out: every vehicle's candidates in order (own detection, the
    last of duplicates; then per message the sender's report and its relays), the first
    with the highest confidence kept; vehicles in the order of their first candidate."""
    first = {d.id: d for d in own if d.id != ego}
    cands: dict[str, list] = {vid: [(d.confidence, d)] for vid, d in first.items()}
    plans = {}
    for msg in messages:
        age = (step - msg.step) * dt
        fresh = msg.plan is not None and msg.step == step - 1 and len(msg.plan) > 1
        if fresh:
            plans[msg.sender] = msg.plan
        state = np.array(msg.plan[1], float) if fresh else advance(msg.state, age)
        cands.setdefault(msg.sender, []).append((1.0, msg.self_report(state)))
        for d in msg.detections:
            if d.id != ego:
                moved = Detection(
                    d.id, advance(d.state, age), d.length, d.width, d.confidence, d.source
                )
                cands.setdefault(d.id, []).append((d.confidence, moved))
    out = {}
    for vid, items in cands.items():
        top = max(c for c, _ in items)
        out[vid] = (next(d for c, d in items if c == top), plans.get(vid))
    return out


def _random_round(rng, ego="k"):
    ids = [ego, "a", "b", "c", "d", "e"]
    levels = np.array([0.3, 0.7, 1.0])  # few levels: many ties

    def det(source):
        vid = ids[rng.integers(len(ids))]
        state = rng.normal(size=4)
        return Detection(vid, state, 4.5, 1.8, float(rng.choice(levels)), source)

    own = tuple(det(ego) for _ in range(rng.integers(0, 5)))
    messages = []
    for _ in range(rng.integers(0, 6)):
        sender = ids[1 + rng.integers(len(ids) - 1)]
        sent = 9 if rng.random() < 0.8 else 7  # some stale
        plan = rng.normal(size=(rng.integers(1, 4), 4)) if rng.random() < 0.6 else None
        dets = tuple(det(sender) for _ in range(rng.integers(0, 6)))
        messages.append(Message(sender, sent, rng.normal(size=4), plan, dets))
    return own, tuple(messages)


def test_fusion_equals_the_candidates_written_out():
    """Ties, duplicates, relays of the receiver itself, stale and plan-less messages: the
    fusion gives eq. (19)-(20) written out, box and plan and order."""
    rng = np.random.default_rng(7)
    for _ in range(400):
        own, messages = _random_round(rng)
        want = _reference_fusion("k", own, messages, 10, 0.1)
        got = max_score_fusion("k", own, messages, 10, 0.1)
        assert list(got) == list(want)
        for vid, (det, plan) in want.items():
            track = got[vid]
            assert track.detection.source == det.source
            assert track.detection.confidence == det.confidence
            np.testing.assert_array_equal(track.detection.state, det.state)
            assert (track.plan is None) == (plan is None)
            if plan is not None:
                assert track.plan is plan
