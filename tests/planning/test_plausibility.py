"""The receiver's plausibility check on V2V messages: NaN and physically
impossible messages are rejected and counted, consistent ones accepted."""

from __future__ import annotations

import logging

import numpy as np
import pytest

from muacp.models.limits import Limits
from muacp.planning.interface import PlannerInput
from muacp.planning.world import MessageScreen, implausible
from muacp.sensing import Detection, Message

DT = 0.05
LIMITS = Limits()  # v_max 30 m/s, a in [-4, 4] m/s^2


def msg(step, x, v=15.0, sender="b", plan=None, detections=()):
    return Message(sender, step, np.array([x, 1.85, 0.0, v]), plan, detections)


def test_finite_consistent_messages_are_plausible():
    assert implausible(msg(0, 0.0), None, LIMITS, DT) is None
    assert implausible(msg(1, 0.75), msg(0, 0.0), LIMITS, DT) is None  # 15 m/s for 0.05 s
    # after a second of silence the sender may be 15 m (and 2 m/s^2 of braking) away
    assert implausible(msg(20, 15.0, v=13.0), msg(0, 0.0), LIMITS, DT) is None


@pytest.mark.parametrize(
    "bad",
    [
        msg(1, np.nan),
        msg(1, 0.75, v=np.inf),
        msg(1, 0.75, plan=np.full((3, 4), np.nan)),
        msg(1, 0.75, detections=(Detection("c", np.array([1.0, np.nan, 0.0, 1.0]), 4.5, 1.8),)),
    ],
)
def test_anything_not_finite_is_rejected(bad):
    assert implausible(bad, msg(0, 0.0), LIMITS, DT) == "not finite"
    assert implausible(bad, None, LIMITS, DT) == "not finite"


def test_finiteness_is_worked_out_once_per_message(monkeypatch):
    good = msg(1, 0.75, detections=(Detection("c", np.array([1.0, 2.0, 0.0, 1.0]), 4.5, 1.8),))
    calls = []
    real = np.isfinite
    monkeypatch.setattr(np, "isfinite", lambda a: calls.append(a.size) or real(a))
    for _ in range(5):  # five receivers screen the same broadcast
        assert good.all_finite
    assert calls == [8]  # one test over its state and the detection it relays
    # a corrupting fault makes a new message (dataclasses.replace): judged afresh
    from dataclasses import replace

    bad = replace(good, state=np.full(4, np.nan))
    assert not bad.all_finite and good.all_finite and len(calls) == 2


def test_impossible_speeds_and_jumps_are_rejected():
    assert "speed" in implausible(msg(1, 0.75, v=45.0), msg(0, 0.0), LIMITS, DT)
    assert "speed" in implausible(msg(1, 0.75, v=-3.0), None, LIMITS, DT)
    # 30 m/s at most for 0.05 s, 1 m of slack: 2.5 m is too far, 2.0 m is not
    assert "moved" in implausible(msg(1, 2.5, v=15.0), msg(0, 0.0), LIMITS, DT)
    assert implausible(msg(1, 1.7, v=15.0), msg(0, 0.0), LIMITS, DT) is None
    # the distance is Euclidean: 15 m/s for 0.05 s, 4 m/s^2, 1 m of slack reach 1.755 m,
    # so (1.2, 1.6) m away (2.0 m) is too far and (0.9, 1.2) m (1.5 m) is not
    moved = Message("b", 1, np.array([1.2, 1.85 + 1.6, 0.0, 15.0]))
    assert "moved 2 m" in implausible(moved, msg(0, 0.0), LIMITS, DT)
    near = Message("b", 1, np.array([0.9, 1.85 + 1.2, 0.0, 15.0]))
    assert implausible(near, msg(0, 0.0), LIMITS, DT) is None
    # a 3 m/s speed change in 0.05 s needs 60 m/s^2
    assert "speed changed" in implausible(msg(1, 0.75, v=18.0), msg(0, 0.0), LIMITS, DT)


def screen_steps(screen, steps):
    """Screen one message per step; the refused senders of each."""
    out = []
    for m in steps:
        inp = PlannerInput(m.step + 1, np.zeros(4), np.zeros(2), messages=(m,))
        kept, refused = screen.screen(inp)
        assert len(kept.messages) + len(refused) == 1
        out.append(refused)
    return out


def test_the_screen_counts_rejections_and_logs_them(caplog):
    screen = MessageScreen("a", LIMITS, DT)
    steps = [msg(t, 0.75 * t) for t in range(6)]
    steps[2] = msg(2, np.nan)
    steps[4] = msg(4, 0.75 * 4 + 20.0)  # a 20 m jump
    with caplog.at_level(logging.DEBUG, logger="muacp.planning.world"):
        refused = screen_steps(screen, steps)
    assert refused == [(), (), ("b",), (), ("b",), ()]
    assert len(caplog.records) == 2 and "not finite" in caplog.records[0].getMessage()
    assert "moved" in caplog.records[1].getMessage()


def test_a_bad_first_message_does_not_lock_its_sender_out():
    """The first message has nothing to be checked against; when it was a jump, the next
    true one is refused, and the one after, agreeing with it, accepted."""
    screen = MessageScreen("a", LIMITS, DT)
    steps = [msg(0, 20.0)] + [msg(t, 0.75 * t) for t in range(1, 5)]
    assert screen_steps(screen, steps) == [(), ("b",), (), (), ()]


def test_messages_are_checked_at_their_own_age():
    """A late message (sent at step 2, arriving after one sent at 5) is checked against the
    elapsed time between the two send steps, and does not replace the newer one."""
    screen = MessageScreen("a", LIMITS, DT)
    steps = [msg(5, 3.75), msg(2, 1.5), msg(6, 4.5)]
    assert screen_steps(screen, steps) == [(), (), ()]
    late = msg(2, 3.75 + 5.0)  # three steps (0.15 s) earlier but 5 m ahead
    assert screen_steps(screen, [late]) == [("b",)]
