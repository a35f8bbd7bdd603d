"""The closed loop: observe -> plan -> act -> propagate -> record.

Ground truth moves with the exact kinematic bicycle, eq. (2), at ``dt``; inputs are clipped
to the actuator ranges of eq. (8) and speed is kept ``>= 0`` (a braking car stops, it does
not reverse). The simulator talks to planners only through
:class:`muacp.planning.interface.Planner`; it knows nothing of how they plan.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from tqdm import tqdm

from muacp.config import Scenario
from muacp.models.vehicle import exact_step
from muacp.planning.interface import Message, Planner, PlannerInput, PlannerOutput
from muacp.simulation.sensing import Channel, Perception, PerfectChannel, PerfectPerception


@dataclass(frozen=True)
class VehicleStep:
    """One vehicle at one step: the state it was in and what its planner did."""

    id: str
    state: np.ndarray
    output: PlannerOutput


@dataclass(frozen=True)
class StepRecord:
    """Everything that happened at step ``step`` (time ``step * dt``)."""

    step: int
    vehicles: tuple[VehicleStep, ...]


@dataclass(frozen=True)
class Episode:
    """A finished run.

    :param scenario: the scenario that ran
    :param method: the planning method's name
    :param seed: the seed of the run's random streams
    :param records: one record per step
    :param final: ground-truth states after the last step
    """

    scenario: Scenario
    method: str
    seed: int
    records: tuple[StepRecord, ...]
    final: Mapping[str, np.ndarray]

    @property
    def ids(self) -> tuple[str, ...]:
        return tuple(v.id for v in self.scenario.vehicles)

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


class Simulator:
    """Runs one episode of a scenario with one planner per vehicle."""

    def __init__(
        self,
        scenario: Scenario,
        perception: Perception | None = None,
        channel: Channel | None = None,
    ) -> None:
        self.scenario = scenario
        self.perception = perception or PerfectPerception()
        self.channel = channel or PerfectChannel()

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
        rng = np.random.default_rng(seed)
        ids = tuple(v.id for v in sc.vehicles)
        geometry = {v.id: v.geometry for v in sc.vehicles}
        truth = {i: initial_state(sc, i) for i in ids}
        last_input = {i: np.zeros(2) for i in ids}
        broadcasts: tuple[Message, ...] = ()
        lim = sc.limits
        records = []
        n_steps = sc.steps if steps is None else steps
        for t in tqdm(
            range(n_steps),
            desc=f"{sc.name} [{method}]",
            unit="step",
            disable=not progress,
            leave=False,
        ):
            outputs = {}
            for i in ids:
                inp = PlannerInput(
                    step=t,
                    ego=truth[i].copy(),
                    last_input=last_input[i].copy(),
                    detections=self.perception.detect(i, truth, geometry, rng),
                    messages=self.channel.deliver(i, broadcasts, rng),
                )
                outputs[i] = planners[i].plan(inp)
            records.append(StepRecord(t, tuple(VehicleStep(i, truth[i], outputs[i]) for i in ids)))
            broadcasts = tuple(Message(i, t, truth[i], outputs[i].trajectory) for i in ids)
            new_truth = {}
            for i in ids:
                a, delta = outputs[i].control
                u = np.array(
                    [
                        np.clip(a, lim.a_min, lim.a_max),
                        np.clip(delta, -lim.delta_max, lim.delta_max),
                    ]
                )
                z = exact_step(truth[i], u, geometry[i], sc.dt)
                z[3] = max(z[3], 0.0)
                new_truth[i] = z
                last_input[i] = u
            truth = new_truth
        return Episode(sc, method, seed, tuple(records), truth)
