"""Scenario settings of the three uncertainties, and time schedules of their levels.

A level that may change over time (the V2V connectivity ``sigma_t``, the rain rate ``r_t``)
is a :class:`Schedule`: in YAML either a number or a list of ``[time_s, value]`` pairs,
piecewise constant from each time on.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from muacp.models.checks import integer, short_repr

PERCEPTION_MODELS = ("perfect", "noise", "lidar")
CONFIDENCE_MODELS = ("constant", "coupled")
"""How the ``noise`` model sets ``rho``: given, or drawn from range and occlusion."""
MAX_SCHEDULE_POINTS = 1000
MAX_TIME = 1.0e6
"""Latest time of a schedule point [s]."""


def _number(name: str, value: object, low: float = -math.inf, high: float = math.inf) -> None:
    if (
        isinstance(value, bool)
        or not isinstance(value, int | float)
        or not math.isfinite(value)
        or not low <= value <= high
    ):
        shown = short_repr(value)
        raise ValueError(f"{name}: must be a number in [{low:g}, {high:g}], got {shown}")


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
        if len(self.points) > MAX_SCHEDULE_POINTS:
            raise ValueError(
                f"at most {MAX_SCHEDULE_POINTS} [time, value] points, got {len(self.points)}"
            )
        times = [p[0] for p in self.points]
        if any(not 0.0 <= t <= MAX_TIME for t in times):
            raise ValueError(f"times must lie in [0, {MAX_TIME:g}] s")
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


DETECTION_MODELS = ("always", "range_occlusion")
"""Whether a sensor reports every vehicle (``always``, idealised) or misses some."""


@dataclass(frozen=True)
class SensorFailures:
    """How a sensor fails (:mod:`muacp.uncertainty.sensor_failures`), on top of any
    perception model; all off by default (the idealised sensors).

    :param detection: ``always`` (every vehicle is reported, the idealised sensor) or
        ``range_occlusion``: each vehicle is reported with probability
        ``p_d = detect_max (1 - hidden) max(0, 1 - (r / range)^2)``, ``r`` the centre
        distance, ``hidden`` the occluded share of its angular extent, ``range`` the
        perception range: a fully hidden car or one beyond range is never reported
    :param detect_max: ``p_d`` of a near, fully visible vehicle, in (0, 1] [-]
    :param false_positives: mean number of ghost boxes per observer and step (Poisson), in
        [0, 10] [-]; each lies uniformly within range on the road, with the nominal car's
        size, the lane's heading, the observer's speed +-3 m/s and a confidence drawn in
        [0.1, 0.5]
    :param size_error: half range of the relative error of each box's length and width,
        uniform, in [0, 0.9] [-]
    :param anonymous: boxes carry no ground-truth ids (labels ``d<k>`` in a random order
        each step): each fleet vehicle associates them to its own tracks
        (:mod:`muacp.uncertainty.association`); V2V messages keep their sender's real id
    """

    detection: str = "always"
    detect_max: float = 0.99
    false_positives: float = 0.0
    size_error: float = 0.0
    anonymous: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.anonymous, bool):
            raise ValueError(f"anonymous: must be true or false, got {short_repr(self.anonymous)}")
        if self.detection not in DETECTION_MODELS:
            raise ValueError(
                f"detection: must be one of {', '.join(DETECTION_MODELS)}, "
                f"got {short_repr(self.detection)}"
            )
        _number("detect_max", self.detect_max, 1e-6, 1.0)
        _number("false_positives", self.false_positives, 0.0, 10.0)
        _number("size_error", self.size_error, 0.0, 0.9)

    @property
    def active(self) -> bool:
        return (
            self.detection != "always"
            or self.false_positives > 0
            or self.size_error > 0
            or self.anonymous
        )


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
    :param confidence_model: ``constant`` (the default: ``rho`` is ``confidence``, or drawn
        uniformly up to ``confidence_high``, whatever the geometry) or ``coupled`` (noise):
        each observer-target detection gets ``rho = (1 - hidden) max(0, 1 - r / range)``
        from the centre distance ``r`` and the fraction ``hidden`` of the target's angular
        extent behind other vehicles' boxes, and its deviation is scaled by
        ``(1 - rho) / (1 - confidence)``: the configured ranges hold at ``rho = confidence``
        (which must then be below 1), and the error grows with ``1 - rho``
    :param correlation_time: how long a deviation persists [s] (noise): 0 draws a fresh
        deviation every step; ``tau > 0`` makes each observer-target deviation a stationary
        Gauss-Markov process with correlation ``exp(-dt / tau)`` per step, mapped to the
        same uniform ranges (a value far beyond the episode holds one deviation per run)
    :param beams: lidar beams over 360 degrees [-]
    :param range: lidar range [m]
    :param range_noise: standard deviation of the lidar range noise [m]
    :param full_view_points: lidar returns that give confidence ``1 - 1/e`` [-]
    :param failures: misses, false positives and box-size errors on top of the model
        (:class:`SensorFailures`; off by default); ``range`` is their perception range
    """

    model: str = "perfect"
    dx: float = 1.0
    dy: float = 1.0
    dphi: float = 0.5
    dv: float = 1.0
    confidence: float = 0.7
    confidence_high: float | None = None
    confidence_model: str = "constant"
    correlation_time: float = 0.0
    beams: int = 720
    range: float = 60.0
    range_noise: float = 0.03
    full_view_points: float = 12.0
    failures: SensorFailures = field(default_factory=SensorFailures)

    def __post_init__(self) -> None:
        if self.model not in PERCEPTION_MODELS:
            raise ValueError(
                f"model: must be one of {', '.join(PERCEPTION_MODELS)}, got {self.model!r}"
            )
        for name in ("dx", "dy", "dv"):
            _number(name, getattr(self, name), 0.0, 100.0)
        _number("dphi", self.dphi, 0.0, math.pi)
        _number("range_noise", self.range_noise, 0.0, 10.0)
        _number("correlation_time", self.correlation_time, 0.0, MAX_TIME)
        _number("confidence", self.confidence, 0.0, 1.0)
        if self.confidence_high is not None:
            _number("confidence_high", self.confidence_high, self.confidence, 1.0)
        self._check_coupling()
        integer("beams", self.beams, 8, 10_000)
        _number("range", self.range, 1.0, 1000.0)
        _number("full_view_points", self.full_view_points, 1.0, 10_000.0)

    def _check_coupling(self) -> None:
        if self.confidence_model not in CONFIDENCE_MODELS:
            raise ValueError(
                f"confidence_model: must be one of {', '.join(CONFIDENCE_MODELS)}, "
                f"got {short_repr(self.confidence_model)}"
            )
        if self.confidence_model != "coupled":
            return
        if self.confidence >= 1.0:
            raise ValueError(
                "confidence: must be below 1 with confidence_model coupled (it is the "
                f"confidence at which the configured deviations hold), got {self.confidence!r}"
            )
        if self.confidence_high is not None:
            raise ValueError(
                "confidence_high: not used with confidence_model coupled (rho comes from "
                "range and occlusion); leave it out"
            )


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
        _number("rain_ref", self.rain_ref, 1e-6, 500.0)
        _number("grip_loss", self.grip_loss, 0.0, 0.95)
        _number("accel_noise", self.accel_noise, 0.0, 20.0)
        _number("steer_noise", self.steer_noise, 0.0, 1.0)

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
        _number("x", self.x, 0.0, 1000.0)
        _number("v", self.v, 0.0, 100.0)

    @property
    def active(self) -> bool:
        return self.x > 0 or self.v > 0


@dataclass(frozen=True)
class TrackingSettings:
    """The per-target Kalman filter of the ``cov`` method and its chance-constraint margin
    (:mod:`muacp.uncertainty.tracking`).

    A box of confidence ``rho`` is a measurement whose standard deviations are
    ``std_ref (floor + (1 - rho) / (1 - reference_confidence))``: ``std_ref`` at the
    reference confidence, ``floor std_ref`` for a report of confidence 1 (a V2V self-report).
    The defaults match the Table I protocol: ``U[-1, 1]`` has the standard deviation
    ``1 / sqrt(3) = 0.577`` at ``rho = 0.7`` (``U[-0.5, 0.5]`` rad: 0.289).

    :param position_std: position standard deviation of a box at ``reference_confidence``,
        per axis [m]
    :param heading_std: heading standard deviation at ``reference_confidence`` [rad]
    :param speed_std: speed standard deviation at ``reference_confidence`` [m/s]
    :param reference_confidence: the confidence at which those hold [-], below 1
    :param floor: the standard deviations at ``rho = 1``, as a fraction of them [-]
    :param accel_std: process noise of the constant-velocity model: standard deviation of
        the white acceleration on each axis [m/s^2]
    :param max_coast: steps a track is predicted without a measurement before it is
        dropped [steps]
    :param margin_k: the margin is ``d_min + margin_k sigma``, ``sigma`` the track's
        position standard deviation along the line between the two vehicles [-]
    """

    position_std: float = 0.577
    heading_std: float = 0.289
    speed_std: float = 0.577
    reference_confidence: float = 0.7
    floor: float = 0.05
    accel_std: float = 2.0
    max_coast: int = 20
    margin_k: float = 2.0

    def __post_init__(self) -> None:
        _number("position_std", self.position_std, 1e-6, 100.0)
        _number("heading_std", self.heading_std, 1e-6, math.pi)
        _number("speed_std", self.speed_std, 1e-6, 100.0)
        _number("reference_confidence", self.reference_confidence, 0.0, 0.99)
        _number("floor", self.floor, 1e-6, 10.0)
        _number("accel_std", self.accel_std, 1e-6, 100.0)
        _number("margin_k", self.margin_k, 0.0, 10.0)
        integer("max_coast", self.max_coast, 0, 100_000)

    def stds(self, confidence: float) -> tuple[float, float, float]:
        """Position [m], heading [rad] and speed [m/s] standard deviations of a box of
        confidence ``confidence``."""
        rho = min(max(float(confidence), 0.0), 1.0)
        scale = self.floor + (1.0 - rho) / (1.0 - self.reference_confidence)
        return (scale * self.position_std, scale * self.heading_std, scale * self.speed_std)
