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
