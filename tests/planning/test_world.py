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
