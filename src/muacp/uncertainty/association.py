"""Data association for sensors that report no ids (``perception.failures.anonymous``).

A real detector says where boxes are, not whose they are. With anonymous perception each
fleet vehicle keeps its own tracks (:class:`Associator`), every step:

1. predicts each track to now at constant velocity and heading
   (:func:`muacp.uncertainty.communication.advance`);
2. assigns this step's boxes to tracks by the smallest total centre distance
   (``scipy.optimize.linear_sum_assignment``), a pair allowed only within the gate
   ``gate + gate_growth * missed`` of the track's prediction [m], ``missed`` the steps it has
   gone unseen: two boxes that cross inside the gate can swap tracks, as in real stacks;
3. starts a tentative track on every unassigned box, confirmed after ``confirm`` hits in a
   row (a one-step ghost never reaches the planner), and lets an unseen track coast on its
   prediction for up to ``max_coast`` steps with its confidence times ``decay`` per missed
   step, then drops it (a lost track);
4. binds tracks to real ids: V2V messages keep their sender's id, which is real, so the
   track nearest the sender's own reported state (within ``bind_gate``) takes the sender's
   id (and keeps it while it lives); every other track is ``#n``, ``n`` counting up;
5. relabels the boxes relayed in V2V messages, whose labels are the sender's own: a box
   within ``bind_gate`` of the ego's own position is the ego itself and is dropped, one
   within the gate of one of the ego's tracks takes that track's label, any other keeps
   ``<sender>/<label>``. Fusion then goes by these labels, i.e. by association.

Confirmed and bound tracks are what the planner sees; everything downstream (fusion,
margins, prediction) is unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import linear_sum_assignment

from muacp.sensing import Detection, Message
from muacp.uncertainty.communication import advance

GATE = 3.0
"""Association gate around a track's prediction [m]."""
GATE_GROWTH = 0.5
"""Growth of the gate per step a track has gone unseen [m]."""
CONFIRM = 2
"""Hits in a row that confirm a tentative track [-]."""
MAX_COAST = 10
"""Steps a track coasts unseen before it is dropped [-]."""
DECAY = 0.8
"""Factor on a coasting track's confidence per missed step [-]."""
BIND_GATE = 3.0
"""Largest distance between a sender's reported state and the track it binds [m]."""
_FAR = 1.0e9


@dataclass
class _Track:
    label: str
    box: Detection
    step: int
    hits: int = 1
    missed: int = 0
    bound: bool = False

    def predicted(self, step: int, dt: float) -> np.ndarray:
        return advance(self.box.state, (step - self.step) * dt)


class Associator:
    """One vehicle's tracks of anonymous boxes (module docstring)."""

    def __init__(self, ego: str, dt: float) -> None:
        self.ego = ego
        self.dt = dt
        self.tracks: list[_Track] = []
        self._count = 0

    def _new_label(self) -> str:
        self._count += 1
        return f"#{self._count}"

    def step(
        self,
        step: int,
        ego_state: np.ndarray,
        boxes: tuple[Detection, ...],
        messages: tuple[Message, ...] = (),
    ) -> tuple[tuple[Detection, ...], tuple[Message, ...]]:
        """This step's labelled boxes (confirmed or bound tracks, coasting ones included)
        and ``messages`` with their relayed boxes relabelled."""
        self._assign(step, boxes)
        self._bind(step, messages)
        out = tuple(self._box(t, step) for t in self.tracks if t.hits >= CONFIRM or t.bound)
        relabelled = tuple(self._relabel(m, step, ego_state, out) for m in messages)
        return out, relabelled

    def _assign(self, step: int, boxes: tuple[Detection, ...]) -> None:
        tracks = self.tracks
        matched: dict[int, int] = {}
        if tracks and boxes:
            pred = np.array([t.predicted(step, self.dt)[:2] for t in tracks])
            pos = np.array([b.state[:2] for b in boxes], dtype=float)
            dist = np.linalg.norm(pred[:, None, :] - pos[None, :, :], axis=2)
            gate = np.array([GATE + GATE_GROWTH * t.missed for t in tracks])[:, None]
            cost = np.where(dist <= gate, dist, _FAR)
            rows, cols = linear_sum_assignment(cost)
            matched = {int(r): int(c) for r, c in zip(rows, cols, strict=True) if cost[r, c] < _FAR}
        kept = []
        for k, t in enumerate(tracks):
            if k in matched:
                t.box, t.step, t.hits, t.missed = boxes[matched[k]], step, t.hits + 1, 0
                kept.append(t)
            elif t.missed < MAX_COAST and t.hits >= CONFIRM:
                t.missed += 1
                kept.append(t)
        used = set(matched.values())
        kept += [_Track(self._new_label(), b, step) for c, b in enumerate(boxes) if c not in used]
        self.tracks = kept

    def _bind(self, step: int, messages: tuple[Message, ...]) -> None:
        for msg in messages:
            if msg.sender == self.ego or not self.tracks:
                continue
            age = step - msg.step
            fresh = msg.plan is not None and age == 1 and len(msg.plan) > 1
            now = np.asarray(msg.plan[1], float) if fresh else advance(msg.state, age * self.dt)
            dist = [
                float(np.hypot(*(t.predicted(step, self.dt)[:2] - now[:2]))) for t in self.tracks
            ]
            k = int(np.argmin(dist))
            if dist[k] > BIND_GATE:
                continue
            for t in self.tracks:  # one track per sender
                if t.label == msg.sender and t is not self.tracks[k]:
                    t.label, t.bound = self._new_label(), False
            self.tracks[k].label, self.tracks[k].bound = msg.sender, True

    def _box(self, t: _Track, step: int) -> Detection:
        if t.missed == 0:
            return replace(t.box, id=t.label)
        return replace(
            t.box,
            id=t.label,
            state=t.predicted(step, self.dt),
            confidence=t.box.confidence * DECAY**t.missed,
        )

    def _relabel(
        self, msg: Message, step: int, ego_state: np.ndarray, own: tuple[Detection, ...]
    ) -> Message:
        age = (step - msg.step) * self.dt
        out = []
        for d in msg.detections:
            now = advance(d.state, age)[:2]
            if np.hypot(*(now - np.asarray(ego_state[:2], float))) <= BIND_GATE:
                continue  # the sender saw the ego
            near = [
                (float(np.hypot(*(now - o.state[:2]))), o.id) for o in own if o.id != msg.sender
            ]
            best = min(near, default=(np.inf, ""))
            label = best[1] if best[0] <= GATE else f"{msg.sender}/{d.id}"
            out.append(replace(d, id=label))
        return replace(msg, detections=tuple(out))
