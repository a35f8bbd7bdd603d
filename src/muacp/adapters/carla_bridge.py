"""A muacp fleet in CARLA (optional extra ``muacp[carla]``, the ``carla`` 0.9.16 client).

Frames. CARLA's world is left-handed (x forward, y to the right, z up, yaw in degrees
turning x towards y); muacp's road frame is right-handed (x along the road, y to the left,
angles counter-clockwise). A :class:`RoadFrame` holds the muacp origin and road direction in
CARLA's frame mirrored to right-handed, ``p = (X, -Y)``, ``theta = -yaw``; then
``x = (p - p0) . e``, ``y = (p - p0) . n`` with ``e = (cos theta, sin theta)``, ``n`` its left
normal, and ``phi = -yaw - theta`` (:func:`carla_to_muacp`, :func:`muacp_to_carla`).

Lanes. A straight stretch is read from recorded waypoints (:class:`WaypointRecord`, one list
per lane, e.g. sampled along Town04's highway with ``Waypoint.next``): lanes whose waypoints
point along the reference lane drive ``+x``, the others ``-x``; muacp lane 0 is the lane
furthest to the right of ``+x`` traffic; every lane must be straight (lateral spread within a
tolerance) and one lane width apart (:func:`road_from_waypoints`).

Control. ``delta`` (muacp, positive = left) becomes ``steer = -delta / max_steer`` (CARLA,
positive = right); the acceleration command becomes throttle / brake through a speed
controller: the commands integrate into a speed reference, tracked by feed-forward
``a / a_max`` (or ``a / |a_min|`` for braking) plus PI on the speed error
(:class:`SpeedController`).

Rain. ``r`` [mm/h] sets CARLA's precipitation, deposits and wetness, saturating at
``RAIN_FULL`` mm/h (:func:`rain_weather`).

Only the live :class:`CarlaPlant` needs a server (synchronous mode, ``fixed_delta_seconds =
dt``, Town04); everything else is pure and tested offline.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from muacp.config import Scenario
from muacp.models.limits import Limits
from muacp.models.road import Road
from muacp.simulation.plant import Plant

RAIN_FULL = 50.0
"""Rain rate at which CARLA's precipitation reaches 100 [mm/h]."""
DEFAULT_MAX_STEER = math.radians(70.0)
"""Front-wheel steering angle at ``steer = 1`` when the vehicle's physics say nothing [rad]."""


# -- frames ------------------------------------------------------------------------------
@dataclass(frozen=True)
class RoadFrame:
    """muacp's road frame inside CARLA's world.

    :param origin: muacp's origin in CARLA's frame mirrored to right-handed ``(X, -Y)`` [m]
    :param theta: direction of muacp's ``+x``, right-handed [rad] (``= -yaw``)
    """

    origin: tuple[float, float]
    theta: float

    @property
    def axes(self) -> tuple[np.ndarray, np.ndarray]:
        e = np.array([math.cos(self.theta), math.sin(self.theta)])
        return e, np.array([-e[1], e[0]])


def carla_to_muacp(
    frame: RoadFrame, x: float, y: float, yaw_deg: float, speed: float = 0.0
) -> np.ndarray:
    """muacp state ``[x, y, phi, v]`` of a CARLA pose (location ``x, y`` [m], yaw [deg])."""
    e, n = frame.axes
    d = np.array([x, -y]) - np.asarray(frame.origin)
    phi = math.remainder(-math.radians(yaw_deg) - frame.theta, 2 * math.pi)
    return np.array([d @ e, d @ n, phi, speed])


def muacp_to_carla(frame: RoadFrame, z: Sequence[float]) -> tuple[float, float, float]:
    """CARLA location ``x, y`` [m] and yaw [deg] of muacp state ``z``."""
    e, n = frame.axes
    p = np.asarray(frame.origin) + z[0] * e + z[1] * n
    yaw = -math.degrees(frame.theta + z[2])
    return float(p[0]), float(-p[1]), math.remainder(yaw, 360.0)


# -- lanes ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class WaypointRecord:
    """A CARLA waypoint as recorded (CARLA's frame).

    :param x: location x [m]
    :param y: location y [m]
    :param yaw: rotation yaw [deg]
    :param road_id: CARLA road id
    :param lane_id: CARLA lane id (sign gives the side of the road's reference line)
    :param lane_width: lane width [m]
    """

    x: float
    y: float
    yaw: float
    road_id: int
    lane_id: int
    lane_width: float

    @classmethod
    def of(cls, waypoint: Any) -> WaypointRecord:
        """Record a live ``carla.Waypoint``."""
        t = waypoint.transform
        return cls(
            t.location.x,
            t.location.y,
            t.rotation.yaw,
            waypoint.road_id,
            waypoint.lane_id,
            waypoint.lane_width,
        )


@dataclass(frozen=True)
class LaneMap:
    """A straight stretch of CARLA road as muacp sees it.

    :param road: muacp's road
    :param frame: where it lies in CARLA
    :param lanes: muacp lane index of each CARLA ``(road_id, lane_id)``
    """

    road: Road
    frame: RoadFrame
    lanes: Mapping[tuple[int, int], int] = field(default_factory=dict)


def road_from_waypoints(
    lanes: Sequence[Sequence[WaypointRecord]], tolerance: float = 0.3
) -> LaneMap:
    """The muacp road of a straight stretch, from one list of waypoints per lane.

    The first lane's direction (first to last waypoint) is muacp's ``+x``.

    :param tolerance: allowed lateral spread within a lane and error of lane spacing [m]
    :raises ValueError: too few waypoints, a lane that is not straight, lanes not one lane
        width apart, or oncoming lanes to the right of ``+x`` traffic
    """
    if not lanes or any(len(lane) < 2 for lane in lanes):
        raise ValueError("waypoints: every lane needs at least two waypoints")
    first = lanes[0]
    a = np.array([first[0].x, -first[0].y])
    b = np.array([first[-1].x, -first[-1].y])
    theta = math.atan2(*(b - a)[::-1])
    frame = RoadFrame((float(a[0]), float(a[1])), theta)
    e, n = frame.axes
    offsets, directions, widths = [], [], []
    for k, lane in enumerate(lanes):
        pts = np.array([[w.x, -w.y] for w in lane]) - a
        lateral = pts @ n
        if np.ptp(lateral) > tolerance:
            raise ValueError(
                f"waypoints: lane {k} is not straight (lateral spread {np.ptp(lateral):.2f} m)"
            )
        heading = np.array(
            [math.cos(-math.radians(lane[0].yaw)), math.sin(-math.radians(lane[0].yaw))]
        )
        offsets.append(float(lateral.mean()))
        directions.append(1 if heading @ e > 0 else -1)
        widths.append(float(np.median([w.lane_width for w in lane])))
    width = float(np.median(widths))
    order = np.argsort(offsets)
    sorted_offsets = np.array(offsets)[order]
    if np.any(np.abs(np.diff(sorted_offsets) - width) > tolerance):
        raise ValueError(
            f"waypoints: lanes are not one lane width ({width:.2f} m) apart: offsets "
            f"{np.round(sorted_offsets, 2).tolist()}"
        )
    dirs = [directions[i] for i in order]
    oncoming = sum(d < 0 for d in dirs)
    if dirs != sorted(dirs, reverse=True):
        raise ValueError("waypoints: oncoming lanes must lie left of the +x lanes")
    # origin: the right edge of muacp lane 0, level with the first waypoint of lane 0
    origin = a + (sorted_offsets[0] - width / 2.0) * n
    frame = RoadFrame((float(origin[0]), float(origin[1])), theta)
    mapping = {(lanes[i][0].road_id, lanes[i][0].lane_id): rank for rank, i in enumerate(order)}
    road = Road(lanes=len(lanes), lane_width=width, oncoming_lanes=oncoming)
    return LaneMap(road, frame, mapping)


# -- control -----------------------------------------------------------------------------
@dataclass(frozen=True)
class PedalCommand:
    """CARLA's normalized vehicle control.

    :param steer: [-1, 1], positive turns right
    :param throttle: [0, 1]
    :param brake: [0, 1]
    """

    steer: float
    throttle: float
    brake: float


def steer_from_delta(delta: float, max_steer: float = DEFAULT_MAX_STEER) -> float:
    """CARLA ``steer`` for muacp front-wheel angle ``delta`` [rad] (left positive)."""
    return float(np.clip(-delta / max_steer, -1.0, 1.0))


def delta_from_steer(steer: float, max_steer: float = DEFAULT_MAX_STEER) -> float:
    """muacp front-wheel angle [rad] of CARLA ``steer`` (inverse of :func:`steer_from_delta`)."""
    return float(-steer * max_steer)


@dataclass
class SpeedController:
    """Throttle / brake from acceleration commands: the commanded accelerations integrate
    into a speed reference ``v_ref += a dt`` (started at, and pulled back to within
    ``RESET`` of, the measured speed), tracked by feed-forward ``a / a_max`` (``a / |a_min|``
    when braking) plus PI on ``v_ref - v``.

    :param limits: the acceleration range of the feed-forward [m/s^2]
    :param dt: control step [s]
    :param kp: proportional gain [1 / (m/s)]
    :param ki: integral gain [1 / m]
    """

    RESET = 2.0
    """Largest lead of the speed reference over the measured speed [m/s]."""

    limits: Limits
    dt: float
    kp: float = 0.5
    ki: float = 0.2
    _integral: float = 0.0
    _reference: float | None = None

    def command(self, a: float, delta: float, speed: float, max_steer: float) -> PedalCommand:
        """Pedals and steering for command ``(a, delta)`` at measured ``speed`` [m/s]."""
        ref = speed if self._reference is None else self._reference
        ref = float(np.clip(ref, speed - self.RESET, speed + self.RESET))
        error = ref - speed
        self._integral = float(np.clip(self._integral + error * self.dt, -2.0, 2.0))
        feed = a / self.limits.a_max if a >= 0 else a / -self.limits.a_min
        u = float(np.clip(feed + self.kp * error + self.ki * self._integral, -1.0, 1.0))
        self._reference = max(ref + a * self.dt, 0.0)
        return PedalCommand(
            steer=steer_from_delta(delta, max_steer),
            throttle=max(u, 0.0),
            brake=max(-u, 0.0),
        )


def vehicle_control(command: PedalCommand, carla_module: Any) -> Any:
    """The ``carla.VehicleControl`` of a pedal command (``carla_module`` is ``carla``)."""
    return carla_module.VehicleControl(
        throttle=command.throttle, steer=command.steer, brake=command.brake
    )


def rain_weather(rain_rate: float) -> dict[str, float]:
    """CARLA ``WeatherParameters`` fields for a rain rate [mm/h]."""
    level = float(np.clip(100.0 * rain_rate / RAIN_FULL, 0.0, 100.0))
    return {
        "cloudiness": max(10.0, level),
        "precipitation": level,
        "precipitation_deposits": 0.8 * level,
        "wetness": level,
    }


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
    :param timeout: client timeout [s]
    """

    host: str | None = None
    port: int = 2000
    town: str = "Town04"
    anchor: tuple[float, float] | None = None
    blueprint: str = "vehicle.tesla.model3"
    timeout: float = 10.0


class CarlaPlant(Plant):
    """Ground truth moved by a CARLA server in synchronous mode (not run here: no server)."""

    name = "carla"

    def __init__(self, scenario: Scenario, settings: CarlaSettings | None = None) -> None:
        try:
            import carla
        except ImportError:
            raise ValueError(
                "--sim carla: needs the CARLA client; install it with: pip install 'muacp[carla]'"
            ) from None
        import os

        self.carla = carla
        self.scenario = scenario
        self.settings = settings or CarlaSettings()
        host = self.settings.host or os.environ.get("CARLA_HOST", "localhost")
        try:
            self.client = carla.Client(host, self.settings.port)
            self.client.set_timeout(self.settings.timeout)
            self.world = self.client.get_world()
            if not self.world.get_map().name.endswith(self.settings.town):
                self.world = self.client.load_world(self.settings.town)
        except RuntimeError as exc:
            raise ValueError(
                f"--sim carla: no CARLA server at {host}:{self.settings.port} ({exc})"
            ) from None
        self.actors: dict[str, Any] = {}
        self.sensors: list[Any] = []
        self.collisions: dict[str, int] = {}
        self.controllers: dict[str, SpeedController] = {}
        self.lane_map: LaneMap | None = None
        self._original_settings = self.world.get_settings()
        self._step = 0
        self._rain: float | None = None

    def _lanes_at(self, start: Any) -> list[list[WaypointRecord]]:
        """Waypoint lists of ``start``'s lane and the driving lanes to its left."""
        sc = self.scenario
        length = sc.limits.v_max * sc.steps * sc.dt + 100.0
        lanes, wp = [], start
        while wp is not None and len(lanes) < sc.road.lanes:
            if wp.lane_type == self.carla.LaneType.Driving:
                track, cur = [WaypointRecord.of(wp)], wp
                for _ in range(int(length / 5.0)):
                    nxt = cur.next(5.0)
                    if not nxt:
                        break
                    cur = nxt[0]
                    track.append(WaypointRecord.of(cur))
                lanes.append(track)
            wp = wp.get_left_lane()
        return lanes

    def _stretch(self) -> LaneMap:
        """The straight stretch the fleet drives on: from the anchor when one is set, else
        the first spawn point whose lanes form a straight road like the scenario's."""
        sc = self.scenario
        cmap = self.world.get_map()
        if self.settings.anchor is not None:
            x, y = self.settings.anchor
            starts = [cmap.get_waypoint(self.carla.Location(x=x, y=y, z=0.0))]
        else:
            starts = [cmap.get_waypoint(p.location) for p in cmap.get_spawn_points()]
        problem = "no spawn point"
        for start in starts:
            try:
                lane_map = road_from_waypoints(self._lanes_at(start))
            except ValueError as exc:
                problem = str(exc)
                continue
            road = lane_map.road
            if road.lanes == sc.road.lanes and math.isclose(
                road.lane_width, sc.road.lane_width, abs_tol=0.3
            ):
                return lane_map
            problem = f"{road.lanes} lanes of {road.lane_width:.2f} m"
        raise ValueError(
            f"road: no straight stretch of {sc.road.lanes} lanes of {sc.road.lane_width} m on "
            f"{self.settings.town} (last candidate: {problem})"
        )

    def reset(
        self, states: Mapping[str, np.ndarray], rng: np.random.Generator
    ) -> dict[str, np.ndarray]:
        carla, sc = self.carla, self.scenario
        settings = self.world.get_settings()
        settings.synchronous_mode = True
        settings.fixed_delta_seconds = sc.dt
        self.world.apply_settings(settings)
        self.lane_map = self._stretch()
        bp = self.world.get_blueprint_library().find(self.settings.blueprint)
        for vid, z in states.items():
            x, y, yaw = muacp_to_carla(self.lane_map.frame, z)
            transform = carla.Transform(carla.Location(x=x, y=y, z=0.5), carla.Rotation(yaw=yaw))
            actor = self.world.spawn_actor(bp, transform)
            self.actors[vid] = actor
            self.controllers[vid] = SpeedController(sc.limits, sc.dt)
            sensor = self.world.spawn_actor(
                self.world.get_blueprint_library().find("sensor.other.collision"),
                carla.Transform(),
                attach_to=actor,
            )
            sensor.listen(lambda event, vid=vid: self.collisions.setdefault(vid, self._step))
            self.sensors.append(sensor)
        self.world.tick()
        for vid, z in states.items():
            yaw = math.radians(self.actors[vid].get_transform().rotation.yaw)
            v = float(z[3])
            self.actors[vid].set_target_velocity(
                carla.Vector3D(x=v * math.cos(yaw), y=v * math.sin(yaw), z=0.0)
            )
        self.world.tick()
        return self._read()

    def _read(self) -> dict[str, np.ndarray]:
        assert self.lane_map is not None
        out = {}
        for vid, actor in self.actors.items():
            t, vel = actor.get_transform(), actor.get_velocity()
            speed = math.hypot(vel.x, vel.y)
            out[vid] = carla_to_muacp(
                self.lane_map.frame, t.location.x, t.location.y, t.rotation.yaw, speed
            )
        return out

    def step(
        self, commands: Mapping[str, np.ndarray], time: float, rng: np.random.Generator
    ) -> dict[str, np.ndarray]:
        rain = self.scenario.weather.rain.value(time)
        if rain != self._rain:
            self.world.set_weather(self.carla.WeatherParameters(**rain_weather(rain)))
            self._rain = rain
        for vid, actor in self.actors.items():
            physics = actor.get_physics_control()
            max_steer = math.radians(physics.wheels[0].max_steer_angle) or DEFAULT_MAX_STEER
            vel = actor.get_velocity()
            pedals = self.controllers[vid].command(
                float(commands[vid][0]),
                float(commands[vid][1]),
                math.hypot(vel.x, vel.y),
                max_steer,
            )
            actor.apply_control(vehicle_control(pedals, self.carla))
        self.world.tick()
        self._step += 1
        return self._read()

    def events(self) -> dict[str, Any]:
        """CARLA's collision sensor: the fleet vehicles that collided, and when."""
        return {"crashed": sorted(self.collisions), "crashed_at_step": dict(self.collisions)}

    def close(self) -> None:
        for sensor in self.sensors:
            sensor.stop()
            sensor.destroy()
        for actor in self.actors.values():
            actor.destroy()
        self.sensors, self.actors = [], {}
        if getattr(self, "_original_settings", None) is not None:
            self.world.apply_settings(self._original_settings)
