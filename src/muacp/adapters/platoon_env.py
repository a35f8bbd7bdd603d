"""The muacp platoon as a highway-env / gymnasium environment (extra ``muacp[highway]``).

highway-env's own simulation moves the ground truth: its road network (rebuilt here with
the scenario's straight lanes, 3.7 m by default, both directions when the road is two-way),
its vehicle physics stepped at ``1/dt`` (simulation and policy frequency both ``1/dt``, one
physics step per control step) and its traffic (IDM / MOBIL vehicles, ``traffic:`` in the
scenario, started by :func:`muacp.adapters.traffic.traffic_starts`) as uncontrolled
neighbours. The fleet's vehicles are highway-env controlled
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

Registered with gymnasium as ``muacp-platoon-v0`` (:data:`ENV_ID`) by ``import muacp``
(:mod:`muacp.adapters.gym_registration`, which imports neither gymnasium nor this module):
``gym.make("muacp-platoon-v0", config={"scenario": "lane_change_3"})``, or
``gym.make("muacp:muacp-platoon-v0", ...)`` to import muacp on the way.
Its action is highway-env's: one normalized ``[acceleration, steering]`` per fleet vehicle
(:meth:`MuacpHighwayEnv.muacp_action` makes it from muacp commands ``[a, delta]``); its
observation highway-env's ``MultiAgentObservation`` of ``Kinematics`` unless the config says
otherwise. Reward per step (:meth:`MuacpHighwayEnv._rewards`, weights in the config's
``reward_weights``), each term a fleet mean in [0, 1]:

* ``progress``: speed along the lane direction over ``limits.v_max`` (weight 0.5);
* ``lane``: the vehicle is in its target lane as muacp's success judges it (centre within
  0.5 m, heading within 0.05 rad; weight 0.5);
* ``collision``: highway-env's ``crashed`` flag (weight -5);
* ``off_road``: the centre is off every lane (weight -5).

An episode terminates when a fleet vehicle crashes or leaves the road, and is truncated
after the scenario's ``steps``. :class:`muacp.adapters.highway.HighwayPlant` ignores both
(a muacp episode always runs its steps; its metrics judge it).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from typing import Any

import numpy as np

os.environ.setdefault("SDL_VIDEODRIVER", "offscreen")  # draw off screen: no window, no display
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
import gymnasium as gym  # noqa: E402
from highway_env.envs.common.abstract import AbstractEnv  # noqa: E402
from highway_env.road.lane import LineType, StraightLane  # noqa: E402
from highway_env.road.road import Road as HighwayRoad  # noqa: E402
from highway_env.road.road import RoadNetwork  # noqa: E402
from highway_env.vehicle.behavior import IDMVehicle  # noqa: E402
from highway_env.vehicle.kinematics import Vehicle  # noqa: E402

from muacp.adapters.gym_registration import ENV_ID as ENV_ID  # noqa: E402 - re-exported
from muacp.adapters.gym_registration import register  # noqa: E402
from muacp.adapters.traffic import traffic_starts  # noqa: E402
from muacp.config import Scenario  # noqa: E402
from muacp.models.road import Road  # noqa: E402
from muacp.models.vehicle import VehicleGeometry, slip_angle  # noqa: E402
from muacp.scenario import load_scenario  # noqa: E402
from muacp.simulation.simulator import start_states  # noqa: E402

REWARD_WEIGHTS = {"progress": 0.5, "lane": 0.5, "collision": -5.0, "off_road": -5.0}
"""Default weights of the reward terms (module docstring)."""
IN_LANE = (0.5, 0.05)
"""Lateral [m] and heading [rad] tolerance of "in its target lane" (muacp's success)."""

STEERING_MODES = ("matched", "raw")
FLEET_COLOURS = ((50, 200, 0), (0, 120, 255), (240, 160, 0), (200, 0, 200))
"""RGB of the fleets in highway-env's frames (traffic keeps highway-env's own colour)."""
ROAD_MARGIN = 200.0
"""Road built beyond the farthest a vehicle can reach in the episode [m]."""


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
    """highway-env lanes for muacp's road: lane ``i`` centred at ``road.lane_centre(i)``,
    as wide as ``road.width_of(i)`` (a highway-env lane has its own width).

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
        w = road.width_of(i)
        lane = StraightLane([x_min, y], [x_max, y], w, lines, speed_limit=speed_limit)
        net.add_lane("a", "b", lane)
    for k, i in enumerate(reversed(oncoming)):  # lateral axis points to -y on these lanes
        y = road.lane_centre(i)
        lines = (c if k == 0 else s, c if k == len(oncoming) - 1 else n)
        w = road.width_of(i)
        lane = StraightLane([x_max, y], [x_min, y], w, lines, speed_limit=speed_limit)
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
    """highway-env environment of one muacp scenario: its road, the fleet as controlled
    vehicles and the scenario's traffic (:func:`traffic_starts`).

    Config keys besides highway-env's own: ``scenario`` (a :class:`~muacp.config.Scenario`,
    a bundled name or a YAML path), ``start`` (start states ``[x, y, phi, v]`` by vehicle
    id; default: the scenario's, jittered from the reset's seed), ``steering`` (``matched``
    or ``raw``, for :meth:`muacp_action`) and ``reward_weights``. The action, the number of
    controlled vehicles and the frequencies (``1/dt``) always follow the scenario.
    """

    @classmethod
    def default_config(cls) -> dict:
        config = super().default_config()
        config.update(
            {
                "scenario": "lane_change_3",
                "start": None,
                "steering": "matched",
                "reward_weights": dict(REWARD_WEIGHTS),
                "observation": {
                    "type": "MultiAgentObservation",
                    "observation_config": {"type": "Kinematics"},
                },
                "screen_width": 900,
                "screen_height": 220,
                "scaling": 6.0,
                "centering_position": [0.4, 0.5],
            }
        )
        return config

    def configure(self, config: dict | None) -> None:
        """highway-env's ``configure``, then the settings the scenario fixes.

        :raises ValueError: an unknown steering mode, or ``1/dt`` not a whole number of Hz
        """
        super().configure(config)
        scenario = self.config["scenario"]
        self.scenario = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
        if self.config["steering"] not in STEERING_MODES:
            raise ValueError(
                f"steering: must be one of {', '.join(STEERING_MODES)}, got "
                f"{self.config['steering']!r}"
            )
        hz = 1.0 / self.scenario.dt
        if abs(hz - round(hz)) > 1e-9:
            raise ValueError(
                f"dt: highway-env needs 1/dt to be an integer [Hz], got {self.scenario.dt}"
            )
        lim = self.scenario.limits
        self.steer_range = self._steering_range()
        self.config.update(
            {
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
                "controlled_vehicles": len(self.scenario.vehicles),
                "simulation_frequency": int(round(hz)),
                "policy_frequency": int(round(hz)),
            }
        )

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

    def _start(self) -> dict[str, np.ndarray]:
        given = self.config["start"]
        if given is not None:
            return {i: np.asarray(z, dtype=float) for i, z in given.items()}
        return start_states(self.scenario, self.np_random)

    def _reset(self) -> None:
        sc = self.scenario
        self.start = self._start()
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
        for start in traffic_starts(sc, self.start, self.np_random):
            lane = self.road.network.get_lane(highway_lane_index(sc.road, start.lane))
            s = float(lane.local_coordinates(np.array([start.x, 0.0]))[0])
            vehicle = IDMVehicle(self.road, lane.position(s, 0.0), lane.heading_at(s), start.v)
            vehicle.randomize_behavior()
            self.road.vehicles.append(vehicle)

    def muacp_action(self, commands: Mapping[str, np.ndarray]) -> tuple[np.ndarray, ...]:
        """highway-env's action (normalized ``[a, steering]`` per fleet vehicle) for muacp
        commands ``[a, delta]`` by vehicle id: steering matched or raw (``steering``),
        braking no harder than stops the car in one step (highway-env lets cars reverse)."""
        sc = self.scenario
        low, high = self.steer_range
        out = []
        for spec, vehicle in zip(sc.vehicles, self.controlled_vehicles, strict=True):
            a, delta = (float(c) for c in commands[spec.id])
            a = max(a, -float(vehicle.speed) / sc.dt)
            if self.config["steering"] == "matched":
                delta = matched_steering(delta, spec.geometry, spec.geometry.length)
            out.append(
                np.array(
                    [
                        normalized_action(a, sc.limits.a_min, sc.limits.a_max),
                        normalized_action(delta, low, high),
                    ]
                )
            )
        return tuple(out)

    def _in_target_lane(self, spec: Any, vehicle: Vehicle) -> bool:
        road = self.scenario.road
        lane = self.scenario.target_lane(spec)
        lateral = abs(float(vehicle.position[1]) - road.lane_centre(lane))
        heading = abs(math.remainder(float(vehicle.heading) - road.heading(lane), 2 * math.pi))
        return lateral <= IN_LANE[0] and heading <= IN_LANE[1]

    def vehicle_rewards(self) -> dict[str, dict[str, float]]:
        """The reward terms of this step for each fleet vehicle by id, each in [0, 1]
        (module docstring)."""
        sc = self.scenario
        out = {}
        for s, v in zip(sc.vehicles, self.controlled_vehicles, strict=True):
            along = v.speed * math.cos(v.heading - sc.road.heading(s.lane))
            out[s.id] = {
                "progress": min(max(along, 0.0), sc.limits.v_max) / sc.limits.v_max,
                "lane": float(self._in_target_lane(s, v)),
                "collision": float(v.crashed),
                "off_road": float(not v.on_road),
            }
        return out

    def _rewards(self, action: Any) -> dict[str, float]:
        """The reward terms of this step, each a fleet mean in [0, 1] (module docstring)."""
        terms = list(self.vehicle_rewards().values())
        return {k: float(np.mean([t[k] for t in terms])) for k in REWARD_WEIGHTS}

    def _reward(self, action: Any) -> float:
        weights = self.config["reward_weights"]
        return float(sum(weights[k] * value for k, value in self._rewards(action).items()))

    def _is_terminated(self) -> bool:
        return any(v.crashed or not v.on_road for v in self.controlled_vehicles)

    def _is_truncated(self) -> bool:
        return self.steps >= self.scenario.steps


def register_env() -> None:
    """Register :class:`MuacpHighwayEnv` with gymnasium as :data:`ENV_ID` (once; ``import
    muacp`` has done it already, :mod:`muacp.adapters.gym_registration`)."""
    register(gym)


register_env()
