"""Injecting the scenario's faults (:mod:`muacp.uncertainty.faults`) into the closed loop.

The simulator wraps what it already has: its V2V channel (:class:`FaultyChannel`: burst
losses after the channel's own outage, then corruption, then delay), its perception
(:class:`FaultyPerception`: detector drops), every planner (:class:`FaultyPlanner`, through
the :class:`~muacp.planning.interface.Planner` interface only: a forced failure calls
:meth:`~muacp.planning.interface.Planner.plan_failed`) and the commands on their way to the
plant (:meth:`FaultInjector.commands`: a stuck or limited actuator). The wrapped models draw
from their own streams exactly as without faults; the faults draw from the stream the
injector is given, one sub-stream per kind, a fixed number of draws per step whatever the
planners do, so every method meets the same faults for the same seed.

Everything that acted is logged (:class:`FaultLog`): per kind, counters, and per
vehicle-step the kinds that acted on it; the episode keeps it (:class:`FaultRecord`).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass, field, replace

import numpy as np

from muacp.config import Scenario
from muacp.models.limits import clip_command
from muacp.models.vehicle import VehicleGeometry
from muacp.planning.interface import Planner, PlannerInput, PlannerOutput
from muacp.sensing import Channel, Detection, Message, Perception
from muacp.uncertainty.faults import KINDS, FaultWindow, GilbertElliott


@dataclass(frozen=True)
class FaultRecord:
    """What the faults did in one episode.

    :param counts: per kind, its counters (e.g. ``{"v2v_burst": {"lost": 12}}``); every
        kind that can act is listed, with zeros when it never did
    :param acted: ``(step, vehicle, kind)`` for every vehicle-step a fault acted on (the
        receiver of a lost, late or corrupted message, the observer of a drop, the
        failed planner's and the faulty actuator's vehicle), in step order
    """

    counts: Mapping[str, Mapping[str, int]]
    acted: tuple[tuple[int, str, str], ...]

    def vehicle_steps(self) -> dict[str, int]:
        """Per kind, the vehicle-steps it acted on."""
        out = {k: 0 for k in self.counts}
        for _, _, kind in self.acted:
            out[kind] += 1
        return out


class FaultLog:
    """Counters and the per vehicle-step record, filled while the episode runs."""

    def __init__(self, kinds: tuple[str, ...]) -> None:
        self.counts: dict[str, Counter[str]] = {k: Counter() for k in kinds}
        self._acted: set[tuple[int, str, str]] = set()

    def add(self, kind: str, counter: str, step: int, vehicle: str, n: int = 1) -> None:
        self.counts[kind][counter] += n
        self._acted.add((step, vehicle, kind))

    def record(self) -> FaultRecord:
        order = {k: i for i, k in enumerate(KINDS)}
        acted = sorted(self._acted, key=lambda e: (e[0], e[1], order[e[2]]))
        return FaultRecord(
            {k: dict(sorted(c.items())) for k, c in self.counts.items()}, tuple(acted)
        )


class Windows:
    """The windows of one :class:`~muacp.uncertainty.faults.FaultWindow` per vehicle:
    :meth:`open` is called once per vehicle per step, in a fixed order, and draws one number
    per call when the window has a probability (whether or not one is open)."""

    def __init__(self, settings: FaultWindow, rng: np.random.Generator) -> None:
        self.settings, self.rng = settings, rng
        self._until: dict[str, int] = {}
        self._checked: dict[str, int] = {}

    def applies(self, vehicle: str) -> bool:
        return self.settings.vehicle is None or self.settings.vehicle == vehicle

    def open(self, vehicle: str, step: int) -> tuple[bool, bool]:
        """``(active, started)``: a window acts on ``vehicle`` at ``step``; it opened now."""
        s = self.settings
        if not self.applies(vehicle) or self._checked.get(vehicle) == step:
            return self._until.get(vehicle, -1) > step, False
        self._checked[vehicle] = step
        draw = self.rng.random() < s.probability if s.probability > 0 else False
        if self._until.get(vehicle, -1) > step:
            return True, False
        if step == s.start or draw:
            self._until[vehicle] = step + s.steps
            return True, True
        return False, False


class FaultyChannel(Channel):
    """The scenario's channel with burst losses, corruption and delay (module docstring).

    The inner channel decides first, on the previous step's broadcasts, with its own
    stream as without faults; then for every other sender, in the broadcasts' order, the
    link's Gilbert-Elliott chain steps (2 draws), the corruption is drawn (2 draws) and the
    delay (1 draw), each kind from its own stream and only when it is on."""

    def __init__(
        self, inner: Channel, scenario: Scenario, rngs: Mapping[str, np.random.Generator]
    ) -> None:
        self.inner, self.settings, self.dt = inner, scenario.faults, scenario.dt
        self.rngs, self.log = rngs, FaultLog(())
        self._links: dict[tuple[str, str], GilbertElliott] = {}
        self._queue: dict[str, list[tuple[int, Message]]] = {}

    def deliver(
        self, receiver: str, messages: tuple[Message, ...], time: float, rng: np.random.Generator
    ) -> tuple[Message, ...]:
        f = self.settings
        step = round(time / self.dt)
        delivered = {m.sender for m in self.inner.deliver(receiver, messages, time, rng)}
        queue = self._queue.setdefault(receiver, [])
        for msg in (m for m in messages if m.sender != receiver):
            up = msg.sender in delivered
            if f.v2v_burst.active:
                link = self._links.setdefault((receiver, msg.sender), GilbertElliott(f.v2v_burst))
                if link.step(self.rngs["v2v_burst"]) and up:
                    up = False
                    self.log.add("v2v_burst", "lost", step, receiver)
            if f.v2v_corrupt.active:
                msg = self._corrupt(msg, up, receiver, step)
            late = 0
            if f.v2v_delay.active and self.rngs["v2v_delay"].random() < f.v2v_delay.probability:
                late = f.v2v_delay.steps
            if up:
                queue.append((msg.step + 1 + late, msg))
        due = [m for when, m in queue if when <= step]
        for msg in due:
            if step > msg.step + 1:
                self.log.add("v2v_delay", "delayed", step, receiver)
        self._queue[receiver] = [(when, m) for when, m in queue if when > step]
        return tuple(sorted(due, key=lambda m: m.step))

    def _corrupt(self, msg: Message, up: bool, receiver: str, step: int) -> Message:
        """``msg`` with NaNs or a jump, as drawn (4 draws: which, and the jump's direction)."""
        c = self.settings.v2v_corrupt
        which, angle = self.rngs["v2v_corrupt"].random(2)
        shift = c.jump * np.array([np.cos(2 * np.pi * angle), np.sin(2 * np.pi * angle)])
        if not up or which >= c.p_nan + c.p_jump:
            return msg
        if which < c.p_nan:
            self.log.add("v2v_corrupt", "nan", step, receiver)
            plan = None if msg.plan is None else np.full_like(msg.plan, np.nan)
            return replace(msg, state=np.full_like(msg.state, np.nan), plan=plan)
        self.log.add("v2v_corrupt", "jump", step, receiver)
        state = np.array(msg.state, dtype=float)
        state[:2] += shift
        plan = None
        if msg.plan is not None:
            plan = np.array(msg.plan, dtype=float)
            plan[:, :2] += shift
        return replace(msg, state=state, plan=plan)


class FaultyPerception(Perception):
    """The scenario's perception with a detector that drops its target for a window."""

    def __init__(self, inner: Perception, windows: Windows) -> None:
        self.inner, self.windows, self.log = inner, windows, FaultLog(())
        self.step = 0

    def reset(self) -> None:
        self.inner.reset()

    def detect(
        self,
        ego: str,
        truth: Mapping[str, np.ndarray],
        geometry: Mapping[str, VehicleGeometry],
        rng: np.random.Generator,
    ) -> tuple[Detection, ...]:
        detections = self.inner.detect(ego, truth, geometry, rng)
        active, started = self.windows.open(ego, self.step)
        if not active:
            return detections
        target = self.windows.settings.target  # type: ignore[attr-defined]
        kept = tuple(d for d in detections if target is not None and d.id != target)
        if started:
            self.log.counts["detector_drop"]["windows"] += 1
        self.log.add("detector_drop", "dropped", self.step, ego, len(detections) - len(kept))
        return kept


class FaultyPlanner(Planner):
    """A planner whose optimizer fails in the windows of ``windows`` (its
    :meth:`~muacp.planning.interface.Planner.plan_failed` answers then)."""

    def __init__(self, inner: Planner, vehicle: str, windows: Windows, log: FaultLog) -> None:
        self.inner, self.vehicle, self.windows, self.log = inner, vehicle, windows, log
        self.method = inner.method

    def _plan(self, planner_input: PlannerInput) -> PlannerOutput:
        active, started = self.windows.open(self.vehicle, planner_input.step)
        if not active:
            return self.inner.plan(planner_input)
        if started:
            self.log.counts["planner_failure"]["windows"] += 1
        self.log.add("planner_failure", "steps", planner_input.step, self.vehicle)
        return self.inner.plan_failed(planner_input)


@dataclass
class FaultInjector:
    """Every fault of one episode, and its log.

    :param scenario: the scenario (its ``faults`` block must be active)
    :param rng: the run's fault stream; one sub-stream per kind is spawned from it
    """

    scenario: Scenario
    rng: np.random.Generator
    log: FaultLog = field(init=False)

    def __post_init__(self) -> None:
        faults = self.scenario.faults
        self.log = FaultLog(faults.kinds)
        streams = self.rng.spawn(len(KINDS))
        self.rngs = dict(zip(KINDS, streams, strict=True))
        self._drop = Windows(faults.detector_drop, self.rngs["detector_drop"])
        self._fail = Windows(faults.planner_failure, self.rngs["planner_failure"])
        self._actuator = Windows(faults.actuator, self.rngs["actuator"])
        self._held: dict[str, np.ndarray] = {}
        self._applied: dict[str, np.ndarray] = {}
        self._perception: FaultyPerception | None = None

    def channel(self, inner: Channel) -> Channel:
        f = self.scenario.faults
        if not (f.v2v_burst.active or f.v2v_delay.active or f.v2v_corrupt.active):
            return inner
        channel = FaultyChannel(inner, self.scenario, self.rngs)
        channel.log = self.log
        return channel

    def perception(self, inner: Perception) -> Perception:
        if not self.scenario.faults.detector_drop.active:
            return inner
        self._perception = FaultyPerception(inner, self._drop)
        self._perception.log = self.log
        return self._perception

    def planners(self, planners: Mapping[str, Planner]) -> dict[str, Planner]:
        if not self.scenario.faults.planner_failure.active:
            return dict(planners)
        return {
            vid: FaultyPlanner(p, vid, self._fail, self.log) if self._fail.applies(vid) else p
            for vid, p in planners.items()
        }

    def begin(self, step: int) -> None:
        """Called by the simulator before the step's observations."""
        if self._perception is not None:
            self._perception.step = step

    def commands(self, step: int, commands: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        """The commands as the actuators execute them: held in a ``stuck`` window, clipped
        to the scaled acceleration range and steering rate in a ``limit`` window (the rate
        from the steering the actuator executed at the previous step)."""
        a = self.scenario.faults.actuator
        out = {vid: np.asarray(u, dtype=float) for vid, u in commands.items()}
        if a.active:
            limits = self.scenario.limits
            scaled = replace(
                limits,
                a_min=limits.a_min * a.accel_scale,
                a_max=limits.a_max * a.accel_scale,
                ddelta_max=limits.ddelta_max * a.steer_rate_scale,
            )
            for vid, u in out.items():
                active, started = self._actuator.open(vid, step)
                if not active:
                    continue
                if started:
                    self.log.counts["actuator"]["windows"] += 1
                    self._held[vid] = clip_command(u, limits)
                self.log.add("actuator", "steps", step, vid)
                if a.mode == "stuck":
                    out[vid] = self._held[vid].copy()
                else:
                    last = self._applied.get(vid)
                    rate = np.array([np.inf, scaled.ddelta_max * self.scenario.dt])
                    u = clip_command(u, scaled)
                    if last is not None:
                        u = np.clip(u, last - rate, last + rate)
                    out[vid] = u
            for vid, u in out.items():
                self._applied[vid] = clip_command(u, limits)
        return out

    def record(self) -> FaultRecord:
        return self.log.record()
