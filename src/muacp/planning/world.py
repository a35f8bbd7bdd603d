"""What each method knows of its neighbours: the methods of Table I differ only here.

* ``muacp``: V2V plans when the link delivered them, max-score late fusion of its own and
  received detections and the senders' self-reports (:mod:`muacp.uncertainty.communication`),
  margins from the fused confidence, eq. (newmargin), and the motion regularizer;
* ``tcm``, traditional cooperative MPC: V2V plans when delivered, its own detections taken as
  exact otherwise, fixed margin ``d_min``, no fusion, no regularizer;
* ``sem``, single ego MPC: no V2V at all, its own detections at constant velocity, fixed
  margin ``d_min``;
* ``cov`` (not in the paper): MUACP's cooperative, fused world view passed through a
  constant-velocity Kalman filter per target (:mod:`muacp.uncertainty.tracking`, needs
  ``muacp[tracking]``), which also keeps a target it lost predicted for a while, and the
  chance-constraint margin ``d_min + k sigma`` of :func:`muacp.planning.neighbours.
  covariance_margin` instead of eq. (21); the motion regularizer as MUACP's.

Every method's planner screens what it receives first (:class:`MessageScreen`): a message
that cannot be true (:func:`implausible`: not finite, beyond the speed limits, or farther or
faster than its sender could have got since its last message) is dropped and counted.
"""

from __future__ import annotations

import logging
import math
from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from muacp.models.limits import Limits
from muacp.planning.interface import PlannerInput
from muacp.planning.profiles import PROFILES as PROFILES  # re-exported
from muacp.planning.profiles import MethodProfile
from muacp.sensing import Message
from muacp.uncertainty.communication import FusedTrack, max_score_fusion

if TYPE_CHECKING:  # filterpy is an extra: the tracker is imported where it is built
    from muacp.uncertainty.tracking import Tracker

LOG = logging.getLogger(__name__)
SPEED_TOLERANCE = 1.0
"""How far a reported speed may lie outside ``[0, v_max]`` and still be believed [m/s]."""
JUMP_TOLERANCE = 1.0
"""Slack of the reach and speed-change bounds between two messages of one sender [m, m/s]."""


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
    view = {
        d.id: FusedTrack(d, plans[d.id].plan, 1) if d.id in plans else FusedTrack(d, None)
        for d in own
    }
    for sender, msg in plans.items():  # heard but not seen: known from its plan alone
        if sender not in view:
            det = msg.self_report(np.array(msg.plan[1], dtype=float))
            view[sender] = FusedTrack(det, msg.plan, 1)
    return view


def tracked_view(
    view: dict[str, FusedTrack], tracker: Tracker, step: int
) -> tuple[dict[str, FusedTrack], dict[str, np.ndarray]]:
    """The world view through ``tracker``: every tracked target's filtered box (with its
    fresh plan when the view has one), targets lost for up to ``max_coast`` steps included,
    and each one's ``(2, 2)`` position covariance [m^2]."""
    tracks = tracker.step(step, {vid: track.detection for vid, track in view.items()})
    out = {
        vid: FusedTrack(track.detection(), view[vid].plan, view[vid].plan_age)
        if vid in view
        else FusedTrack(track.detection(), None)
        for vid, track in tracks.items()
    }
    return out, {vid: track.position_cov for vid, track in tracks.items()}


class PlanMemory:
    """The last plan heard from each sender, so that a lost message does not turn a
    cooperative neighbour into a noisy box at constant velocity (SPEC 4: the V2V outage of
    eq. 18-19 drops messages; what arrived before is still known).

    A plan sent at step ``s`` predicts its sender at step ``t`` by its row ``t - s``; it is
    used up to ``steps`` steps after the last message, while it still has rows left."""

    def __init__(self, steps: int) -> None:
        self.steps = steps
        self._heard: dict[str, Message] = {}

    def recall(self, view: dict[str, FusedTrack], inp: PlannerInput) -> dict[str, FusedTrack]:
        """``view`` with every track that has no fresh plan given its sender's last plan
        read at its age (as :func:`muacp.planning.neighbours.predict_tracks` reads a fresh
        one one step on); remembers this step's messages."""
        for msg in inp.messages:
            if msg.plan is not None and len(msg.plan) > 1:
                last = self._heard.get(msg.sender)
                if last is None or msg.step >= last.step:
                    self._heard[msg.sender] = msg
        if self.steps < 1:
            return view
        out = dict(view)
        for vid, track in view.items():
            msg = self._heard.get(vid)
            if track.plan is not None or msg is None:
                continue
            age = inp.step - msg.step
            if 1 < age <= self.steps + 1 and age < len(msg.plan) - 1:
                out[vid] = replace(track, plan=msg.plan[age - 1 :], plan_age=age)
        return out


def implausible(msg: Message, last: Message | None, limits: Limits, dt: float) -> str | None:
    """Why a received message cannot be true, or None when it can (a pure check against
    bad data, injected or real).

    A message is refused when a number of its state, plan or detections is not finite, its
    speed lies beyond ``[0, v_max]`` by more than :data:`SPEED_TOLERANCE`, or, against the
    last message accepted from the same sender (``last``), sent ``tau = |s - s_last| dt``
    earlier, it moved farther than ``max(v, v_last) tau + a tau^2 / 2`` or changed speed
    by more than ``a tau`` (``a = max(a_max, -a_min)``), each with
    :data:`JUMP_TOLERANCE` of slack.

    :param dt: the step [s]
    """
    if not msg.all_finite:
        return "not finite"
    x, y, v = msg.kinematics
    if not -SPEED_TOLERANCE <= v <= limits.v_max + SPEED_TOLERANCE:
        return f"speed {v:.3g} m/s beyond [0, v_max]"
    if last is None:
        return None
    tau = abs(msg.step - last.step) * dt
    accel = max(limits.a_max, -limits.a_min)
    x_last, y_last, v_last = last.kinematics
    moved = math.hypot(x - x_last, y - y_last)
    reach = max(v, v_last) * tau + 0.5 * accel * tau**2 + JUMP_TOLERANCE
    if moved > reach:
        return f"moved {moved:.3g} m in {tau:.3g} s (at most {reach:.3g} m)"
    if abs(v - v_last) > accel * tau + JUMP_TOLERANCE:
        return f"speed changed {abs(v - v_last):.3g} m/s in {tau:.3g} s"
    return None


class MessageScreen:
    """The receiver's plausibility check (:func:`implausible`) over each step's messages.

    It keeps the last accepted message of each sender to check the next one against, and
    the last refused one: a message that fails against the accepted one but agrees with
    the refused one before it is accepted (two messages in a row agree, so the one they
    contradict was the bad one; otherwise a bad first message would lock a sender out)."""

    def __init__(self, receiver: str, limits: Limits, dt: float) -> None:
        self.receiver, self.limits, self.dt = receiver, limits, dt
        self._last: dict[str, Message] = {}
        self._refused: dict[str, Message] = {}

    def screen(self, inp: PlannerInput) -> tuple[PlannerInput, tuple[str, ...]]:
        """``inp`` without the implausible messages, and the senders of those refused
        (each logged at debug level)."""
        kept, refused = [], []
        for msg in inp.messages:
            reason = implausible(msg, self._last.get(msg.sender), self.limits, self.dt)
            previous = self._refused.get(msg.sender)
            if reason is not None and previous is not None:
                reason = implausible(msg, previous, self.limits, self.dt) and reason
            if reason is None:
                kept.append(msg)
                self._refused.pop(msg.sender, None)
                last = self._last.get(msg.sender)
                if last is None or msg.step >= last.step:
                    self._last[msg.sender] = msg
                continue
            refused.append(msg.sender)
            if np.all(np.isfinite(np.asarray(msg.state, dtype=float))):
                self._refused[msg.sender] = msg
            LOG.debug(
                "%s: step %d: rejected the message of %s sent at step %d: %s",
                self.receiver,
                inp.step,
                msg.sender,
                msg.step,
                reason,
            )
        if not refused:
            return inp, ()
        return replace(inp, messages=tuple(kept)), tuple(refused)
