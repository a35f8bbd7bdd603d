"""The closed loop: observe -> plan -> act -> propagate -> record.

A :class:`muacp.simulation.plant.Plant` moves the ground truth: by default the embedded
kinematic bicycle, eq. (2), with the rain grip model (:class:`KinematicPlant`); an outside
simulator (highway-env, CARLA) through :mod:`muacp.adapters`. Every vehicle perceives the
others, fleet and the plant's uncontrolled traffic alike, through the scenario's perception
model, and hears the fleet's broadcasts of the previous step through its V2V channel.
Perception, V2V delivery and grip each draw from their own random stream spawned from the
run's seed, so every method sees the same noise for the same seed; so do the scenario's
injected faults (:mod:`muacp.simulation.faults`), which wrap the perception, the channel,
the planners and the commands only when the scenario has any. The simulator talks to
planners only through :class:`muacp.planning.interface.Planner`; it knows nothing of how
they plan. Python's garbage collector runs between steps, not inside the planning calls
(:func:`garbage_between_steps`).
"""

from __future__ import annotations

import gc
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np
from tqdm import tqdm

from muacp.config import Scenario
from muacp.models.footprint import polygon
from muacp.models.limits import clip_command
from muacp.models.vehicle import VehicleGeometry
from muacp.planning.interface import Planner, PlannerInput, PlannerOutput
from muacp.sensing import Channel, Detection, Message, Perception
from muacp.simulation.faults import FaultInjector, FaultRecord
from muacp.simulation.plant import KinematicPlant, Plant
from muacp.simulation.setup import make_channel, make_perception

START_CLEARANCE = 1.0
"""Least gap between two jittered start footprints [m]."""


@dataclass(frozen=True)
class VehicleStep:
    """One vehicle at one step.

    :param id: the vehicle
    :param state: its ground-truth state at the start of the step
    :param output: what its planner decided
    :param detections: what its own sensor saw
    :param received: senders whose broadcast reached it this step
    """

    id: str
    state: np.ndarray
    output: PlannerOutput
    detections: tuple[Detection, ...] = ()
    received: tuple[str, ...] = ()


@dataclass(frozen=True)
class StepRecord:
    """Everything that happened at step ``step`` (time ``step * dt``).

    :param traffic: ground truth of the plant's uncontrolled vehicles, ``(id, state)``
    """

    step: int
    vehicles: tuple[VehicleStep, ...]
    traffic: tuple[tuple[str, np.ndarray], ...] = ()


@dataclass(frozen=True)
class Episode:
    """A finished run.

    :param scenario: the scenario that ran
    :param method: the planning method's name
    :param seed: the seed of the run's random streams
    :param records: one record per step
    :param final: ground-truth states after the last step
    :param plant: the simulator that moved the ground truth (``2d``, ``highway``, ``carla``)
    :param traffic_geometry: bodies of the plant's uncontrolled vehicles
    :param final_traffic: their states after the last step
    :param plant_events: what the plant itself reported (e.g. its crash flags)
    :param faults: what the injected faults did (None: the scenario has none)
    """

    scenario: Scenario
    method: str
    seed: int
    records: tuple[StepRecord, ...]
    final: Mapping[str, np.ndarray]
    plant: str = "2d"
    traffic_geometry: Mapping[str, VehicleGeometry] = field(default_factory=dict)
    final_traffic: Mapping[str, np.ndarray] = field(default_factory=dict)
    plant_events: Mapping[str, object] = field(default_factory=dict)
    faults: FaultRecord | None = None

    @property
    def ids(self) -> tuple[str, ...]:
        return tuple(v.id for v in self.scenario.vehicles)

    @property
    def traffic_ids(self) -> tuple[str, ...]:
        return tuple(self.traffic_geometry)

    def traffic_states(self) -> np.ndarray:
        """Ground truth of the traffic ``(T+1, M, 4)``, in :attr:`traffic_ids` order."""
        ids = self.traffic_ids
        rows = [[states[i] for i in ids] for states in (dict(r.traffic) for r in self.records)]
        rows.append([self.final_traffic[i] for i in ids])
        return np.array(rows).reshape(len(rows), len(ids), 4)

    def states(self) -> np.ndarray:
        """Ground truth ``(T+1, V, 4)``, vehicles in scenario order."""
        rows = [[v.state for v in r.vehicles] for r in self.records]
        rows.append([self.final[i] for i in self.ids])
        return np.array(rows)

    def controls(self) -> np.ndarray:
        """Applied inputs ``(T, V, 2)``."""
        return np.array([[v.output.control for v in r.vehicles] for r in self.records])


def initial_state(scenario: Scenario, vehicle_id: str) -> np.ndarray:
    """Start state ``[x, y, phi, v]`` of a vehicle in the global frame."""
    spec = scenario.vehicle(vehicle_id)
    road = scenario.road
    y = road.lane_centre(spec.lane) + road.direction(spec.lane) * spec.y_offset
    return np.array([spec.x, y, road.heading(spec.lane) + spec.heading, spec.v])


def start_states(scenario: Scenario, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """Start states of all vehicles, with the scenario's random jitter when it has one."""
    base = {v.id: initial_state(scenario, v.id) for v in scenario.vehicles}
    jitter = scenario.start_jitter
    if not jitter.active:
        return base
    geometry = {v.id: v.geometry for v in scenario.vehicles}
    ids = list(base)
    for _ in range(100):
        states = {}
        for i in ids:
            z = base[i].copy()
            z[0] += np.cos(z[2]) * rng.uniform(-jitter.x, jitter.x)
            z[3] = float(
                np.clip(z[3] + rng.uniform(-jitter.v, jitter.v), 0.0, scenario.limits.v_max)
            )
            states[i] = z
        polys = {i: polygon(*states[i][:3], geometry[i].length, geometry[i].width) for i in ids}
        if all(
            polys[a].distance(polys[b]) >= START_CLEARANCE
            for k, a in enumerate(ids)
            for b in ids[k + 1 :]
        ):
            return states
    return base


class Simulator:
    """Runs one episode of a scenario with one planner per vehicle."""

    def __init__(
        self,
        scenario: Scenario,
        perception: Perception | None = None,
        channel: Channel | None = None,
        plant: Plant | None = None,
    ) -> None:
        self.scenario = scenario
        self.perception = perception or make_perception(scenario)
        self.channel = channel or make_channel(scenario)
        self.plant = plant or KinematicPlant(scenario)

    def run(
        self,
        planners: Mapping[str, Planner],
        method: str,
        seed: int | None = None,
        steps: int | None = None,
        progress: bool = False,
    ) -> Episode:
        """Run the episode and return its records.

        :param planners: a planner per vehicle id
        :param seed: seed of the run's random stream (default: the scenario's)
        :param steps: episode length (default: the scenario's)
        :param progress: show a progress bar on stderr
        """
        sc = self.scenario
        seed = sc.seed if seed is None else seed
        # the fault stream is the fifth child: the first four draw as they always did
        perception_rng, channel_rng, motion_rng, start_rng, fault_rng = (
            np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(5)
        )
        plant = self.plant
        self.perception.reset()
        truth = plant.reset(start_states(sc, start_rng), start_rng)
        traffic = plant.traffic()
        faults = FaultInjector(sc, fault_rng) if sc.faults.active else None
        loop = _Loop(
            faults.planners(planners) if faults else planners,
            {v.id: v.geometry for v in sc.vehicles},
            {k: t.geometry for k, t in traffic.items()},
            perception_rng,
            channel_rng,
            faults.perception(self.perception) if faults else self.perception,
            faults.channel(self.channel) if faults else self.channel,
        )
        last_input = {v.id: np.zeros(2) for v in sc.vehicles}
        broadcasts: tuple[Message, ...] = ()
        records = []
        n_steps = sc.steps if steps is None else steps
        with garbage_between_steps() as between_steps:
            for t in tqdm(
                range(n_steps),
                desc=f"{sc.name} [{method}, {plant.name}]",
                unit="step",
                disable=not progress,
                leave=False,
            ):
                seen = {**truth, **{k: v.state for k, v in traffic.items()}}
                if faults:
                    faults.begin(t)
                steps_now = self._plan_all(loop, t, truth, seen, last_input, broadcasts)
                records.append(
                    StepRecord(t, tuple(steps_now), tuple((k, v.state) for k, v in traffic.items()))
                )
                broadcasts = _broadcasts(steps_now, t, truth, loop.geometry)
                commands = {v.id: np.asarray(v.output.control, dtype=float) for v in steps_now}
                for vid, command in commands.items():
                    last_input[vid] = clip_command(command, sc.limits)
                if faults:  # after last_input: the planner knows what it commanded
                    commands = faults.commands(t, commands)
                truth = plant.step(commands, t * sc.dt, motion_rng)
                traffic = plant.traffic()
                if set(traffic) != set(loop.traffic_geometry):
                    raise RuntimeError(f"{plant.name}: the set of traffic vehicles changed")
                between_steps()
        return Episode(
            sc,
            method,
            seed,
            tuple(records),
            truth,
            plant=plant.name,
            traffic_geometry=loop.traffic_geometry,
            final_traffic={k: v.state for k, v in traffic.items()},
            plant_events=plant.events(),
            faults=faults.record() if faults else None,
        )

    def _plan_all(
        self,
        loop: _Loop,
        t: int,
        truth: Mapping[str, np.ndarray],
        seen: Mapping[str, np.ndarray],
        last_input: Mapping[str, np.ndarray],
        broadcasts: tuple[Message, ...],
    ) -> list[VehicleStep]:
        """Observe and plan, vehicle by vehicle in scenario order (the random streams are
        drawn in that order).

        :param truth: the fleet's ground truth
        :param seen: every vehicle a sensor can see (fleet and traffic)
        :param last_input: the input each vehicle applied at the previous step
        :param broadcasts: the fleet's messages of the previous step
        """
        time = t * self.scenario.dt
        rain = self.scenario.weather.rain.value(time)
        seen_geometry = loop.seen_geometry
        out = []
        for i in loop.geometry:
            detections = loop.perception.detect(i, seen, seen_geometry, loop.perception_rng)
            received = loop.channel.deliver(i, broadcasts, time, loop.channel_rng)
            inp = PlannerInput(
                step=t,
                ego=truth[i].copy(),
                last_input=last_input[i].copy(),
                detections=detections,
                messages=received,
                rain_rate=rain,
            )
            output = loop.planners[i].plan(inp)
            out.append(
                VehicleStep(i, truth[i], output, detections, tuple(m.sender for m in received))
            )
        return out


@dataclass(frozen=True)
class _Loop:
    """What stays fixed over one episode's closed loop.

    :param planners: a planner per fleet vehicle
    :param geometry: fleet bodies, in scenario order
    :param traffic_geometry: bodies of the plant's traffic
    :param perception_rng: the perception stream
    :param channel_rng: the V2V delivery stream
    :param perception: the perception model (with any injected detector faults)
    :param channel: the V2V channel (with any injected message faults)
    """

    planners: Mapping[str, Planner]
    geometry: Mapping[str, VehicleGeometry]
    traffic_geometry: Mapping[str, VehicleGeometry]
    perception_rng: np.random.Generator
    channel_rng: np.random.Generator
    perception: Perception
    channel: Channel

    @property
    def seen_geometry(self) -> dict[str, VehicleGeometry]:
        return {**self.geometry, **self.traffic_geometry}


def _broadcasts(
    steps_now: list[VehicleStep],
    t: int,
    truth: Mapping[str, np.ndarray],
    geometry: Mapping[str, VehicleGeometry],
) -> tuple[Message, ...]:
    """What every fleet vehicle broadcasts at step ``t``: its state, plan, detections and
    body."""
    return tuple(
        Message(
            v.id,
            t,
            truth[v.id],
            v.output.trajectory,
            v.detections,
            (geometry[v.id].length, geometry[v.id].width),
            v.output.formation,
        )
        for v in steps_now
    )


@contextmanager
def garbage_between_steps() -> Iterator[Callable[[], None]]:
    """Python's cyclic garbage collector held to the gaps between steps for one run.

    Left automatic, a full collection can start inside any planning call and stop it for
    tens of milliseconds (the interaction suite on the quiet machine: 10 of 35 episodes had a
    solve above 50 ms with no fallback, none with the collector off).
    Inside the block automatic collection is off; the callable it yields collects the
    youngest generation (what the last step left) and is called between steps, after the
    planning calls; cycles that outlive it wait for the full collection that runs on leaving,
    after which the collector is as it was.
    Nothing computed changes: the collector frees memory, it never touches a value."""
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield lambda: gc.collect(0)
    finally:
        if was_enabled:
            gc.enable()
        gc.collect()
