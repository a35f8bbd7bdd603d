"""A muacp fleet in CARLA (optional extra ``muacp[carla]``, the ``carla`` 0.9.16 client).

Frames, lanes and the road's height: :mod:`muacp.adapters.carla_lanes` (its names, and
those of :mod:`muacp.adapters.carla_control`, are importable from here too).

Control (steering, pedals, weather): :mod:`muacp.adapters.carla_control`; ``max_steer``
comes from the vehicle's physics, read once at spawn.

The live :class:`CarlaPlant` (synchronous mode, ``fixed_delta_seconds = dt``, Town04)
spawns the fleet on the road's surface (height and pitch of the recorded waypoints), the
scenario's ``traffic:`` as Traffic Manager autopilots placed by
:func:`muacp.adapters.traffic.traffic_starts` (their desired speed the drawn one), and
moves the spectator behind the fleet every step. Everything but the connection is tested
offline against a fake map with CARLA's lane-id rules.
"""

from __future__ import annotations

import logging
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from muacp.adapters.carla_control import (
    DEFAULT_MAX_STEER,
    RAIN_FULL,
    PedalCommand,
    SpeedController,
    delta_from_steer,
    rain_weather,
    steer_from_delta,
    vehicle_control,
)
from muacp.adapters.carla_lanes import (
    LaneMap,
    RoadFrame,
    WaypointRecord,
    carla_to_muacp,
    cross_section,
    ground_at,
    lane_tracks,
    muacp_to_carla,
    road_from_waypoints,
    spectator_pose,
)
from muacp.adapters.traffic import TrafficStart, traffic_starts
from muacp.config import Scenario
from muacp.models.road import Road
from muacp.models.vehicle import VehicleGeometry
from muacp.simulation.plant import Plant, TrafficVehicle

__all__ = [
    "DEFAULT_MAX_STEER",
    "RAIN_FULL",
    "CarlaPlant",
    "CarlaSettings",
    "LaneMap",
    "PedalCommand",
    "RoadFrame",
    "SpeedController",
    "WaypointRecord",
    "carla_to_muacp",
    "cross_section",
    "delta_from_steer",
    "ground_at",
    "lane_tracks",
    "muacp_to_carla",
    "rain_weather",
    "road_from_waypoints",
    "spectator_pose",
    "steer_from_delta",
    "vehicle_control",
]

SPAWN_CLEARANCE = 0.3
"""Height above the road a vehicle is spawned at (it settles in the first tick) [m]."""

log = logging.getLogger(__name__)


# -- the live plant -----------------------------------------------------------------------
@dataclass(frozen=True)
class CarlaSettings:
    """Where and how to run in CARLA.

    :param host: server host (default: ``CARLA_HOST`` or localhost)
    :param port: server port
    :param town: map to load
    :param anchor: a CARLA location ``(x, y)`` on the straight stretch to use (default: the
        first spawn point whose lanes make a straight road like the scenario's)
    :param blueprint: vehicle blueprint of the fleet
    :param traffic_blueprint: vehicle blueprint of the traffic
    :param traffic_manager_port: port of CARLA's Traffic Manager (drives the traffic)
    :param follow: move the spectator behind the fleet every step
    :param timeout: client timeout [s]
    """

    host: str | None = None
    port: int = 2000
    town: str = "Town04"
    anchor: tuple[float, float] | None = None
    blueprint: str = "vehicle.tesla.model3"
    traffic_blueprint: str = "vehicle.audi.a2"
    traffic_manager_port: int = 8000
    follow: bool = True
    timeout: float = 10.0


def _widths(road: Road) -> str:
    """The lane width of ``road``, or its lanes' widths bottom to top, as text [m]."""
    if road.uniform:
        return f"{road.lane_width}"
    return "/".join(f"{w:g}" for w in road.lane_widths or ())


def connect(carla: Any, settings: CarlaSettings) -> tuple[Any, Any]:
    """The client and world of a CARLA server, with ``settings.town`` loaded.

    :raises ValueError: no server answers
    """
    host = settings.host or os.environ.get("CARLA_HOST", "localhost")
    try:
        client = carla.Client(host, settings.port)
        client.set_timeout(settings.timeout)
        world = client.get_world()
        if not world.get_map().name.endswith(settings.town):
            world = client.load_world(settings.town)
    except RuntimeError as exc:
        raise ValueError(
            f"--sim carla: no CARLA server at {host}:{settings.port} ({exc})"
        ) from None
    return client, world


class CarlaPlant(Plant):
    """Ground truth moved by a CARLA server in synchronous mode (never run here: no server;
    its calls are tested against a fake client)."""

    name = "carla"

    def __init__(
        self, scenario: Scenario, settings: CarlaSettings | None = None, carla: Any = None
    ) -> None:
        if carla is None:
            try:
                import carla
            except ImportError:
                raise ValueError(
                    "--sim carla: needs the CARLA client; install it with: "
                    "pip install 'muacp[carla]'"
                ) from None
        self.carla = carla
        self.scenario = scenario
        self.settings = settings or CarlaSettings()
        self.client, self.world = connect(carla, self.settings)
        self.actors: dict[str, Any] = {}
        self.traffic_actors: dict[str, Any] = {}
        self._traffic_speed: dict[str, float] = {}
        self.sensors: list[Any] = []
        self.collisions: dict[str, int] = {}
        self.controllers: dict[str, SpeedController] = {}
        self.max_steer: dict[str, float] = {}
        self.lane_map: LaneMap | None = None
        self.traffic_manager: Any = None
        self._original_settings = self.world.get_settings()
        self._step = 0
        self._rain: float | None = None

    def _driving(self, waypoint: Any) -> bool:
        return waypoint.lane_type == self.carla.LaneType.Driving

    def _stretch(self, ahead: float = 0.0) -> LaneMap:
        """The straight stretch the fleet drives on: from the anchor when one is set, else
        the first spawn point whose lanes form a straight road like the scenario's; long
        enough for the episode beyond ``ahead`` [m] (the farthest start)."""
        sc = self.scenario
        cmap = self.world.get_map()
        if self.settings.anchor is not None:
            x, y = self.settings.anchor
            starts = [cmap.get_waypoint(self.carla.Location(x=x, y=y, z=0.0))]
        else:
            starts = [cmap.get_waypoint(p.location) for p in cmap.get_spawn_points()]
        length = (
            max(ahead, *(v.x for v in sc.vehicles)) + sc.limits.v_max * sc.steps * sc.dt + 100.0
        )
        back = max(0.0, -min(v.x for v in sc.vehicles)) + 30.0  # the fleet starts behind x=0
        problem = "no spawn point"
        for start in starts:
            tracks = lane_tracks(start, sc.road, length, self._driving, back)
            if len(tracks) != sc.road.lanes:
                problem = f"{len(tracks)} driving lanes fit the scenario's road"
                continue
            try:
                lane_map = road_from_waypoints(tracks, level_with=WaypointRecord.of(start))
            except ValueError as exc:
                problem = str(exc)
                continue
            road = lane_map.road
            if road == sc.road or (
                (road.lanes, road.oncoming_lanes) == (sc.road.lanes, sc.road.oncoming_lanes)
                and all(
                    math.isclose(road.width_of(k), sc.road.width_of(k), abs_tol=0.3)
                    for k in range(road.lanes)
                )
            ):
                return lane_map
            problem = f"{road.lanes} lanes of {road.lane_width:.2f} m"
        raise ValueError(
            f"road: no straight stretch of {sc.road.lanes} lanes of {_widths(sc.road)} m on "
            f"{self.settings.town} (last candidate: {problem})"
        )

    def _transform(self, z: np.ndarray) -> Any:
        """The CARLA transform of muacp state ``z``: on the road's surface (its height plus
        :data:`SPAWN_CLEARANCE`, its pitch along the car)."""
        assert self.lane_map is not None
        carla = self.carla
        x, y, yaw = muacp_to_carla(self.lane_map.frame, z)
        ground, pitch = ground_at(self.lane_map, x, y, yaw)
        return carla.Transform(
            carla.Location(x=x, y=y, z=ground + SPAWN_CLEARANCE),
            carla.Rotation(pitch=pitch, yaw=yaw),
        )

    def _launch(self, actor: Any, speed: float) -> None:
        """Give ``actor`` its start ``speed`` [m/s] along its heading, slope included."""
        f = actor.get_transform().get_forward_vector()
        actor.set_target_velocity(self.carla.Vector3D(x=speed * f.x, y=speed * f.y, z=speed * f.z))

    def _spawn_fleet(self, states: Mapping[str, np.ndarray]) -> None:
        carla, sc = self.carla, self.scenario
        library = self.world.get_blueprint_library()
        bp = library.find(self.settings.blueprint)
        for vid, z in states.items():
            actor = self.world.spawn_actor(bp, self._transform(np.asarray(z, float)))
            self.actors[vid] = actor
            self.controllers[vid] = SpeedController(sc.limits, sc.dt)
            physics = actor.get_physics_control()  # once: a server round trip
            self.max_steer[vid] = (
                math.radians(physics.wheels[0].max_steer_angle) or DEFAULT_MAX_STEER
            )
            sensor = self.world.spawn_actor(
                library.find("sensor.other.collision"), carla.Transform(), attach_to=actor
            )
            sensor.listen(lambda event, vid=vid: self.collisions.setdefault(vid, self._step))
            self.sensors.append(sensor)

    def _spawn_traffic(self, starts: list[TrafficStart], rng: np.random.Generator) -> None:
        """The scenario's traffic as Traffic Manager autopilots (module docstring)."""
        sc = self.scenario
        if not starts:
            return
        tm = self.client.get_trafficmanager(self.settings.traffic_manager_port)
        tm.set_synchronous_mode(True)
        tm.set_random_device_seed(int(rng.integers(2**31 - 1)))
        self.traffic_manager = tm
        bp = self.world.get_blueprint_library().find(self.settings.traffic_blueprint)
        for k, start in enumerate(starts):
            z = np.array([start.x, sc.road.lane_centre(start.lane), sc.road.heading(start.lane), 0])
            actor = self.world.try_spawn_actor(bp, self._transform(z))
            if actor is None:
                log.warning("traffic: no room to spawn car %d at x = %.1f m", k, start.x)
                continue
            actor.set_autopilot(True, tm.get_port())
            tm.set_desired_speed(actor, 3.6 * start.v)  # [km/h]
            self.traffic_actors[f"carla{k}"] = actor
            self._traffic_speed[f"carla{k}"] = start.v

    def reset(
        self, states: Mapping[str, np.ndarray], rng: np.random.Generator
    ) -> dict[str, np.ndarray]:
        settings = self.world.get_settings()
        settings.synchronous_mode = True
        settings.fixed_delta_seconds = self.scenario.dt
        self.world.apply_settings(settings)
        starts = traffic_starts(self.scenario, states, rng)
        self.lane_map = self._stretch(max((abs(s.x) for s in starts), default=0.0))
        self._spawn_fleet(states)
        self._spawn_traffic(starts, rng)
        self.world.tick()
        for vid, z in states.items():
            self._launch(self.actors[vid], float(z[3]))
        for tid, actor in self.traffic_actors.items():
            self._launch(actor, self._traffic_speed[tid])
        self.world.tick()
        out = self._read()
        self._follow(out)
        return out

    def _state(self, actor: Any) -> np.ndarray:
        assert self.lane_map is not None
        t, vel = actor.get_transform(), actor.get_velocity()
        speed = math.hypot(vel.x, vel.y)
        return carla_to_muacp(
            self.lane_map.frame, t.location.x, t.location.y, t.rotation.yaw, speed
        )

    def _read(self) -> dict[str, np.ndarray]:
        return {vid: self._state(actor) for vid, actor in self.actors.items()}

    def _follow(self, states: Mapping[str, np.ndarray]) -> None:
        """Move the spectator behind the fleet (``follow``)."""
        if not self.settings.follow or not states or self.lane_map is None:
            return
        carla = self.carla
        centre = np.mean([z[:2] for z in states.values()], axis=0)
        cx, cy, yaw = muacp_to_carla(self.lane_map.frame, [centre[0], centre[1], 0.0, 0.0])
        ground, _ = ground_at(self.lane_map, cx, cy, yaw)
        x, y, z, pitch, yaw = spectator_pose(self.lane_map.frame, list(states.values()), ground)
        self.world.get_spectator().set_transform(
            carla.Transform(carla.Location(x=x, y=y, z=z), carla.Rotation(pitch=pitch, yaw=yaw))
        )

    def step(
        self, commands: Mapping[str, np.ndarray], time: float, rng: np.random.Generator
    ) -> dict[str, np.ndarray]:
        rain = self.scenario.weather.rain.value(time)
        if rain != self._rain:
            self.world.set_weather(self.carla.WeatherParameters(**rain_weather(rain)))
            self._rain = rain
        for vid, actor in self.actors.items():
            vel = actor.get_velocity()
            pedals = self.controllers[vid].command(
                float(commands[vid][0]),
                float(commands[vid][1]),
                math.hypot(vel.x, vel.y),
                self.max_steer[vid],
            )
            actor.apply_control(vehicle_control(pedals, self.carla))
        self.world.tick()
        self._step += 1
        out = self._read()
        self._follow(out)
        return out

    def traffic(self) -> dict[str, TrafficVehicle]:
        """The Traffic Manager's cars now, with their bounding boxes as bodies."""
        out = {}
        for tid, actor in self.traffic_actors.items():
            ext = actor.bounding_box.extent
            length, width = 2.0 * float(ext.x), 2.0 * float(ext.y)
            geometry = VehicleGeometry(length=length, width=width, lf=length / 2, lr=length / 2)
            out[tid] = TrafficVehicle(self._state(actor), geometry)
        return out

    def events(self) -> dict[str, Any]:
        """CARLA's collision sensor: the fleet vehicles that collided, and when; how many
        traffic cars were spawned (a place already taken is skipped, with a warning)."""
        return {
            "crashed": sorted(self.collisions),
            "crashed_at_step": dict(self.collisions),
            "traffic_spawned": len(self.traffic_actors),
        }

    def close(self) -> None:
        for sensor in self.sensors:
            sensor.stop()
            sensor.destroy()
        for actor in [*self.actors.values(), *self.traffic_actors.values()]:
            actor.destroy()
        self.sensors, self.actors, self.traffic_actors = [], {}, {}
        if self.traffic_manager is not None:
            self.traffic_manager.set_synchronous_mode(False)
            self.traffic_manager = None
        if getattr(self, "_original_settings", None) is not None:
            self.world.apply_settings(self._original_settings)
