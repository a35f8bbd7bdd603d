"""What vehicles exchange and observe: detections, V2V messages, and the two interfaces
that produce them (perception and channel), below every layer that uses them.

A :class:`Detection` is the box ``(z_j + c_kj, length, width)`` of vehicle ``j`` as ``k`` knows
it, with confidence ``rho_kj`` (eq. 21-22); a :class:`Message` is one V2V broadcast (state,
plan, detections), delivered when the link ``I_kl`` is up (eq. 18). The core ships the
perfect-information models of the paper's "perfect case": every vehicle sees every other box
exactly with confidence 1, and every broadcast is delivered; the models of
:mod:`muacp.uncertainty` implement the same two interfaces.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from muacp.models.vehicle import VehicleGeometry


@dataclass(frozen=True)
class Detection:
    """What a vehicle knows of another vehicle's box.

    :param id: the detected vehicle
    :param state: its estimated state ``[x, y, phi, v]``
    :param length: box length [m]
    :param width: box width [m]
    :param confidence: detection confidence ``rho`` in [0, 1], eq. (21)
    :param source: the vehicle whose sensor produced the box
    """

    id: str
    state: np.ndarray
    length: float
    width: float
    confidence: float = 1.0
    source: str = ""


@dataclass(frozen=True)
class Message:
    """A V2V broadcast received this step.

    :param sender: the broadcasting vehicle
    :param step: step at which it was sent
    :param state: the sender's own state at that step
    :param plan: the sender's planned trajectory ``(N+1, 4)`` from that step, or None
    :param detections: the sender's own detections at that step
    :param size: the sender's own ``(length, width)`` [m]
    :param formation: from a fleet's LV, its FVs' ids in slot order (front first); the
        formation manager's assignment (:mod:`muacp.planning.formation`), else empty
    """

    sender: str
    step: int
    state: np.ndarray
    plan: np.ndarray | None = None
    detections: tuple[Detection, ...] = ()
    size: tuple[float, float] = (4.5, 1.8)
    formation: tuple[str, ...] = ()

    def self_report(self, state: np.ndarray) -> Detection:
        """The sender's report of itself at ``state``: its own box, confidence 1."""
        return Detection(self.sender, state, self.size[0], self.size[1], 1.0, self.sender)

    @cached_property
    def all_finite(self) -> bool:
        """Every number of the message (state, plan, the detections it relays) is finite.

        Worked out once per message: a broadcast reaches every receiver as the same
        object, and every receiver screens it (:func:`muacp.planning.world.implausible`),
        so asking each time cost ``N^2`` tests over ``N`` detections each a step (in
        ``platoon_50`` most of the planning time). A message is never changed in place
        (a fault that corrupts one makes a new one, ``dataclasses.replace``)."""
        parts = [np.ravel(self.state)]
        if self.plan is not None:
            parts.append(np.ravel(self.plan))
        parts.extend(np.ravel(d.state) for d in self.detections)
        return bool(np.isfinite(np.concatenate(parts)).all())

    @cached_property
    def kinematics(self) -> tuple[float, float, float]:
        """The sender's ``(x, y, v)`` as floats, for the receivers' plausibility test
        (:func:`muacp.planning.world.implausible`): read from the array once per message
        instead of by each receiver, the test itself on floats."""
        return float(self.state[0]), float(self.state[1]), float(self.state[3])


class Perception(ABC):
    """Turns the ground truth into the detections of one vehicle."""

    def reset(self) -> None:  # noqa: B027 - most models keep no state between steps
        """Forget what earlier episodes left behind (called when an episode starts)."""

    @abstractmethod
    def detect(
        self,
        ego: str,
        truth: Mapping[str, np.ndarray],
        geometry: Mapping[str, VehicleGeometry],
        rng: np.random.Generator,
    ) -> tuple[Detection, ...]:
        """Detections of every vehicle but ``ego`` that ``ego`` perceives this step."""


class PerfectPerception(Perception):
    """Exact boxes of all other vehicles, confidence 1."""

    def detect(
        self,
        ego: str,
        truth: Mapping[str, np.ndarray],
        geometry: Mapping[str, VehicleGeometry],
        rng: np.random.Generator,
    ) -> tuple[Detection, ...]:
        return tuple(
            Detection(
                id=vid,
                state=np.array(z, dtype=float),
                length=geometry[vid].length,
                width=geometry[vid].width,
                confidence=1.0,
                source=ego,
            )
            for vid, z in truth.items()
            if vid != ego
        )


class Channel(ABC):
    """Decides which broadcasts of the previous step reach a receiver."""

    @abstractmethod
    def deliver(
        self, receiver: str, messages: tuple[Message, ...], time: float, rng: np.random.Generator
    ) -> tuple[Message, ...]:
        """The messages ``receiver`` gets at ``time`` [s] (never its own)."""


class PerfectChannel(Channel):
    """Every link is up: all broadcasts are delivered."""

    def deliver(
        self, receiver: str, messages: tuple[Message, ...], time: float, rng: np.random.Generator
    ) -> tuple[Message, ...]:
        return tuple(m for m in messages if m.sender != receiver)
