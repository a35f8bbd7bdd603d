"""The interface every planning method implements, and the data it exchanges.

As in nuplan-devkit's ``AbstractPlanner``: a planner receives one frozen
:class:`PlannerInput` per step and returns one frozen :class:`PlannerOutput`; the base
class times every call. All states are in the simulator's (global) frame,
``z = [x, y, phi, v]`` in ``[m, m, rad, m/s]``; inputs are ``u = [a, delta]`` in
``[m/s^2, rad]``.
"""

from __future__ import annotations

import time
from abc import ABC, abstractmethod
from dataclasses import dataclass, replace
from typing import ClassVar

import numpy as np

from muacp.sensing import Detection, Message


@dataclass(frozen=True)
class PlannerInput:
    """Everything a planner may use at one step.

    :param step: step index ``t``
    :param ego: the ego's measured state
    :param last_input: the input applied at the previous step ``u_{t-1}``
    :param detections: the boxes of other vehicles the ego knows of this step
    :param messages: V2V broadcasts delivered this step (sent at ``t-1``)
    :param rain_rate: rain rate ``r_t`` reported by the weather service [mm/h]
    """

    step: int
    ego: np.ndarray
    last_input: np.ndarray
    detections: tuple[Detection, ...] = ()
    messages: tuple[Message, ...] = ()
    rain_rate: float = 0.0


@dataclass(frozen=True)
class PlannerOutput:
    """A planner's decision for one step.

    :param control: input to apply now ``[a, delta]``
    :param trajectory: planned states ``(N+1, 4)``, first row the current state
    :param inputs: planned inputs ``(N, 2)``
    :param status: ``ok``, ``ok:margin`` (check failed, backup no safer), ``backup:collision``
        or ``backup:solver`` (the safety layer)
    :param solver_status: the optimizer's own return status
    :param iterations: optimizer iterations
    :param backup: True when the backup plan was taken
    :param compute_time_s: wall time of the whole planning call [s], set by the base class
    :param solve_time_s: wall time of the optimizer alone (fast path and any fallback) [s]
    """

    control: np.ndarray
    trajectory: np.ndarray
    inputs: np.ndarray
    status: str = "ok"
    solver_status: str = ""
    iterations: int = 0
    backup: bool = False
    compute_time_s: float = 0.0
    solve_time_s: float = 0.0


class Planner(ABC):
    """Base class of all methods: call :meth:`plan` once per step."""

    method: ClassVar[str] = "abstract"

    def plan(self, planner_input: PlannerInput) -> PlannerOutput:
        """Plan one step; timed here so every method is measured the same way."""
        start = time.perf_counter()
        output = self._plan(planner_input)
        return replace(output, compute_time_s=time.perf_counter() - start)

    @abstractmethod
    def _plan(self, planner_input: PlannerInput) -> PlannerOutput:
        """Method-specific planning; must not raise for any input it can be given."""


def actuator_command(
    a: float, delta: float, a_min: float, a_max: float, delta_max: float
) -> tuple[float, float, float]:
    """Map ``(a, delta)`` to the normalized ``(steer, throttle, brake)`` of SPEC section 5.

    ``steer = delta / delta_max`` in [-1, 1]; ``throttle = a / a_max`` for ``a > 0``;
    ``brake = a / a_min`` for ``a < 0``; each clipped to its range.
    """
    steer = float(np.clip(delta / delta_max, -1.0, 1.0))
    throttle = float(np.clip(a / a_max, 0.0, 1.0)) if a > 0 else 0.0
    brake = float(np.clip(a / a_min, 0.0, 1.0)) if a < 0 else 0.0
    return steer, throttle, brake
