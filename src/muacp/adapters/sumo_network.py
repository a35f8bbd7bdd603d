"""A muacp fleet on a user's SUMO network among SUMO's own demand (extra ``muacp[sumo]``).

:class:`SumoNetworkPlant` is :class:`~muacp.adapters.sumo.SumoPlant` on the network of the
scenario's ``sumo`` block (:class:`~muacp.models.network.SumoNetwork`) instead of a generated
straight road. The road is the one :func:`muacp.adapters.sumo_road.network_road` reads from
that network; the scenario must carry it (:func:`muacp.adapters.sumo_road.scenario_on_network`,
which ``muacp run`` applies).

**The fleet** is stepped in the road's curvilinear frame by muacp's own model, as in the 2D
simulator; every step each vehicle's pose goes to the world (``Road.to_world``) and is
placed in SUMO there (``moveToXY``, speed set, SUMO's own car following off), on a route
along the road's edges from the edge it starts on.

**The traffic** is SUMO's demand (``sumo.routes``, or the route files of ``sumo.sumocfg``),
driven by SUMO's models. SUMO first runs it alone for ``sumo.warmup`` seconds; cars closer
than ``sumo.clearance`` to a fleet vehicle's start are then removed, and the fleet is
placed. muacp sees SUMO's cars through perception only (they send no V2V). Its episode has a
fixed set of traffic vehicles, while SUMO's cars come and go, so the cars are tracked in
**slots**: ``sumo.tracked`` per body size (the sizes of the vehicle types SUMO has loaded,
:func:`body_sizes`). Each step the cars within ``sumo.range`` of the fleet hold slots, the
nearest first (:func:`assign_slots`); a car keeps its slot while it stays in range; an
unused slot is parked far off the road (:func:`parked_state`), out of every sensor's and
planner's reach. ``plant_events`` counts the most slots used at once and the cars in range
that found no slot.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from muacp.adapters.sumo import LANE_CHANGE_DURATION, SumoPlant, SumoSettings
from muacp.adapters.sumo_net import sumo_to_muacp
from muacp.adapters.sumo_road import NetworkRoad, network_road
from muacp.adapters.sumo_scenario import check_reach, same_road
from muacp.config import Scenario
from muacp.models.vehicle import VehicleGeometry
from muacp.simulation.plant import TrafficVehicle

FLEET_TYPE = "muacp_fleet"
"""SUMO vehicle type of the fleet's vehicles."""
SKIPPED_TYPES = (
    "DEFAULT_PEDTYPE",
    "DEFAULT_BIKETYPE",
    "DEFAULT_TAXITYPE",
    "DEFAULT_RAILTYPE",
    "DEFAULT_CONTAINERTYPE",
)
"""SUMO's built-in types that no road demand uses (no slots for them)."""
PARK_S = -800.0
"""Arc length of the first parked slot, behind the road's start [m]."""
PARK_D = -500.0
"""Offset of the parked slots, far right of the road [m]."""


def parked_state(slot: int) -> np.ndarray:
    """The road-frame state of unused slot ``slot``: standing far off the road, each slot
    10 m from the next."""
    return np.array([PARK_S - 10.0 * slot, PARK_D, 0.0, 0.0])


def body_sizes(types: Mapping[str, tuple[float, float]]) -> list[tuple[float, float]]:
    """The distinct ``(length, width)`` [m] of SUMO vehicle types ``types`` (id -> size),
    longest first, SUMO's built-in non-road types and muacp's own left out."""
    sizes = {
        (round(length, 3), round(width, 3))
        for name, (length, width) in types.items()
        if name not in SKIPPED_TYPES and name != FLEET_TYPE
    }
    return sorted(sizes, reverse=True)


def size_group(size: tuple[float, float], sizes: Sequence[tuple[float, float]]) -> int:
    """Index in ``sizes`` of a car of ``size``: its own, else the smallest that holds it,
    else the largest."""
    size = (round(size[0], 3), round(size[1], 3))
    if size in sizes:
        return list(sizes).index(size)
    holds = [k for k, s in enumerate(sizes) if s[0] >= size[0] and s[1] >= size[1]]
    return max(holds, key=lambda k: (-sizes[k][0] * sizes[k][1], k)) if holds else 0


def assign_slots(
    slots: Sequence[str | None], distance: Mapping[str, float], reach: float
) -> tuple[list[str | None], int]:
    """The cars that hold ``slots`` next: a holder still within ``reach`` [m] (its entry
    of ``distance``, car id -> distance to the fleet [m]) keeps its slot, free slots go to
    the nearest cars in reach without one. Returns the slots and how many cars in reach
    found none."""
    near = {car for car, d in distance.items() if d <= reach}
    out = [car if car in near else None for car in slots]
    waiting = sorted(near - set(out), key=lambda car: (distance[car], car))
    free = [k for k, car in enumerate(out) if car is None]
    for k, car in zip(free, waiting, strict=False):
        out[k] = car
    return out, max(0, len(waiting) - len(free))


class SumoNetworkPlant(SumoPlant):
    """The ground truth of a muacp episode on a user's SUMO network (module docstring)."""

    name = "sumo"

    def __init__(
        self,
        scenario: Scenario,
        settings: SumoSettings | None = None,
        network: NetworkRoad | None = None,
    ) -> None:
        super().__init__(scenario, settings)
        sumo = scenario.sumo
        if sumo.net is None:
            raise ValueError("sumo.net: the scenario's network is not resolved (a file path)")
        self.network = network or network_road(sumo.net, sumo.edge or "")
        if not same_road(scenario.road, self.network.road):
            raise ValueError(
                f"road: not the road of sumo.net (edge {sumo.edge}); muacp run reads it from "
                "the network, muacp import sumo writes it into a scenario"
            )
        check_reach(scenario, self.network.length)
        self._sizes: list[tuple[float, float]] = []
        self._slots: list[str | None] = []
        self._group: list[int] = []
        self._states: dict[str, np.ndarray] = {}
        self._counts = {"cleared": 0, "most_tracked": 0, "untracked": 0, "seen": 0}
        self._seen: set[str] = set()

    # -- starting SUMO ------------------------------------------------------------------
    def _options(self, net: Path, seed: int) -> list[str]:
        sumo = self.scenario.sumo
        files = ["--net-file", str(net)]
        if sumo.sumocfg is not None:
            files = ["--configuration-file", sumo.sumocfg, *files]
        if sumo.routes:
            files += ["--route-files", ",".join(sumo.routes)]
        return [
            *files,
            "--step-length", f"{self.scenario.dt}",
            "--seed", str(seed),
            "--no-step-log", "true",
            "--no-warnings", "true",
            "--time-to-teleport", "-1",
            "--collision.action", "warn",
            "--collision.mingap-factor", "0",
            "--lanechange.duration", f"{LANE_CHANGE_DURATION}",
        ]  # fmt: skip

    def reset(
        self, states: Mapping[str, np.ndarray], rng: np.random.Generator
    ) -> dict[str, np.ndarray]:
        self.close()
        sc = self.scenario
        self._seed = int(rng.integers(2**31 - 1))
        assert sc.sumo.net is not None
        self._api = self._start(Path(sc.sumo.net), self._seed)
        api = self._api
        for _ in range(round(sc.sumo.warmup / sc.dt)):
            api.simulationStep()
        types = {
            t: (api.vehicletype.getLength(t), api.vehicletype.getWidth(t))
            for t in api.vehicletype.getIDList()
        }
        self._sizes = body_sizes(types) or [(5.0, 1.8)]
        n = sc.sumo.tracked
        self._group = [g for g in range(len(self._sizes)) for _ in range(n)]
        self._slots = [None] * len(self._group)
        self._traffic_ids = [f"sumo{k}" for k in range(len(self._group))]
        self._truth = {i: np.array(z, dtype=float) for i, z in states.items()}
        self._counts = dict.fromkeys(self._counts, 0)
        self._seen = set()
        api.vehicletype.copy("DEFAULT_VEHTYPE", FLEET_TYPE)
        for k in range(len(self.network.edges)):
            api.route.add(f"muacp_road{k}", list(self.network.edges[k:]))
        self._clear_starts()
        for vid in self._truth:
            self._add_fleet(vid)
        self._collisions, self._pose_error = set(), 0.0
        self._place_fleet()
        self._advance()
        missing = set(self._truth) - set(api.vehicle.getIDList())
        if missing:
            raise RuntimeError(f"sumo: could not insert {', '.join(sorted(missing))}")
        return {i: z.copy() for i, z in self._truth.items()}

    def _world(self, z: np.ndarray) -> np.ndarray:
        """World pose ``[X, Y, psi]`` of road-frame state ``z``."""
        return self.scenario.road.to_world(np.asarray(z, float)[:3])

    def _clear_starts(self) -> None:
        """Remove SUMO's cars near the fleet's start (module docstring)."""
        api = self._api
        starts = np.array([self._world(z)[:2] for z in self._truth.values()])
        for car in api.vehicle.getIDList():
            xf, yf = api.vehicle.getPosition(car)
            angle, length = api.vehicle.getAngle(car), api.vehicle.getLength(car)
            centre = np.asarray(sumo_to_muacp(xf, yf, angle, length)[:2])
            if np.min(np.hypot(*(starts - centre).T)) < self.scenario.sumo.clearance:
                api.vehicle.remove(car)
                self._counts["cleared"] += 1

    def _add_fleet(self, vid: str) -> None:
        api, road, z = self._api, self.scenario.road, self._truth[vid]
        lane = road.lane_of(float(z[1]))
        where = self.network.sumo_lane(lane, float(z[0]))
        edge, index = where if where is not None else (self.network.edges[0], 0)
        route = f"muacp_road{self.network.edges.index(edge)}"
        api.vehicle.add(vid, route, FLEET_TYPE, depart="now", departLane=str(index))
        api.vehicle.setLength(vid, self.geometry[vid].length)
        api.vehicle.setWidth(vid, self.geometry[vid].width)
        api.vehicle.setSpeedMode(vid, 0)
        api.vehicle.setLaneChangeMode(vid, 0)

    # -- stepping -----------------------------------------------------------------------
    def _after_step(self, fleet_xy: np.ndarray) -> None:
        """After each SUMO step, the slots follow SUMO's cars."""
        self._track(fleet_xy)

    def _track(self, fleet_xy: np.ndarray) -> None:
        """Fill the slots from SUMO's cars now (module docstring)."""
        api, road = self._api, self.scenario.road
        cars = [c for c in api.vehicle.getIDList() if c not in self._truth]
        poses, distance, group = {}, {}, {}
        for car in cars:
            length = api.vehicle.getLength(car)
            xf, yf = api.vehicle.getPosition(car)
            heading = math.radians(90.0 - api.vehicle.getAngle(car))
            pose = np.array(sumo_to_muacp(xf, yf, api.vehicle.getAngle(car), length, heading))
            poses[car] = (pose, api.vehicle.getSpeed(car))
            distance[car] = float(np.min(np.hypot(*(fleet_xy - pose[:2]).T)))
            group[car] = size_group((length, api.vehicle.getWidth(car)), self._sizes)
        untracked = 0
        for g in range(len(self._sizes)):
            index = [k for k, h in enumerate(self._group) if h == g]
            mine = {c: d for c, d in distance.items() if group[c] == g}
            reach = self.scenario.sumo.range
            held, left = assign_slots([self._slots[k] for k in index], mine, reach)
            for k, car in zip(index, held, strict=True):
                self._slots[k] = car
            untracked += left
        used = [car for car in self._slots if car is not None]
        self._seen.update(used)
        self._counts["most_tracked"] = max(self._counts["most_tracked"], len(used))
        self._counts["untracked"] = max(self._counts["untracked"], untracked)
        self._counts["seen"] = len(self._seen)
        states = {tid: parked_state(k) for k, tid in enumerate(self._traffic_ids)}
        held = [(tid, car) for tid, car in zip(self._traffic_ids, self._slots, strict=True) if car]
        if held:  # one projection for every tracked car
            world = np.array([[*poses[car][0], poses[car][1]] for _, car in held])
            for (tid, _), z in zip(held, road.to_frenet(world), strict=True):
                states[tid] = np.asarray(z, dtype=float)
        self._states = states

    def traffic(self) -> dict[str, TrafficVehicle]:
        """SUMO's cars in their slots, in the road's frame (module docstring)."""
        out = {}
        for k, tid in enumerate(self._traffic_ids):
            length, width = self._sizes[self._group[k]]
            geometry = VehicleGeometry(length=length, width=width, lf=length / 2, lr=length / 2)
            out[tid] = TrafficVehicle(self._states[tid].copy(), geometry)
        return out

    def events(self) -> dict[str, Any]:
        """The base plant's events, the network's edges, the slots' counts."""
        out = super().events()
        out.update(
            {
                "traffic_spawned": self._counts["seen"],
                "sumo_edges": list(self.network.edges),
                "sumo_slots": len(self._slots),
                "sumo_most_tracked": self._counts["most_tracked"],
                "sumo_untracked": self._counts["untracked"],
                "sumo_cleared": self._counts["cleared"],
            }
        )
        return out
