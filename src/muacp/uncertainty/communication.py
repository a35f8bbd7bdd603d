"""V2V communication, eq. (18), and max-score late fusion, eq. (19)-(20) and (newmargin).

Every step each directed link ``l -> k`` is up (``I_kl,t = 1``) with probability
``sigma_t``, independently; ``I_kk = 1``. A message carries its sender's state, last plan and
detections; a lost link loses all three for that step.

Max-score fusion at vehicle ``k``: for every other vehicle ``j`` the box used is the one with
the highest ``I_kl rho_lj`` over the sources ``l``: ``k``'s own detection, the detections of
``j`` received from other vehicles, and ``j``'s own report of its state (``rho_jj = 1``, the
vehicle knows where it is). The margin then is ``d_min + (1 - rho_fused) d_max``.
Received boxes are one step old and are moved one step ahead at constant velocity.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from muacp.sensing import Channel, Detection, Message
from muacp.uncertainty.settings import Schedule


class BernoulliChannel(Channel):
    """Each directed link is up with probability ``sigma_t`` at every step."""

    def __init__(self, sigma: Schedule) -> None:
        self.sigma = sigma

    def deliver(
        self, receiver: str, messages: tuple[Message, ...], time: float, rng: np.random.Generator
    ) -> tuple[Message, ...]:
        p = self.sigma.value(time)
        others = [m for m in messages if m.sender != receiver]
        up = rng.random(len(others)) < p
        return tuple(m for m, ok in zip(others, up, strict=True) if ok)


def advance(state: np.ndarray, dt: float) -> np.ndarray:
    """A state moved ``dt`` ahead at constant velocity and heading."""
    out = np.array(state, dtype=float)
    out[0] += out[3] * np.cos(out[2]) * dt
    out[1] += out[3] * np.sin(out[2]) * dt
    return out


@dataclass(frozen=True)
class FusedTrack:
    """What vehicle ``k`` uses for vehicle ``j`` this step.

    :param detection: the max-score box (state now, size, fused confidence, its source)
    :param plan: ``j``'s broadcast plan when the link ``j -> k`` was up, else None
    :param plan_age: steps since ``plan`` was sent (1: fresh, sent last step; more: a
        remembered plan, :class:`muacp.planning.world.PlanMemory`; 0: no plan)
    """

    detection: Detection
    plan: np.ndarray | None
    plan_age: int = 0


def max_score_fusion(
    ego: str,
    own: tuple[Detection, ...],
    messages: tuple[Message, ...],
    step: int,
    dt: float,
) -> dict[str, FusedTrack]:
    """Fuse ``ego``'s detections with the received ones (max ``I_kl rho_lj``).

    :param own: ``ego``'s own detections this step
    :param messages: the messages delivered this step (sent at ``step - 1``)
    """
    best: dict[str, Detection] = {d.id: d for d in own if d.id != ego}
    plans: dict[str, np.ndarray] = {}
    for msg in messages:
        age = (step - msg.step) * dt
        if msg.plan is not None and msg.step == step - 1 and len(msg.plan) > 1:
            plans[msg.sender] = msg.plan
            own_state = np.array(msg.plan[1], dtype=float)
        else:
            own_state = advance(msg.state, age)
        report = msg.self_report(own_state)
        held = best.get(report.id)
        if held is None or report.confidence > held.confidence:
            best[report.id] = report
        for d in msg.detections:  # moved to the present only when it wins
            held = best.get(d.id)
            if (held is None or d.confidence > held.confidence) and d.id != ego:
                best[d.id] = replace(d, state=advance(d.state, age))
    return {
        vid: FusedTrack(det, plans.get(vid), 1 if vid in plans else 0) for vid, det in best.items()
    }
