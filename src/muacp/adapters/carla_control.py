"""CARLA's controls for muacp's commands (no server needed).

Control. ``delta`` (muacp, positive = left) becomes ``steer = -delta / max_steer`` (CARLA,
positive = right); the acceleration command becomes throttle / brake through a speed
controller: the commands integrate into a speed reference, tracked by feed-forward
``a / a_max`` (or ``a / |a_min|`` for braking) plus PI on the speed error
(:class:`SpeedController`).

Rain. ``r`` [mm/h] sets CARLA's precipitation, deposits and wetness, saturating at
``RAIN_FULL`` mm/h (:func:`rain_weather`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from muacp.models.limits import Limits

RAIN_FULL = 50.0
"""Rain rate at which CARLA's precipitation reaches 100 [mm/h]."""
DEFAULT_MAX_STEER = math.radians(70.0)
"""Front-wheel steering angle at ``steer = 1`` when the vehicle's physics say nothing [rad]."""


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
