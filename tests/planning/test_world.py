"""What each method knows of its neighbours (Table I): world views, fusion profiles and the
margins of eq. (21) / (newmargin) they give."""

from __future__ import annotations

import numpy as np
import pytest

from muacp.planning.interface import PlannerInput
from muacp.planning.neighbours import safety_margin
from muacp.planning.world import PROFILES, world_view
from muacp.sensing import Detection, Message
from muacp.uncertainty.communication import max_score_fusion


def _det(vid, x, rho, source):
    return Detection(vid, np.array([x, 1.85, 0.0, 10.0]), 4.5, 1.8, rho, source)


def test_lost_links_give_no_boxes_and_no_plans():
    own = (_det("j", 10.0, 0.4, "k"),)
    fused = max_score_fusion("k", own, (), step=5, dt=0.1)
    assert fused["j"].detection.confidence == pytest.approx(0.4) and fused["j"].plan is None
    margin = safety_margin(fused["j"].detection.confidence, 0.5, 2.0)
    assert margin == pytest.approx(0.5 + 0.6 * 2.0)


def test_self_report_with_plan_wins_and_gives_d_min():
    plan = np.array([[9.0, 1.85, 0.0, 10.0], [10.0, 1.85, 0.0, 10.0], [11.0, 1.85, 0.0, 10.0]])
    own = (_det("j", 10.5, 0.7, "k"),)
    msg = Message("j", 4, plan[0], plan, ())
    fused = max_score_fusion("k", own, (msg,), step=5, dt=0.1)
    assert fused["j"].plan is plan
    assert fused["j"].detection.state == pytest.approx(plan[1])
    assert safety_margin(fused["j"].detection.confidence, 0.5, 2.0) == pytest.approx(0.5)


def test_methods_see_the_world_differently():
    plan = np.array([[9.0, 1.85, 0.0, 10.0], [10.0, 1.85, 0.0, 10.0]])
    inp = PlannerInput(
        5,
        np.zeros(4),
        np.zeros(2),
        (_det("j", 10.5, 0.7, "k"),),
        (Message("j", 4, plan[0], plan, ()),),
    )
    muacp = world_view(PROFILES["muacp"], "k", inp, 0.1)["j"]
    tcm = world_view(PROFILES["tcm"], "k", inp, 0.1)["j"]
    sem = world_view(PROFILES["sem"], "k", inp, 0.1)["j"]
    assert muacp.plan is not None and muacp.detection.confidence == 1.0
    assert tcm.plan is not None and tcm.detection.confidence == pytest.approx(0.7)
    assert sem.plan is None and sem.detection.state[0] == pytest.approx(10.5)


def _plan_from(step: int, x0: float, rows: int = 21, v: float = 10.0, dt: float = 0.1):
    t = np.arange(rows) * dt
    return np.stack([x0 + v * t, np.full(rows, 1.85), np.zeros(rows), np.full(rows, v)], 1)


def test_a_lost_message_leaves_the_last_plan_read_at_its_age():
    """j's plan sent at step 4 arrives at step 5; at steps 6 and 7 the link is down: the
    track keeps that plan, read so that its row for the current step comes first after the
    one-step shift of :func:`predict_tracks`; past ``plan_memory`` steps it is forgotten."""
    from muacp.planning.neighbours import predict_tracks
    from muacp.planning.world import PlanMemory

    plan = _plan_from(4, 9.0)
    msg = Message("j", 4, plan[0], plan, ())
    memory = PlanMemory(steps=2)
    box = (_det("j", 30.0, 0.7, "k"),)  # a noisy box far from where j is
    heard = PlannerInput(5, np.zeros(4), np.zeros(2), box, (msg,))
    fresh = memory.recall(world_view(PROFILES["tcm"], "k", heard, 0.1), heard)
    assert fresh["j"].plan is plan  # fresh: untouched
    for step in (6, 7):
        lost = PlannerInput(step, np.zeros(4), np.zeros(2), box, ())
        view = memory.recall(world_view(PROFILES["tcm"], "k", lost, 0.1), lost)
        predicted = predict_tracks([view["j"]], 3, 0.1)[0]
        assert predicted[0] == pytest.approx(plan[step - 4])  # j's planned state now
        assert predicted[3] == pytest.approx(plan[step - 4 + 3])
        assert view["j"].detection.state[0] == pytest.approx(30.0)  # the box is kept
    late = PlannerInput(8, np.zeros(4), np.zeros(2), box, ())
    assert memory.recall(world_view(PROFILES["tcm"], "k", late, 0.1), late)["j"].plan is None
    off = PlanMemory(steps=0)
    off.recall({}, heard)
    lost = PlannerInput(6, np.zeros(4), np.zeros(2), box, ())
    assert off.recall(world_view(PROFILES["tcm"], "k", lost, 0.1), lost)["j"].plan is None


def test_the_margin_follows_the_source_of_the_prediction():
    """A remembered plan's margin comes from its age, not from the noisy box beside it; a
    neighbour known from perception alone keeps its box's confidence; the literal reading
    takes the box's confidence for all."""
    from muacp.planning.neighbours import margin_confidence, plan_confidence
    from muacp.planning.world import PlanMemory

    # plan_memory 10: age 1 (fresh) 1, age 2 1 - 1/11, age 11 (the oldest kept) 1/11
    assert plan_confidence(np.array([1, 2, 11]), 10) == pytest.approx([1.0, 10 / 11, 1 / 11])
    plan = _plan_from(4, 9.0)
    memory = PlanMemory(steps=10)
    box = (_det("j", 30.0, 0.7, "k"), _det("p", 50.0, 0.4, "k"))
    heard = PlannerInput(5, np.zeros(4), np.zeros(2), box, (Message("j", 4, plan[0], plan, ()),))
    fresh = memory.recall(world_view(PROFILES["muacp"], "k", heard, 0.1), heard)
    assert fresh["j"].plan_age == 1 and fresh["p"].plan_age == 0
    lost = PlannerInput(7, np.zeros(4), np.zeros(2), box, ())
    view = memory.recall(world_view(PROFILES["muacp"], "k", lost, 0.1), lost)
    assert view["j"].plan_age == 3 and view["j"].detection.confidence == pytest.approx(0.7)
    rho = [t.detection.confidence for t in view.values()]
    ages = [t.plan_age for t in view.values()]
    by_source = margin_confidence(np.array(rho), np.array(ages), 10, "prediction")
    assert by_source == pytest.approx([1 - 2 / 11, 0.4])
    literal = margin_confidence(np.array(rho), np.array(ages), 10, "confidence")
    assert literal == pytest.approx([0.7, 0.4])
    margins = safety_margin(by_source, 0.5, 2.0)
    assert margins == pytest.approx([0.5 + 2 / 11 * 2.0, 0.5 + 0.6 * 2.0])
