"""Actuator and state limits, eq. (7)-(9), and the one place commands are clipped to them.

``a in [a_min, a_max]`` (eq. 8), ``|delta| <= delta_max`` (eq. 8), ``|a_t - a_(t-1)| <= da_max``
per step and ``|delta_t - delta_(t-1)| <= ddelta_max dt`` (eq. 9); ``0 <= v <= v_max`` and
``|phi| <= phi_max`` (eq. 7, the heading relative to the lane direction).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from muacp.models.checks import at_most, finite, positive


@dataclass(frozen=True)
class Limits:
    """Actuator and state limits, eq. (7)-(9).

    :param a_min: lowest acceleration, in [-20, 0) [m/s^2]
    :param a_max: highest acceleration, in (0, 20] [m/s^2]
    :param da_max: largest change of acceleration between two steps, in (0, 20]
        [m/s^2 per step]
    :param delta_max: largest steering angle magnitude, in (0, pi/2) [rad]
    :param ddelta_max: largest steering rate magnitude, in (0, 10] [rad/s]
    :param v_max: highest speed, in (0, 100] [m/s] (the lowest is 0)
    :param phi_max: largest heading magnitude relative to the lane direction, in (0, pi/2)
        [rad]
    """

    a_min: float = -4.0
    a_max: float = 4.0
    da_max: float = 0.3
    delta_max: float = 0.3
    ddelta_max: float = 0.2
    v_max: float = 30.0
    phi_max: float = 0.6

    def __post_init__(self) -> None:
        finite("a_min", self.a_min)
        positive("a_max", self.a_max)
        if self.a_min >= 0:
            raise ValueError(f"a_min: must be negative (braking) [m/s^2], got {self.a_min!r}")
        for name in ("da_max", "delta_max", "ddelta_max", "v_max", "phi_max"):
            positive(name, getattr(self, name))
        if self.phi_max >= math.pi / 2:
            raise ValueError(f"phi_max: must be below pi/2 [rad], got {self.phi_max!r}")
        if self.delta_max >= math.pi / 2:
            raise ValueError(f"delta_max: must be below pi/2 [rad], got {self.delta_max!r}")
        if self.a_min < -20.0:
            raise ValueError(f"a_min: must be at least -20 [m/s^2], got {self.a_min!r}")
        at_most("a_max", self.a_max, 20.0, "[m/s^2]")
        at_most("da_max", self.da_max, 20.0, "[m/s^2 per step]")
        at_most("ddelta_max", self.ddelta_max, 10.0, "[rad/s]")
        at_most("v_max", self.v_max, 100.0, "[m/s]")


def clip_command(
    u: np.ndarray, limits: Limits, u_last: np.ndarray | None = None, dt: float = 0.0
) -> np.ndarray:
    """``u = [a, delta]`` (or ``(..., 2)``) clipped to the input rates of eq. (9) around
    ``u_last`` when given (``da_max`` per step, ``ddelta_max dt``), then to the ranges of
    eq. (8) [m/s^2, rad]."""
    u = np.asarray(u, dtype=float)
    if u_last is not None:
        rate = np.array([limits.da_max, limits.ddelta_max * dt])
        u = np.clip(u, u_last - rate, u_last + rate)
    return np.clip(u, [limits.a_min, -limits.delta_max], [limits.a_max, limits.delta_max])
