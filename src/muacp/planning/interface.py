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
from dataclasses import dataclass, field, replace
from enum import Enum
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


class Outcome(Enum):
    """What the safety layer made of a plan (SPEC section 5); the values are the statuses
    written to ``trajectory.csv`` and ``episode.npz``."""

    OK = "ok"
    """The plan keeps every margin over the checked steps (or the check is off)."""
    MARGIN = "ok:margin"
    """The check predicted an intrusion but the backup would be no safer: plan kept."""
    BACKUP_COLLISION = "backup:collision"
    """The check predicted an intrusion the backup plan avoids better: backup taken."""
    BACKUP_SOLVER = "backup:solver"
    """No solver returned a usable plan: backup taken."""
    BACKUP_CORRIDOR = "backup:corridor"
    """The plan leaves the lane corridor (the margins and the corridor could not both be
    kept): backup taken, braking in the current lane."""
    BACKUP_DEADLINE = "backup:deadline"
    """The solver ran past its deadline (``solver.deadline``): backup taken."""


BACKUPS = frozenset(
    {
        Outcome.BACKUP_COLLISION,
        Outcome.BACKUP_SOLVER,
        Outcome.BACKUP_CORRIDOR,
        Outcome.BACKUP_DEADLINE,
    }
)
"""The outcomes in which the backup plan was taken."""


@dataclass(frozen=True)
class PlanStatus:
    """How one planning call went: the safety layer's outcome plus the solver's flags.

    :param outcome: what the safety layer decided
    :param solver: which optimizer produced the plan: ``fast``, ``ipopt``, ``reference``, or
        ``""`` when none ran
    :param fallback: IPOPT answered because the fast path failed (or was on hold after a
        failure)
    :param soft: the optimizer's plan relaxes a margin (its slack is active)
    :param detail: the optimizer's own return status (e.g. IPOPT's ``Solve_Succeeded``)
    """

    outcome: Outcome = Outcome.OK
    solver: str = ""
    fallback: bool = False
    soft: bool = False
    detail: str = ""

    @property
    def backup(self) -> bool:
        """The backup plan was taken."""
        return self.outcome in BACKUPS

    @property
    def solver_failed(self) -> bool:
        """No solver returned a usable plan."""
        return self.outcome in (Outcome.BACKUP_SOLVER, Outcome.BACKUP_DEADLINE)

    def __str__(self) -> str:
        return self.outcome.value


@dataclass(frozen=True)
class PlannerOutput:
    """A planner's decision for one step.

    :param control: input to apply now ``[a, delta]``
    :param trajectory: planned states ``(N+1, 4)``, first row the current state
    :param inputs: planned inputs ``(N, 2)``
    :param status: the safety layer's outcome and the solver's flags
    :param iterations: optimizer iterations
    :param margins: the safety margin ``d_kj,t`` used against each neighbour this step, by
        neighbour id [m] (eq. 21 / newmargin)
    :param formation: the FVs' ids in slot order (front first) that the planner follows; a
        fleet's LV broadcasts it (the formation manager, :mod:`muacp.planning.formation`)
    :param compute_time_s: wall time of the whole planning call [s], set by the base class
    :param solve_time_s: wall time of the optimizer alone (fast path and any fallback) [s]
    :param rejected: senders of the messages its plausibility check refused this step
        (:class:`muacp.planning.world.MessageScreen`)
    """

    control: np.ndarray
    trajectory: np.ndarray
    inputs: np.ndarray
    status: PlanStatus = field(default_factory=PlanStatus)
    iterations: int = 0
    margins: dict[str, float] = field(default_factory=dict)
    formation: tuple[str, ...] = ()
    compute_time_s: float = 0.0
    solve_time_s: float = 0.0
    rejected: tuple[str, ...] = ()

    @property
    def backup(self) -> bool:
        """The backup plan was taken."""
        return self.status.backup


class Planner(ABC):
    """Base class of all methods: call :meth:`plan` once per step."""

    method: ClassVar[str] = "abstract"

    def plan(self, planner_input: PlannerInput) -> PlannerOutput:
        """Plan one step; timed here so every method is measured the same way."""
        start = time.perf_counter()
        output = self._plan(planner_input)
        return replace(output, compute_time_s=time.perf_counter() - start)

    def plan_failed(self, planner_input: PlannerInput) -> PlannerOutput:
        """Plan one step as if the optimizer had returned nothing (an injected fault,
        :mod:`muacp.simulation.faults`): the method's own fallback; timed as :meth:`plan`."""
        start = time.perf_counter()
        output = self._plan_failed(planner_input)
        return replace(output, compute_time_s=time.perf_counter() - start)

    @abstractmethod
    def _plan(self, planner_input: PlannerInput) -> PlannerOutput:
        """Method-specific planning; must not raise for any input it can be given."""

    def _plan_failed(self, planner_input: PlannerInput) -> PlannerOutput:
        """The fallback when the optimizer failed; a method without a backup plan of its own
        holds its last input (``backup:solver``). :class:`muacp.planning.rcmpc.RCMPCPlanner`
        takes its safety layer's backup plan."""
        u = np.asarray(planner_input.last_input, dtype=float).copy()
        return PlannerOutput(
            control=u,
            trajectory=np.asarray(planner_input.ego, dtype=float)[None].copy(),
            inputs=u[None],
            status=PlanStatus(Outcome.BACKUP_SOLVER, detail="fault:planner"),
        )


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
