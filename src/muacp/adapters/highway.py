"""A muacp fleet inside highway-env (optional extra ``muacp[highway]``, highway-env >= 1.12).

highway-env's own simulation moves the ground truth: its road network (rebuilt here with
the scenario's straight lanes, 3.7 m by default, both directions when the road is two-way),
its vehicle physics stepped at ``1/dt`` (simulation and policy frequency both ``1/dt``, one
physics step per control step) and its traffic (IDM / MOBIL vehicles, ``traffic:`` in the
scenario) as uncontrolled neighbours. The fleet's vehicles are highway-env controlled
vehicles driven by continuous actions (``MultiAgentAction`` of ``ContinuousAction``); what
the planners know comes from highway-env's state passed through muacp's perception and V2V
models (:class:`muacp.simulation.simulator.Simulator`), never from muacp's own plant.

highway-env's ``Vehicle.step`` is a kinematic bicycle about the centre with
``beta_h = atan(tan(delta_h) / 2)`` and rear-axle distance ``L / 2``, so its yaw rate is
``v sin(beta_h) / (L / 2)``; muacp's model, eq. (1)-(2), has ``v sin(beta) / lr`` with
``beta = atan(tan(delta) lr / (lf + lr))``. With muacp's default axles (``lr = 1.42 m``)
the same steering angle turns a highway-env car about 1.6x less. The adapter is the car's
steering actuator: by default (``steering = "matched"``) it sends the highway-env steering
angle whose yaw rate equals the one the planner commanded,
``sin(beta_h) = (L / 2) sin(beta) / lr`` (:func:`matched_steering`). What remains of the
mismatch (the slip angle of the velocity, a larger for the same yaw rate; highway-env's
collision impulses) is motion uncertainty the receding horizon absorbs: every step plans
from the measured state. ``steering = "raw"`` sends the planner's angle unchanged, to
measure the mismatch itself. Rain has no model in highway-env; the scenario's grip model
(:func:`muacp.uncertainty.motion.actuate`) degrades the commands before they are sent.
Speeds are kept ``>= 0`` as in muacp's plant (highway-env lets cars reverse).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")  # render off screen, no window, no audio
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
from highway_env.envs.common.abstract import AbstractEnv  # noqa: E402
from highway_env.road.lane import LineType, StraightLane  # noqa: E402
from highway_env.road.road import Road as HighwayRoad  # noqa: E402
from highway_env.road.road import RoadNetwork  # noqa: E402
from highway_env.vehicle.behavior import IDMVehicle  # noqa: E402
from highway_env.vehicle.kinematics import Vehicle  # noqa: E402

from muacp.config import Scenario  # noqa: E402
from muacp.models.road import Road  # noqa: E402
from muacp.models.vehicle import VehicleGeometry, slip_angle  # noqa: E402
from muacp.simulation.plant import Plant, TrafficVehicle  # noqa: E402
from muacp.uncertainty.motion import actuate  # noqa: E402

STEERING_MODES = ("matched", "raw")
FLEET_COLOURS = ((50, 200, 0), (0, 120, 255), (240, 160, 0), (200, 0, 200))
"""RGB of the fleets in highway-env's frames (traffic keeps highway-env's own colour)."""
ROAD_MARGIN = 200.0
"""Road built beyond the farthest a vehicle can reach in the episode [m]."""


@dataclass(frozen=True)
class HighwaySettings:
    """How the fleet runs in highway-env.

    :param steering: ``matched`` (send the yaw-rate-equivalent angle) or ``raw``
    :param record: keep highway-env's rendered frames (for :func:`write_gif`)
    :param screen: rendered frame size ``(width, height)`` [px]
    :param scaling: pixels per metre of the rendering [px/m]
    """

    steering: str = "matched"
    record: bool = False
    screen: tuple[int, int] = (900, 220)
    scaling: float = 6.0

    def __post_init__(self) -> None:
        if self.steering not in STEERING_MODES:
            raise ValueError(
                f"steering: must be one of {', '.join(STEERING_MODES)}, got {self.steering!r}"
            )


def matched_steering(delta: float, geometry: VehicleGeometry, highway_length: float) -> float:
    """The highway-env steering angle [rad] whose yaw rate equals muacp's for ``delta``.

    Solves ``sin(atan(tan(d) / 2)) / (L / 2) = sin(beta(delta)) / lr`` for ``d``.
    """
    s = (highway_length / 2.0) * math.sin(float(slip_angle(delta, geometry))) / geometry.lr
    s = max(-0.999, min(0.999, s))
    return math.atan(2.0 * math.tan(math.asin(s)))


def normalized_action(value: float, low: float, high: float) -> float:
    """Inverse of highway-env's ``lmap(action, [-1, 1], [low, high])``, clipped to [-1, 1]."""
    return float(np.clip(2.0 * (value - low) / (high - low) - 1.0, -1.0, 1.0))


def road_network(road: Road, x_min: float, x_max: float, speed_limit: float) -> RoadNetwork:
    """highway-env lanes for muacp's road: lane ``i`` centred at ``(i + 1/2) w``.

    Lanes in ``+x`` are edge ``("a", "b")`` with highway-env lane id = muacp lane index;
    oncoming lanes run ``x_max -> x_min`` on edge ``("b", "a")``. Outer edges and the
    centre line are continuous lines, lines between lanes of one direction are striped.
    """
    net = RoadNetwork()
    c, s, n = LineType.CONTINUOUS_LINE, LineType.STRIPED, LineType.NONE
    forward = [i for i in range(road.lanes) if road.direction(i) > 0]
    oncoming = [i for i in range(road.lanes) if road.direction(i) < 0]
    for k, i in enumerate(forward):
        y = road.lane_centre(i)
        lines = (c if k == 0 else s, c if k == len(forward) - 1 else n)
        lane = StraightLane([x_min, y], [x_max, y], road.lane_width, lines, speed_limit=speed_limit)
        net.add_lane("a", "b", lane)
    for k, i in enumerate(reversed(oncoming)):  # lateral axis points to -y on these lanes
        y = road.lane_centre(i)
        lines = (c if k == 0 else s, c if k == len(oncoming) - 1 else n)
        lane = StraightLane([x_max, y], [x_min, y], road.lane_width, lines, speed_limit=speed_limit)
        net.add_lane("b", "a", lane)
    return net


def highway_lane_index(road: Road, lane: int) -> tuple[str, str, int]:
    """highway-env's lane index of muacp ``lane`` in :func:`road_network`."""
    if road.direction(lane) > 0:
        forward = [i for i in range(road.lanes) if road.direction(i) > 0]
        return ("a", "b", forward.index(lane))
    oncoming = [i for i in range(road.lanes) if road.direction(i) < 0]
    return ("b", "a", list(reversed(oncoming)).index(lane))


def _sized(vehicle: Vehicle, length: float, width: float) -> Vehicle:
    """Give a highway-env vehicle its own body (class defaults are 5 x 2 m)."""
    vehicle.LENGTH = float(length)
    vehicle.WIDTH = float(width)
    vehicle.diagonal = float(np.hypot(length, width))
    return vehicle


class MuacpHighwayEnv(AbstractEnv):
    """highway-env environment of one muacp scenario: its road, the fleet at given start
    states as controlled vehicles, and the scenario's traffic."""

    def __init__(
        self,
        scenario: Scenario,
        start: Mapping[str, np.ndarray],
        settings: HighwaySettings,
        seed: int,
    ) -> None:
        self.scenario = scenario
        self.start = {i: np.asarray(z, dtype=float) for i, z in start.items()}
        self.settings = settings
        self.steer_range = self._steering_range()
        hz = 1.0 / scenario.dt
        if abs(hz - round(hz)) > 1e-9:
            raise ValueError(f"dt: highway-env needs 1/dt to be an integer [Hz], got {scenario.dt}")
        lim = scenario.limits
        config = {
            "observation": {
                "type": "MultiAgentObservation",
                "observation_config": {"type": "Kinematics"},
            },
            "action": {
                "type": "MultiAgentAction",
                "action_config": {
                    "type": "ContinuousAction",
                    "acceleration_range": [lim.a_min, lim.a_max],
                    "steering_range": list(self.steer_range),
                    "longitudinal": True,
                    "lateral": True,
                    "dynamical": False,
                    "clip": True,
                },
            },
            "controlled_vehicles": len(scenario.vehicles),
            "simulation_frequency": int(round(hz)),
            "policy_frequency": int(round(hz)),
            "screen_width": settings.screen[0],
            "screen_height": settings.screen[1],
            "scaling": settings.scaling,
            "centering_position": [0.4, 0.5],
            "offscreen_rendering": True,
        }
        self._seed = int(seed)
        super().__init__(config, render_mode="rgb_array" if settings.record else None)
        self.reset(seed=self._seed)

    def _steering_range(self) -> tuple[float, float]:
        """Steering range of the action [rad]: highway-env's default ``pi/4``, or wider when
        the matched angle of the largest muacp steering needs it."""
        lim = self.scenario.limits
        need = max(
            abs(matched_steering(lim.delta_max, v.geometry, v.geometry.length))
            for v in self.scenario.vehicles
        )
        half = max(math.pi / 4, need * 1.01, lim.delta_max * 1.01)
        return (-half, half)

    def _reset(self) -> None:
        sc = self.scenario
        xs = [float(z[0]) for z in self.start.values()]
        reach = sc.limits.v_max * sc.steps * sc.dt
        network = road_network(
            sc.road, min(xs) - reach - ROAD_MARGIN, max(xs) + reach + ROAD_MARGIN, sc.limits.v_max
        )
        self.road = HighwayRoad(network=network, np_random=self.np_random, record_history=False)
        fleets = sorted({v.fleet for v in sc.vehicles})
        self.controlled_vehicles = []
        for spec in sc.vehicles:
            z = self.start[spec.id]
            vehicle = self.action_type.vehicle_class(
                self.road, [float(z[0]), float(z[1])], float(z[2]), float(z[3])
            )
            _sized(vehicle, spec.geometry.length, spec.geometry.width)
            vehicle.color = FLEET_COLOURS[fleets.index(spec.fleet) % len(FLEET_COLOURS)]
            self.controlled_vehicles.append(vehicle)
            self.road.vehicles.append(vehicle)
        traffic = sc.traffic
        lanes = traffic.lanes if traffic.lanes is not None else tuple(range(sc.road.lanes))
        for _ in range(traffic.vehicles):
            lane = int(self.np_random.choice(lanes))
            _from, _to, lane_id = highway_lane_index(sc.road, lane)
            vehicle = IDMVehicle.create_random(
                self.road,
                speed=float(self.np_random.uniform(*traffic.speed)),
                lane_from=_from,
                lane_to=_to,
                lane_id=lane_id,
                spacing=traffic.spacing,
            )
            vehicle.randomize_behavior()
            self.road.vehicles.append(vehicle)

    def _reward(self, action: Any) -> float:
        return 0.0

    def _rewards(self, action: Any) -> dict[str, float]:
        return {}

    def _is_terminated(self) -> bool:
        return False

    def _is_truncated(self) -> bool:
        return False


def vehicle_state(vehicle: Vehicle) -> np.ndarray:
    """muacp state ``[x, y, phi, v]`` of a highway-env vehicle (same axes and angles)."""
    return np.array(
        [vehicle.position[0], vehicle.position[1], vehicle.heading, vehicle.speed], dtype=float
    )


class HighwayPlant(Plant):
    """The ground truth of a muacp episode, moved by highway-env."""

    name = "highway"

    def __init__(self, scenario: Scenario, settings: HighwaySettings | None = None) -> None:
        self.scenario = scenario
        self.settings = settings or HighwaySettings()
        self.env: MuacpHighwayEnv | None = None
        self.frames: list[np.ndarray] = []
        self._crashed: dict[str, int] = {}
        self._traffic_crashed: set[str] = set()
        self._step = 0

    @property
    def fleet(self) -> dict[str, Vehicle]:
        assert self.env is not None
        return {
            spec.id: v
            for spec, v in zip(self.scenario.vehicles, self.env.controlled_vehicles, strict=True)
        }

    def reset(
        self, states: Mapping[str, np.ndarray], rng: np.random.Generator
    ) -> dict[str, np.ndarray]:
        self.close()
        seed = int(rng.integers(2**31 - 1))
        self.env = MuacpHighwayEnv(self.scenario, states, self.settings, seed)
        self.frames = []
        self._crashed, self._traffic_crashed, self._step = {}, set(), 0
        self._record()
        return {i: vehicle_state(v) for i, v in self.fleet.items()}

    def action(self, vehicle_id: str, command: np.ndarray, speed: float) -> np.ndarray:
        """Normalized highway-env action ``[a, steering]`` for a muacp command."""
        assert self.env is not None
        sc = self.scenario
        geometry = sc.vehicle(vehicle_id).geometry
        a, delta = float(command[0]), float(command[1])
        a = max(a, -speed / sc.dt)  # stop, do not reverse
        if self.settings.steering == "matched":
            delta = matched_steering(delta, geometry, geometry.length)
        low, high = self.env.steer_range
        return np.array(
            [
                normalized_action(a, sc.limits.a_min, sc.limits.a_max),
                normalized_action(delta, low, high),
            ]
        )

    def step(
        self, commands: Mapping[str, np.ndarray], time: float, rng: np.random.Generator
    ) -> dict[str, np.ndarray]:
        assert self.env is not None
        sc = self.scenario
        fleet = self.fleet
        actions = []
        for vid, vehicle in fleet.items():
            applied = actuate(np.asarray(commands[vid], float), time, sc.weather, sc.limits, rng)
            actions.append(self.action(vid, applied, float(vehicle.speed)))
        self.env.step(tuple(actions))
        self._step += 1
        for vid, vehicle in fleet.items():
            vehicle.speed = max(float(vehicle.speed), 0.0)
            if vehicle.crashed and vid not in self._crashed:
                self._crashed[vid] = self._step
        for tid, vehicle in self._traffic_vehicles().items():
            if vehicle.crashed:
                self._traffic_crashed.add(tid)
        self._record()
        return {i: vehicle_state(v) for i, v in fleet.items()}

    def _traffic_vehicles(self) -> dict[str, Vehicle]:
        assert self.env is not None
        own = {id(v) for v in self.env.controlled_vehicles}
        others = [v for v in self.env.road.vehicles if id(v) not in own]
        return {f"hw{k}": v for k, v in enumerate(others)}

    def traffic(self) -> dict[str, TrafficVehicle]:
        return {
            tid: TrafficVehicle(
                vehicle_state(v),
                VehicleGeometry(length=v.LENGTH, width=v.WIDTH, lf=v.LENGTH / 2, lr=v.LENGTH / 2),
            )
            for tid, v in self._traffic_vehicles().items()
        }

    def events(self) -> dict[str, Any]:
        """highway-env's own ``crashed`` flags: the fleet vehicles that crashed (with the step
        it first showed) and the traffic vehicles that did."""
        return {
            "crashed": sorted(self._crashed),
            "crashed_at_step": dict(sorted(self._crashed.items())),
            "traffic_crashed": sorted(self._traffic_crashed),
            "steering": self.settings.steering,
        }

    def _record(self) -> None:
        if self.settings.record and self.env is not None:
            frame = self.env.render()
            if frame is not None:
                self.frames.append(np.asarray(frame, dtype=np.uint8))

    def close(self) -> None:
        if self.env is not None:
            self.env.close()
            self.env = None


def write_gif(frames: list[np.ndarray], path: Path, dt: float, every: int = 2) -> Path:
    """Write every ``every``-th frame as an animated GIF playing in real time."""
    from PIL import Image

    if not frames:
        raise ValueError("gif: no frames were recorded")
    images = [Image.fromarray(f) for f in frames[::every]]
    images[0].save(
        path,
        save_all=True,
        append_images=images[1:],
        duration=int(round(1000 * dt * every)),
        loop=0,
        optimize=False,
    )
    return Path(path)
