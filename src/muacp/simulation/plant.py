"""The world the fleet drives in: what moves the ground truth.

A :class:`Plant` takes the fleet's commands each step and returns where the vehicles really
are. The embedded one, :class:`KinematicPlant`, is the paper's own model: the commanded
inputs pass through the road's grip (rain, :func:`muacp.uncertainty.motion.actuate`), are
clipped to the actuator ranges of eq. (8), and move the exact kinematic bicycle, eq. (2),
by ``dt``; speed is kept ``>= 0`` (a braking car stops, it does not reverse). Its traffic
are the scenario's human-driven vehicles (:mod:`muacp.simulation.humans`: IDM and MOBIL
drivers, placed at reset from the run's start stream) and its recorded vehicles, replayed
(:mod:`muacp.simulation.replay`). Outside
simulators (:mod:`muacp.adapters`) implement the same interface and may add uncontrolled
traffic, which the fleet perceives like any other vehicle but never hears over V2V.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from muacp.config import Scenario
from muacp.models.vehicle import VehicleGeometry, exact_step, frenet_step
from muacp.simulation.humans import HumanTraffic, place_humans
from muacp.simulation.replay import Replay
from muacp.uncertainty.motion import actuate


@dataclass(frozen=True)
class TrafficVehicle:
    """An uncontrolled vehicle of the plant's own traffic.

    :param state: ground truth ``[x, y, phi, v]`` in muacp's road frame
    :param geometry: its body [m]
    """

    state: np.ndarray
    geometry: VehicleGeometry


def kinematic_step(
    scenario: Scenario,
    geometry: Mapping[str, VehicleGeometry],
    states: Mapping[str, np.ndarray],
    commands: Mapping[str, np.ndarray],
    time: float,
    rng: np.random.Generator,
) -> dict[str, np.ndarray]:
    """One ``dt`` of the paper's vehicle model for every vehicle of ``states``: the commands
    through the grip (:func:`muacp.uncertainty.motion.actuate`, clipped to eq. 8), the exact
    bicycle of eq. (2), speed kept ``>= 0``. Plants that move the fleet by muacp's own model
    (the 2D simulator, SUMO) share it. On a curved road the states are curvilinear and the
    bicycle is stepped in that frame (:func:`muacp.models.vehicle.frenet_step`, the
    curvature taken at the vehicle's arc length)."""
    new = {}
    road = scenario.road
    for vid, z in states.items():
        applied = actuate(
            np.asarray(commands[vid], float), time, scenario.weather, scenario.limits, rng
        )
        if road.curved:
            kappa = float(road.curvature(float(z[0])))
            z_next = frenet_step(z, applied, geometry[vid], scenario.dt, kappa)
        else:
            z_next = exact_step(z, applied, geometry[vid], scenario.dt)
        z_next[3] = max(z_next[3], 0.0)
        new[vid] = z_next
    return new


class Plant(ABC):
    """Moves the ground truth of the fleet (and of any traffic the plant owns)."""

    name: ClassVar[str] = "abstract"

    @abstractmethod
    def reset(
        self, states: Mapping[str, np.ndarray], rng: np.random.Generator
    ) -> dict[str, np.ndarray]:
        """Place the fleet at ``states`` and return the ground truth the plant really has."""

    @abstractmethod
    def step(
        self, commands: Mapping[str, np.ndarray], time: float, rng: np.random.Generator
    ) -> dict[str, np.ndarray]:
        """Apply the commands ``[a, delta]`` for one ``dt`` and return the new ground truth.

        :param time: time at the start of the step [s]
        """

    def traffic(self) -> dict[str, TrafficVehicle]:
        """The uncontrolled vehicles now (none by default); ids never clash with the fleet's."""
        return {}

    def events(self) -> dict[str, Any]:
        """Facts the plant itself reports for ``result.json`` (e.g. its own crash flags)."""
        return {}

    def close(self) -> None:
        """Release what the plant holds (windows, connections); nothing by default."""
        return None


class KinematicPlant(Plant):
    """The embedded 2D simulator: exact kinematic bicycle with the rain grip model, and the
    scenario's human-driven vehicles as its traffic."""

    name = "2d"

    def __init__(self, scenario: Scenario) -> None:
        self.scenario = scenario
        self.geometry = {v.id: v.geometry for v in scenario.vehicles}
        self._truth: dict[str, np.ndarray] = {}
        self.humans: HumanTraffic | None = None
        self._unplaced = 0
        self.replay = Replay(scenario.recorded, scenario.replay) if scenario.recorded else None
        self._time = 0.0

    @property
    def has_humans(self) -> bool:
        """The scenario has human-driven vehicles (``role: HV`` or a ``traffic:`` block)."""
        return bool(self.scenario.humans) or self.scenario.traffic.active

    def reset(
        self, states: Mapping[str, np.ndarray], rng: np.random.Generator
    ) -> dict[str, np.ndarray]:
        self._truth = {i: np.array(z, dtype=float) for i, z in states.items()}
        self.humans = None
        self._time = 0.0
        if self.replay is not None:
            self.replay = Replay(self.scenario.recorded, self.scenario.replay)
        if self.has_humans:  # only then is the start stream drawn from here
            starts, self._unplaced = place_humans(self.scenario, self._truth, rng)
            self.humans = HumanTraffic(self.scenario, starts)
        return {i: z.copy() for i, z in self._truth.items()}

    def step(
        self, commands: Mapping[str, np.ndarray], time: float, rng: np.random.Generator
    ) -> dict[str, np.ndarray]:
        before = self._truth
        if self.replay is not None and self.replay.reactive:  # what is ahead of them now
            seen = {
                i: (z, self.geometry[i].length, self.geometry[i].width) for i, z in before.items()
            }
            if self.humans is not None:
                hg = self.humans.geometry
                for i, z in self.humans.states().items():
                    seen[i] = (z, hg[i].length, hg[i].width)
            self.replay.step(time, self.scenario.dt, seen)
        self._truth = kinematic_step(self.scenario, self.geometry, self._truth, commands, time, rng)
        if self.humans is not None:  # they decide on the states at the start of the step
            self.humans.step(before, self.geometry, time)
        self._time = time + self.scenario.dt
        return {i: z.copy() for i, z in self._truth.items()}

    def traffic(self) -> dict[str, TrafficVehicle]:
        out = {}
        if self.humans is not None:
            geometry = self.humans.geometry
            out = {i: TrafficVehicle(z, geometry[i]) for i, z in self.humans.states().items()}
        if self.replay is not None:
            geometry = self.replay.geometry
            for i, z in self.replay.states(self._time).items():
                out[i] = TrafficVehicle(z, geometry[i])
        return out

    def events(self) -> dict[str, Any]:
        """With humans: their contacts among themselves (``human_collisions``, ``[a, b, t]``)
        and the traffic cars that found no start place (``traffic_unplaced``)."""
        if self.humans is None:
            return {"human_collisions": []} if self.replay is not None else {}
        return {
            "human_collisions": [list(c) for c in self.humans.contacts],
            "traffic_unplaced": self._unplaced,
        }
