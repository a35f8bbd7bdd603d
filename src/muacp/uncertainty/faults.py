"""Injected faults: the scenario's ``faults:`` block and the Gilbert-Elliott link.

Every kind is off by default, and a scenario without faults runs exactly as before (no
fault draws, no wrappers). The kinds:

* ``v2v_burst``: a Gilbert-Elliott two-state channel per directed link, on top of the
  Bernoulli outage of eq. (18): each step a link in the good state turns bad with
  probability ``p_gb``, a bad one turns good with ``p_bg``; in the bad state a message is
  lost with probability ``loss``. The chain's stationary bad fraction is
  ``pi_B = p_gb / (p_gb + p_bg)``, so the long-run loss rate it adds is ``pi_B * loss``, and
  a bad period lasts ``1 / p_bg`` steps on average (geometric);
* ``v2v_delay``: a delivered message arrives ``steps`` steps late (sent at ``s``, received
  at ``s + 1 + steps`` instead of ``s + 1``), each with probability ``probability``; it
  keeps its own send step, so the receiver reads it at its true age;
* ``v2v_corrupt``: a delivered message's state (and plan) becomes NaN with probability
  ``p_nan``, or its position jumps ``jump`` metres with probability ``p_jump``; the
  receivers' plausibility check (:func:`muacp.planning.world.implausible`) must reject it;
* ``detector_drop``, ``planner_failure``, ``actuator``: a window of ``steps`` steps that
  opens at step ``start`` and/or, outside a window, with probability ``probability`` per
  step (:class:`FaultWindow`): a detector that sees nothing of ``target`` (None: of
  anyone), a planner whose optimizer is forced to fail (the backup plan follows), an
  actuator that holds the command of the window's first step (``stuck``) or scales the
  acceleration range and the steering rate by ``accel_scale`` / ``steer_rate_scale``
  (``limit``).

The random decisions are drawn by :mod:`muacp.simulation.faults` from a stream of their own,
spawned from the run's seed, one sub-stream per kind: the same seed gives the same faults
to every method, and no other stream draws differently.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from muacp.models.checks import identifier, in_range, integer, short_repr

MAX_FAULT_STEPS = 100_000
"""Longest fault window or delay [steps]."""
ACTUATOR_MODES = ("stuck", "limit")


def _optional_id(name: str, value: object) -> None:
    if value is not None:
        identifier(name, value)


@dataclass(frozen=True)
class BurstLoss:
    """Gilbert-Elliott burst losses on every directed V2V link (see the module docstring).

    :param p_good_to_bad: per-step probability that a good link turns bad [-]
    :param p_bad_to_good: per-step probability that a bad link turns good [-]
    :param loss: probability that a message on a bad link is lost [-]
    """

    p_good_to_bad: float = 0.0
    p_bad_to_good: float = 1.0
    loss: float = 1.0

    def __post_init__(self) -> None:
        for name in ("p_good_to_bad", "p_bad_to_good", "loss"):
            in_range(name, getattr(self, name), 0.0, 1.0)
        if self.p_good_to_bad > 0 and self.p_bad_to_good == 0:
            raise ValueError("p_bad_to_good: must be > 0 when p_good_to_bad is (links stuck bad)")

    @property
    def active(self) -> bool:
        return self.p_good_to_bad > 0 and self.loss > 0

    @property
    def stationary_loss(self) -> float:
        """Long-run fraction of messages it loses, ``p_gb / (p_gb + p_bg) * loss`` [-]."""
        if not self.active:
            return 0.0
        return self.p_good_to_bad / (self.p_good_to_bad + self.p_bad_to_good) * self.loss


@dataclass(frozen=True)
class Delay:
    """Late V2V messages.

    :param steps: extra latency of a delayed message, on top of the normal one step [steps]
    :param probability: probability that a delivered message is delayed [-]
    """

    steps: int = 0
    probability: float = 1.0

    def __post_init__(self) -> None:
        integer("steps", self.steps, 0, MAX_FAULT_STEPS)
        in_range("probability", self.probability, 0.0, 1.0)

    @property
    def active(self) -> bool:
        return self.steps > 0 and self.probability > 0


@dataclass(frozen=True)
class Corruption:
    """Corrupted V2V messages.

    :param p_nan: probability that a delivered message's state and plan are NaN [-]
    :param p_jump: probability that its position (state and plan) is moved by ``jump`` [-]
    :param jump: length of the jump, in a random direction, in (0, 1000] [m]
    """

    p_nan: float = 0.0
    p_jump: float = 0.0
    jump: float = 20.0

    def __post_init__(self) -> None:
        in_range("p_nan", self.p_nan, 0.0, 1.0)
        in_range("p_jump", self.p_jump, 0.0, 1.0)
        in_range("jump", self.jump, 0.0, 1000.0, "[m]", open_low=True)
        if self.p_nan + self.p_jump > 1.0:
            raise ValueError(f"p_jump: p_nan + p_jump must be <= 1, got {self.p_nan + self.p_jump}")

    @property
    def active(self) -> bool:
        return self.p_nan > 0 or self.p_jump > 0


@dataclass(frozen=True)
class FaultWindow:
    """When a per-vehicle fault acts: ``steps`` steps from step ``start`` and/or from any step
    outside a window with probability ``probability``.

    :param vehicle: the vehicle it hits (the observer of a detector drop); None: every one
    :param start: step at which a window opens; None: only the random windows [steps]
    :param steps: window length ``k`` [steps]
    :param probability: per-step probability that a window opens [-]
    """

    vehicle: str | None = None
    start: int | None = None
    steps: int = 0
    probability: float = 0.0

    def __post_init__(self) -> None:
        _optional_id("vehicle", self.vehicle)
        if self.start is not None:
            integer("start", self.start, 0, MAX_FAULT_STEPS)
        integer("steps", self.steps, 0, MAX_FAULT_STEPS)
        in_range("probability", self.probability, 0.0, 1.0)

    @property
    def active(self) -> bool:
        return self.steps > 0 and (self.start is not None or self.probability > 0)


@dataclass(frozen=True)
class DetectorDrop(FaultWindow):
    """A detector that loses a target for a window (see :class:`FaultWindow`).

    :param target: the vehicle it stops seeing; None: every vehicle
    """

    target: str | None = None

    def __post_init__(self) -> None:
        super().__post_init__()
        _optional_id("target", self.target)


@dataclass(frozen=True)
class PlannerFailure(FaultWindow):
    """A planner forced to fail for a window (see :class:`FaultWindow`)."""


@dataclass(frozen=True)
class ActuatorFault(FaultWindow):
    """An actuator stuck or limited for a window (see :class:`FaultWindow`).

    :param mode: ``stuck`` (holds the command of the window's first step) or ``limit``
    :param accel_scale: ``limit``: the acceleration range ``[a_min, a_max]`` scaled by it,
        in (0, 1] [-]
    :param steer_rate_scale: ``limit``: the steering rate limit ``ddelta_max`` scaled by it,
        in (0, 1] [-]
    """

    mode: str = "stuck"
    accel_scale: float = 1.0
    steer_rate_scale: float = 1.0

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.mode not in ACTUATOR_MODES:
            raise ValueError(
                f"mode: must be one of {', '.join(ACTUATOR_MODES)}, got {short_repr(self.mode)}"
            )
        in_range("accel_scale", self.accel_scale, 0.0, 1.0, open_low=True)
        in_range("steer_rate_scale", self.steer_rate_scale, 0.0, 1.0, open_low=True)


KINDS = ("v2v_burst", "v2v_delay", "v2v_corrupt", "detector_drop", "planner_failure", "actuator")
"""The fault kinds, in the order of their random sub-streams."""


@dataclass(frozen=True)
class FaultSettings:
    """The scenario's ``faults:`` block; every kind off by default (module docstring).

    :param v2v_burst: Gilbert-Elliott burst losses per link
    :param v2v_delay: late messages
    :param v2v_corrupt: NaN and jumped messages
    :param detector_drop: a detector losing a target
    :param planner_failure: a planner forced to fail
    :param actuator: an actuator stuck or limited
    """

    v2v_burst: BurstLoss = field(default_factory=BurstLoss)
    v2v_delay: Delay = field(default_factory=Delay)
    v2v_corrupt: Corruption = field(default_factory=Corruption)
    detector_drop: DetectorDrop = field(default_factory=DetectorDrop)
    planner_failure: PlannerFailure = field(default_factory=PlannerFailure)
    actuator: ActuatorFault = field(default_factory=ActuatorFault)

    @property
    def kinds(self) -> tuple[str, ...]:
        """The kinds that can act, in :data:`KINDS` order."""
        return tuple(k for k in KINDS if getattr(self, k).active)

    @property
    def active(self) -> bool:
        return bool(self.kinds)

    def vehicle_ids(self) -> tuple[tuple[str, str], ...]:
        """``(field, id)`` of every vehicle the block names (checked by the scenario)."""
        named = (
            ("detector_drop.vehicle", self.detector_drop.vehicle),
            ("detector_drop.target", self.detector_drop.target),
            ("planner_failure.vehicle", self.planner_failure.vehicle),
            ("actuator.vehicle", self.actuator.vehicle),
        )
        return tuple((f, v) for f, v in named if v is not None)


class GilbertElliott:
    """The two-state chain of one link: :meth:`step` moves it one step and says whether a
    message on it is lost."""

    def __init__(self, settings: BurstLoss) -> None:
        self.settings = settings
        self.bad = False

    def step(self, rng: np.random.Generator) -> bool:
        """Advance the state (two draws, whatever the state) and return: lost this step."""
        s = self.settings
        flip, lose = rng.random(2)
        self.bad = bool(flip >= s.p_bad_to_good) if self.bad else bool(flip < s.p_good_to_bad)
        return self.bad and bool(lose < s.loss)
