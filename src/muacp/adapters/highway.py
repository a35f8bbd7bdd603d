"""A muacp fleet inside highway-env (optional extra ``muacp[highway]``, highway-env >= 1.12).

highway-env's own simulation moves the ground truth (:class:`HighwayPlant`): the scenario
as a highway-env environment (:class:`muacp.adapters.platoon_env.MuacpHighwayEnv`, whose
docstring says how its road, vehicles, steering and traffic relate to muacp's), stepped with
the fleet's commands; what the planners know comes from highway-env's state passed through
muacp's perception and V2V models (:class:`muacp.simulation.simulator.Simulator`), never
from muacp's own plant. Rendered frames (``record``) are drawn off screen
(:func:`render_frame`) and written by :func:`write_gif`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from highway_env.envs.common.graphics import EnvViewer
from highway_env.vehicle.kinematics import Vehicle

from muacp.adapters.platoon_env import (
    ENV_ID,
    STEERING_MODES,
    MuacpHighwayEnv,
    highway_lane_index,
    matched_steering,
    normalized_action,
    road_network,
)
from muacp.adapters.traffic import idm_desired_gap, traffic_starts
from muacp.config import Scenario
from muacp.models.vehicle import VehicleGeometry
from muacp.simulation.plant import Plant, TrafficVehicle
from muacp.uncertainty.motion import actuate

__all__ = [
    "ENV_ID",
    "HighwayPlant",
    "HighwaySettings",
    "MuacpHighwayEnv",
    "highway_lane_index",
    "idm_desired_gap",
    "matched_steering",
    "normalized_action",
    "render_frame",
    "road_network",
    "traffic_starts",
    "vehicle_state",
    "write_gif",
]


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
        st = self.settings
        config = {
            "scenario": self.scenario,
            "start": dict(states),
            "steering": st.steering,
            "screen_width": st.screen[0],
            "screen_height": st.screen[1],
            "scaling": st.scaling,
            "offscreen_rendering": True,
        }
        self.env = MuacpHighwayEnv(config, render_mode="rgb_array" if st.record else None)
        self.env.reset(seed=seed)
        self.frames = []
        self._crashed, self._traffic_crashed, self._step = {}, set(), 0
        self._record()
        return {i: vehicle_state(v) for i, v in self.fleet.items()}

    def step(
        self, commands: Mapping[str, np.ndarray], time: float, rng: np.random.Generator
    ) -> dict[str, np.ndarray]:
        assert self.env is not None
        sc = self.scenario
        fleet = self.fleet
        applied = {
            vid: actuate(np.asarray(commands[vid], float), time, sc.weather, sc.limits, rng)
            for vid in fleet
        }
        self.env.step(self.env.muacp_action(applied))  # its reward and termination unused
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
            frame = render_frame(self.env)
            if frame is not None:
                self.frames.append(np.asarray(frame, dtype=np.uint8))

    def close(self) -> None:
        if self.env is not None:
            self.env.close()
            self.env = None


def render_frame(env: MuacpHighwayEnv) -> np.ndarray | None:
    """highway-env's rendered frame ``(H, W, 3)`` of ``env`` (render mode ``rgb_array``).

    highway-env's viewer switches its drawing off when ``SDL_VIDEODRIVER`` is ``dummy``
    (every frame stays black), yet off-screen rendering draws on plain surfaces that need no
    display at all: the viewer is made here and its drawing kept on, whatever the variable
    says (this module sets it to ``offscreen`` when it is unset).
    """
    if env.viewer is None:
        env.viewer = EnvViewer(env)
    env.viewer.enabled = True
    return env.render()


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
