"""Scenario settings of the three uncertainties, and time schedules of their levels.

A level that may change over time (the V2V connectivity ``sigma_t``, the rain rate ``r_t``)
is a :class:`Schedule`: in YAML either a number or a list of ``[time_s, value]`` pairs,
piecewise constant from each time on.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

PERCEPTION_MODELS = ("perfect", "noise", "lidar")


def _number(name: str, value: object, low: float = -math.inf, high: float = math.inf) -> None:
    if (
        isinstance(value, bool)
        or not isinstance(value, int | float)
        or not math.isfinite(value)
        or not low <= value <= high
    ):
        raise ValueError(f"{name}: must be a number in [{low}, {high}], got {value!r}")


@dataclass(frozen=True)
class Schedule:
    """A level over time: ``value(t)`` is the value of the last point with ``time <= t``.

    :param points: ``((time_s, value), ...)`` in increasing time; the first time must be 0
    """

    points: tuple[tuple[float, float], ...]

    @classmethod
    def constant(cls, value: float) -> Schedule:
        return cls(((0.0, float(value)),))

    def __post_init__(self) -> None:
        if not self.points:
            raise ValueError("must have at least one [time, value] point")
        times = [p[0] for p in self.points]
        if times[0] != 0.0 or any(b <= a for a, b in zip(times, times[1:], strict=False)):
            raise ValueError("times must start at 0 and increase")

    def value(self, time: float) -> float:
        """The level at ``time`` [s]."""
        out = self.points[0][1]
        for t, v in self.points:
            if t <= time + 1e-12:
                out = v
        return out

    def check(self, name: str, low: float, high: float) -> None:
        for _, v in self.points:
            _number(name, v, low, high)


@dataclass(frozen=True)
class PerceptionSettings:
    """How vehicles perceive each other, eq. (21)-(22).

    :param model: ``perfect``, ``noise`` (the paper's Table I protocol) or ``lidar``
    :param dx: half range of the uniform longitudinal deviation [m] (noise)
    :param dy: half range of the uniform lateral deviation [m] (noise)
    :param dphi: half range of the uniform heading deviation [rad] (noise)
    :param dv: half range of the uniform speed deviation [m/s] (noise)
    :param confidence: confidence ``rho`` of every noisy detection, or the low end of a
        uniform draw when ``confidence_high`` is set [-]
    :param confidence_high: high end of the uniform confidence draw, or None [-]
    :param correlation_time: how long a deviation persists [s] (noise): 0 draws a fresh
        deviation every step; ``tau > 0`` makes each observer-target deviation a stationary
        Gauss-Markov process with correlation ``exp(-dt / tau)`` per step, mapped to the
        same uniform ranges (a value far beyond the episode holds one deviation per run)
    :param beams: lidar beams over 360 degrees [-]
    :param range: lidar range [m]
    :param range_noise: standard deviation of the lidar range noise [m]
    :param full_view_points: lidar returns that give confidence ``1 - 1/e`` [-]
    """

    model: str = "perfect"
    dx: float = 1.0
    dy: float = 1.0
    dphi: float = 0.5
    dv: float = 1.0
    confidence: float = 0.7
    confidence_high: float | None = None
    correlation_time: float = 0.0
    beams: int = 720
    range: float = 60.0
    range_noise: float = 0.03
    full_view_points: float = 12.0

    def __post_init__(self) -> None:
        if self.model not in PERCEPTION_MODELS:
            raise ValueError(
                f"model: must be one of {', '.join(PERCEPTION_MODELS)}, got {self.model!r}"
            )
        for name in ("dx", "dy", "dphi", "dv", "range_noise", "correlation_time"):
            _number(name, getattr(self, name), 0.0)
        _number("confidence", self.confidence, 0.0, 1.0)
        if self.confidence_high is not None:
            _number("confidence_high", self.confidence_high, self.confidence, 1.0)
        if isinstance(self.beams, bool) or not isinstance(self.beams, int) or self.beams < 8:
            raise ValueError(f"beams: must be an integer >= 8, got {self.beams!r}")
        _number("range", self.range, 1.0)
        _number("full_view_points", self.full_view_points, 1.0)


@dataclass(frozen=True)
class CommunicationSettings:
    """V2V links, eq. (18): every directed link is up with probability ``sigma_t``.

    :param sigma: connectivity probability ``sigma_t`` [-] (a schedule)
    """

    sigma: Schedule = Schedule.constant(1.0)

    def __post_init__(self) -> None:
        self.sigma.check("sigma", 0.0, 1.0)


@dataclass(frozen=True)
class WeatherSettings:
    """Rain and the grip it costs (the simulator's motion uncertainty, SPEC section 4).

    At rain rate ``r`` the tyres transmit ``g(r) = 1 - grip_loss * min(r / rain_ref, 1)`` of
    the commanded acceleration and steering, plus Gaussian noise of standard deviation
    ``accel_noise * min(r / rain_ref, 1)`` [m/s^2] and ``steer_noise * min(r / rain_ref, 1)``
    [rad] on each.

    :param rain: rain rate ``r_t`` [mm/h] (a schedule)
    :param rain_ref: rain rate of full grip loss and noise [mm/h]
    :param grip_loss: fraction of the commands lost at ``rain_ref`` [-]
    :param accel_noise: acceleration noise at ``rain_ref`` [m/s^2]
    :param steer_noise: steering noise at ``rain_ref`` [rad]
    """

    rain: Schedule = Schedule.constant(0.0)
    rain_ref: float = 50.0
    grip_loss: float = 0.35
    accel_noise: float = 0.3
    steer_noise: float = 0.01

    def __post_init__(self) -> None:
        self.rain.check("rain", 0.0, 500.0)
        _number("rain_ref", self.rain_ref, 1e-6)
        _number("grip_loss", self.grip_loss, 0.0, 0.95)
        _number("accel_noise", self.accel_noise, 0.0)
        _number("steer_noise", self.steer_noise, 0.0)

    def severity(self, time: float) -> float:
        """``min(r_t / rain_ref, 1)`` in [0, 1]."""
        return min(self.rain.value(time) / self.rain_ref, 1.0)


@dataclass(frozen=True)
class StartJitter:
    """Random start of each run: uniform offsets added to every vehicle's start.

    Draws that would put two vehicles' footprints closer than 1 m are drawn again.

    :param x: half range of the longitudinal offset [m]
    :param v: half range of the speed offset [m/s]
    """

    x: float = 0.0
    v: float = 0.0

    def __post_init__(self) -> None:
        _number("x", self.x, 0.0)
        _number("v", self.v, 0.0)

    @property
    def active(self) -> bool:
        return self.x > 0 or self.v > 0
