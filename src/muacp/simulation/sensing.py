"""What each vehicle learns of the others each step: perception and V2V delivery.

The core ships the perfect-information models of the paper's "perfect case": every vehicle
sees every other box exactly with confidence 1, and every V2V broadcast is delivered. Other
models implement the same two small interfaces.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping

import numpy as np

from muacp.models.vehicle import VehicleGeometry
from muacp.planning.interface import Detection, Message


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
