"""A fake CARLA client for offline tests: a straight, sloped road with OpenDRIVE's lane ids
and CARLA's ``get_left_lane`` / ``get_right_lane`` rules, and a world whose actors drive at
their target velocity. Only what :class:`muacp.adapters.carla_bridge.CarlaPlant` calls."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import SimpleNamespace

import numpy as np


@dataclass
class Location:
    x: float = 0.0
    y: float = 0.0
    z: float = 0.0


@dataclass
class Rotation:
    pitch: float = 0.0
    yaw: float = 0.0
    roll: float = 0.0


@dataclass
class Vector3D:
    x: float = 0.0
    y: float = 0.0
    z: float = 0.0


@dataclass
class Transform:
    location: Location = field(default_factory=Location)
    rotation: Rotation = field(default_factory=Rotation)

    def get_forward_vector(self) -> Vector3D:
        p, y = math.radians(self.rotation.pitch), math.radians(self.rotation.yaw)
        return Vector3D(math.cos(p) * math.cos(y), math.cos(p) * math.sin(y), math.sin(p))


@dataclass(frozen=True)
class FakeRoad:
    """A straight road of CARLA's frame: reference line from ``base`` along yaw ``psi``
    [deg], lanes ``-1 .. -right`` right of it (driving along it), ``1 .. left`` left of it
    (driving against it), one shoulder beyond each outer lane, climbing ``grade`` [-]."""

    psi: float = 30.0
    base: tuple[float, float, float] = (100.0, -50.0, 2.0)
    width: float = 3.5
    right: int = 3
    left: int = 3
    grade: float = 0.04
    road_id: int = 7
    length: float = 600.0

    def lane_type(self, lane_id: int) -> str | None:
        side = self.right if lane_id < 0 else self.left
        if 1 <= abs(lane_id) <= side:
            return "Driving"
        return "Shoulder" if abs(lane_id) == side + 1 else None

    def waypoint(self, lane_id: int, s: float) -> FakeWaypoint | None:
        if self.lane_type(lane_id) is None or not 0.0 <= s <= self.length:
            return None
        return FakeWaypoint(self, lane_id, s)

    def nearest(self, x: float, y: float) -> FakeWaypoint:
        psi = math.radians(self.psi)
        ahead, right = (
            np.array([math.cos(psi), math.sin(psi)]),
            np.array([-math.sin(psi), math.cos(psi)]),
        )
        d = np.array([x, y]) - np.array(self.base[:2])
        s, r = float(d @ ahead), float(d @ right)
        lane = -(int(r // self.width) + 1) if r >= 0 else int(-r // self.width) + 1
        return FakeWaypoint(self, lane, min(max(s, 0.0), self.length))


@dataclass(frozen=True)
class FakeWaypoint:
    road: FakeRoad
    lane_id: int
    s: float

    @property
    def road_id(self) -> int:
        return self.road.road_id

    @property
    def lane_width(self) -> float:
        return self.road.width

    @property
    def lane_type(self) -> str | None:
        return self.road.lane_type(self.lane_id)

    @property
    def transform(self) -> Transform:
        r = self.road
        psi = math.radians(r.psi)
        ahead = np.array([math.cos(psi), math.sin(psi)])
        right = np.array([-math.sin(psi), math.cos(psi)])  # CARLA's y points right
        k = abs(self.lane_id)
        offset = (k - 0.5) * r.width * (1 if self.lane_id < 0 else -1)
        p = np.array(r.base[:2]) + self.s * ahead + offset * right
        pitch = math.degrees(math.atan(r.grade))
        forward = self.lane_id < 0
        return Transform(
            Location(float(p[0]), float(p[1]), r.base[2] + r.grade * self.s),
            Rotation(pitch=pitch if forward else -pitch, yaw=r.psi if forward else r.psi + 180.0),
        )

    def get_left_lane(self) -> FakeWaypoint | None:  # CARLA's Map::GetLeft
        i = self.lane_id
        j = -i if abs(i) == 1 else (i - 1 if i > 0 else i + 1)
        return self.road.waypoint(j, self.s)

    def get_right_lane(self) -> FakeWaypoint | None:  # CARLA's Map::GetRight
        i = self.lane_id
        return self.road.waypoint(i + 1 if i > 0 else i - 1, self.s)

    def next(self, d: float) -> list[FakeWaypoint]:
        wp = self.road.waypoint(self.lane_id, self.s + (d if self.lane_id < 0 else -d))
        return [wp] if wp is not None else []

    def previous(self, d: float) -> list[FakeWaypoint]:
        wp = self.road.waypoint(self.lane_id, self.s - (d if self.lane_id < 0 else -d))
        return [wp] if wp is not None else []


class FakeMap:
    name = "Carla/Maps/Town04"

    def __init__(self, road: FakeRoad, spawn_s: float = 150.0) -> None:
        self.road = road
        self.spawn_s = spawn_s

    def get_waypoint(self, location: Location) -> FakeWaypoint:
        return self.road.nearest(location.x, location.y)

    def get_spawn_points(self) -> list[Transform]:
        return [self.road.waypoint(-1, self.spawn_s).transform]


class FakeActor:
    def __init__(self, world: FakeWorld, blueprint: str, transform: Transform) -> None:
        self.world, self.blueprint, self.transform = world, blueprint, transform
        self.spawned_at = transform
        self.velocity = Vector3D()
        self.controls: list = []
        self.physics_reads = 0
        self.autopilot: tuple | None = None
        self.destroyed = False
        self.bounding_box = SimpleNamespace(extent=Vector3D(2.4, 0.95, 0.8))

    def get_transform(self) -> Transform:
        return self.transform

    def get_velocity(self) -> Vector3D:
        return self.velocity

    def set_target_velocity(self, v: Vector3D) -> None:
        self.velocity = v

    def apply_control(self, control) -> None:
        self.controls.append(control)

    def get_physics_control(self):
        self.physics_reads += 1
        return SimpleNamespace(wheels=[SimpleNamespace(max_steer_angle=70.0)])

    def set_autopilot(self, on: bool, port: int) -> None:
        self.autopilot = (on, port)

    def listen(self, callback) -> None:
        self.callback = callback

    def stop(self) -> None:
        pass

    def destroy(self) -> None:
        self.destroyed = True


class FakeTrafficManager:
    def __init__(self, port: int) -> None:
        self.port, self.synchronous, self.speeds, self.seed = port, False, {}, None

    def set_synchronous_mode(self, on: bool) -> None:
        self.synchronous = on

    def set_random_device_seed(self, seed: int) -> None:
        self.seed = seed

    def get_port(self) -> int:
        return self.port

    def set_desired_speed(self, actor: FakeActor, kmh: float) -> None:
        self.speeds[id(actor)] = kmh


class FakeWorld:
    def __init__(self, road: FakeRoad, dt: float = 0.05) -> None:
        self.map = FakeMap(road)
        self.settings = SimpleNamespace(synchronous_mode=False, fixed_delta_seconds=None)
        self.actors: list[FakeActor] = []
        self.spectator = FakeActor(self, "spectator", Transform())
        self.spectator_moves: list[Transform] = []
        self.spectator.set_transform = self._move_spectator
        self.ticks, self.weather = 0, None

    def _move_spectator(self, transform: Transform) -> None:
        self.spectator_moves.append(transform)

    def get_settings(self):
        return SimpleNamespace(**vars(self.settings))

    def apply_settings(self, settings) -> None:
        self.settings = settings

    def get_map(self) -> FakeMap:
        return self.map

    def get_blueprint_library(self):
        return SimpleNamespace(find=lambda name: name)

    def spawn_actor(self, blueprint: str, transform: Transform, attach_to=None) -> FakeActor:
        actor = FakeActor(self, blueprint, transform)
        if not blueprint.startswith("sensor"):
            self.actors.append(actor)
        return actor

    def try_spawn_actor(self, blueprint: str, transform: Transform) -> FakeActor | None:
        return self.spawn_actor(blueprint, transform)

    def tick(self) -> None:
        self.ticks += 1
        dt = self.settings.fixed_delta_seconds or 0.05
        for a in self.actors:
            loc = a.transform.location
            a.transform = Transform(
                Location(loc.x + a.velocity.x * dt, loc.y + a.velocity.y * dt, loc.z),
                a.transform.rotation,
            )

    def get_spectator(self) -> FakeActor:
        return self.spectator

    def set_weather(self, weather) -> None:
        self.weather = weather


def fake_carla(road: FakeRoad) -> SimpleNamespace:
    """A ``carla`` module whose client finds ``road``'s world (``module.world``)."""
    world = FakeWorld(road)
    managers: dict[int, FakeTrafficManager] = {}

    class Client:
        def __init__(self, host: str, port: int) -> None:
            self.host, self.port = host, port

        def set_timeout(self, seconds: float) -> None:
            pass

        def get_world(self) -> FakeWorld:
            return world

        def load_world(self, town: str) -> FakeWorld:
            return world

        def get_trafficmanager(self, port: int) -> FakeTrafficManager:
            return managers.setdefault(port, FakeTrafficManager(port))

    return SimpleNamespace(
        Client=Client,
        Location=Location,
        Rotation=Rotation,
        Transform=Transform,
        Vector3D=Vector3D,
        VehicleControl=lambda **kw: kw,
        WeatherParameters=lambda **kw: kw,
        LaneType=SimpleNamespace(Driving="Driving"),
        world=world,
        managers=managers,
    )
