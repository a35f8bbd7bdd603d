"""What each method knows of its neighbours: the methods of Table I differ only here.

* ``muacp``: V2V plans when the link delivered them, max-score late fusion of its own and
  received detections and the senders' self-reports (:mod:`muacp.uncertainty.communication`),
  margins from the fused confidence, eq. (newmargin), and the motion regularizer;
* ``tcm``, traditional cooperative MPC: V2V plans when delivered, its own detections taken as
  exact otherwise, fixed margin ``d_min``, no fusion, no regularizer;
* ``sem``, single ego MPC: no V2V at all, its own detections at constant velocity, fixed
  margin ``d_min``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from muacp.planning.interface import PlannerInput
from muacp.uncertainty.communication import FusedTrack, max_score_fusion


@dataclass(frozen=True)
class MethodProfile:
    """Which uncertainty-aware parts a method uses.

    :param name: the method's name
    :param cooperative: uses V2V messages (neighbours' plans, the LV's plan)
    :param fusion: max-score late fusion of received detections and self-reports
    :param confidence_margin: margins ``d_min + (1 - rho) d_max``, else ``d_min``
    :param motion_regularizer: the rain regularizer ``alpha_t ||z_hat - z||^2``
    """

    name: str
    cooperative: bool
    fusion: bool
    confidence_margin: bool
    motion_regularizer: bool


PROFILES = {
    "muacp": MethodProfile("muacp", True, True, True, True),
    "tcm": MethodProfile("tcm", True, False, False, False),
    "sem": MethodProfile("sem", False, False, False, False),
}
"""The methods ``--method`` takes."""


def world_view(
    profile: MethodProfile, ego: str, inp: PlannerInput, dt: float
) -> dict[str, FusedTrack]:
    """The box (and plan, when known) the method uses for every other vehicle."""
    own = tuple(d for d in inp.detections if d.id != ego)
    if not profile.cooperative:
        return {d.id: FusedTrack(d, None) for d in own}
    fresh = tuple(m for m in inp.messages if m.step == inp.step - 1)
    if profile.fusion:
        return max_score_fusion(ego, own, fresh, inp.step, dt)
    plans = {m.sender: m for m in fresh if m.plan is not None and len(m.plan) > 1}
    view = {d.id: FusedTrack(d, plans[d.id].plan if d.id in plans else None) for d in own}
    for sender, msg in plans.items():  # heard but not seen: known from its plan alone
        if sender not in view:
            det = msg.self_report(np.array(msg.plan[1], dtype=float))
            view[sender] = FusedTrack(det, msg.plan)
    return view
