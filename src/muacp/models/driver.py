"""Human drivers: the Intelligent Driver Model and MOBIL lane changes (SPEC section 8).

A human-driven vehicle (``role: HV``) belongs to no fleet and is driven by a driver model,
the field's standard pair:

* **IDM** (Treiber, Hennecke, Helbing 2000), longitudinal:
  ``a = a_max (1 - (v / v_0)^delta - (s* / s)^2)`` with the desired gap
  ``s* = s_0 + v T + v (v - v_lead) / (2 sqrt(a_max b))`` (at least 0), ``s`` the bumper
  gap to the vehicle ahead, ``v_0`` the desired speed, ``T`` the time gap, ``s_0`` the
  standstill gap, ``a_max`` the acceleration and ``b`` the comfortable deceleration; with no
  vehicle ahead only the free-road term ``a_max (1 - (v / v_0)^delta)``.
* **MOBIL** (Kesting, Treiber, Helbing 2007), lane changes: the driver ``c`` changes to the
  next lane when it is *safe*, ``a~_n >= -b_safe`` for the new follower ``n`` after the
  change, and *worth it*,
  ``a~_c - a_c + p ((a~_n - a_n) + (a~_o - a_o)) > Delta a_th + bias``,
  ``o`` the old follower, ``~`` after the change, ``p`` the politeness (0: selfish), every
  acceleration by the IDM with the driver's own parameters (its model of the others).

Politeness also says whether a driver **yields** to a vehicle merging in front of it (this
project's reading of "courtesy", not part of MOBIL): it brakes for the merging vehicle
before that one is in its lane only when that costs at most ``p b``; politeness 0 never
yields, the worst case for a platoon that merges among humans.

:class:`DriverSettings` is one vehicle's driver (a style, ``timid``, ``normal`` or
``aggressive``, with any parameter overridden); :class:`DriverSpread` draws drivers per run
from uniform ranges (the ``traffic:`` block's cars). Both resolve to :class:`DriverParams`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from muacp.models.checks import short_repr

STYLES = ("timid", "normal", "aggressive")
"""Driver styles of :class:`DriverSettings`."""


@dataclass(frozen=True)
class DriverParams:
    """A resolved driver: every parameter a number.

    :param desired_speed: ``v_0`` [m/s]
    :param time_gap: ``T`` [s]
    :param min_gap: ``s_0``, the standstill bumper gap [m]
    :param accel: ``a_max`` [m/s^2]
    :param decel: ``b``, the comfortable deceleration [m/s^2]
    :param delta: the IDM's acceleration exponent [-]
    :param politeness: MOBIL's ``p`` [-]; also the share of ``b`` it brakes to yield
    :param threshold: MOBIL's ``Delta a_th`` [m/s^2]
    :param safe_decel: MOBIL's ``b_safe`` [m/s^2]
    :param lane_change_time: duration of a lane change [s]
    :param max_brake: the hardest braking it can apply [m/s^2]
    """

    desired_speed: float
    time_gap: float = 1.5
    min_gap: float = 2.0
    accel: float = 1.5
    decel: float = 2.0
    delta: float = 4.0
    politeness: float = 0.3
    threshold: float = 0.2
    safe_decel: float = 4.0
    lane_change_time: float = 4.0
    max_brake: float = 8.0


_STYLE_VALUES: dict[str, dict[str, float]] = {
    "timid": {
        "time_gap": 2.0,
        "min_gap": 3.0,
        "accel": 1.0,
        "decel": 1.5,
        "politeness": 0.5,
        "threshold": 0.3,
        "safe_decel": 2.0,
        "lane_change_time": 5.0,
    },
    "normal": {
        "time_gap": 1.5,
        "min_gap": 2.0,
        "accel": 1.5,
        "decel": 2.0,
        "politeness": 0.3,
        "threshold": 0.2,
        "safe_decel": 4.0,
        "lane_change_time": 4.0,
    },
    "aggressive": {
        "time_gap": 0.8,
        "min_gap": 1.5,
        "accel": 2.5,
        "decel": 3.0,
        "politeness": 0.0,
        "threshold": 0.1,
        "safe_decel": 6.0,
        "lane_change_time": 3.0,
    },
}
"""Parameters of each style; ``delta`` 4 and ``max_brake`` 8 m/s^2 for all."""

_BOUNDS: dict[str, tuple[float, float, str]] = {
    "desired_speed": (0.0, 100.0, "[m/s]"),
    "time_gap": (0.1, 10.0, "[s]"),
    "min_gap": (0.0, 50.0, "[m]"),
    "accel": (0.1, 10.0, "[m/s^2]"),
    "decel": (0.1, 10.0, "[m/s^2]"),
    "delta": (1.0, 10.0, "[-]"),
    "politeness": (0.0, 2.0, "[-]"),
    "threshold": (0.0, 10.0, "[m/s^2]"),
    "safe_decel": (0.1, 20.0, "[m/s^2]"),
    "lane_change_time": (1.0, 20.0, "[s]"),
    "max_brake": (0.5, 20.0, "[m/s^2]"),
}
"""Plausible range of every driver parameter (name: low, high, unit)."""


def _check(name: str, value: object) -> None:
    low, high, unit = _BOUNDS[name]
    if (
        isinstance(value, bool)
        or not isinstance(value, int | float)
        or not math.isfinite(value)
        or not low <= value <= high
    ):
        raise ValueError(
            f"{name}: must be a number in [{low:g}, {high:g}] {unit}, got {short_repr(value)}"
        )


@dataclass(frozen=True)
class DriverSettings:
    """One human driver (a scenario vehicle's optional ``driver:`` block): a style, and any
    parameter of :class:`DriverParams` set apart from it (None: the style's value; the
    desired speed defaults to the vehicle's ``speed``, else its start speed).

    :param style: ``timid``, ``normal`` (the default) or ``aggressive``
    """

    style: str = "normal"
    desired_speed: float | None = None
    time_gap: float | None = None
    min_gap: float | None = None
    accel: float | None = None
    decel: float | None = None
    delta: float | None = None
    politeness: float | None = None
    threshold: float | None = None
    safe_decel: float | None = None
    lane_change_time: float | None = None
    max_brake: float | None = None

    def __post_init__(self) -> None:
        if self.style not in STYLES:
            raise ValueError(
                f"style: must be one of {', '.join(STYLES)}, got {short_repr(self.style)}"
            )
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name != "style" and value is not None:
                _check(f.name, value)

    def params(self, desired_speed: float) -> DriverParams:
        """The resolved driver; ``desired_speed`` [m/s] unless this block sets one."""
        values = dict(_STYLE_VALUES[self.style])
        values["desired_speed"] = desired_speed
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name != "style" and value is not None:
                values[f.name] = float(value)
        return DriverParams(**values)


@dataclass(frozen=True)
class Spread:
    """A uniform range ``[low, high]`` a value is drawn from per vehicle and run; in YAML a
    number (a fixed value) or ``[low, high]``.

    :param low: lowest value
    :param high: highest value, at least ``low``
    """

    low: float
    high: float

    def __post_init__(self) -> None:
        for value in (self.low, self.high):
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ValueError(f"must be a number or [low, high], got {short_repr(value)}")
            if not math.isfinite(value):
                raise ValueError(f"must be finite, got {short_repr(value)}")
        if self.high < self.low:
            raise ValueError(f"[low, high] must have low <= high, got [{self.low}, {self.high}]")

    def draw(self, rng: np.random.Generator) -> float:
        """One value (a fixed value draws nothing from ``rng``)."""
        if self.high == self.low:
            return float(self.low)
        return float(rng.uniform(self.low, self.high))


@dataclass(frozen=True)
class DriverSpread:
    """The drivers of a ``traffic:`` block, drawn per car and run: each parameter uniform
    over its range (a number: fixed). The defaults span the styles of
    :class:`DriverSettings`, timid to aggressive; the desired speed is the car's drawn
    speed. Parameters as :class:`DriverParams`."""

    time_gap: Spread = Spread(0.8, 2.0)
    min_gap: Spread = Spread(1.5, 3.0)
    accel: Spread = Spread(1.0, 2.5)
    decel: Spread = Spread(1.5, 3.0)
    politeness: Spread = Spread(0.0, 0.5)
    threshold: Spread = Spread(0.1, 0.3)
    safe_decel: Spread = Spread(2.0, 6.0)
    lane_change_time: Spread = Spread(3.0, 5.0)
    max_brake: Spread = Spread(8.0, 8.0)

    def __post_init__(self) -> None:
        for f in fields(self):
            spread = getattr(self, f.name)
            _check(f.name, spread.low)
            _check(f.name, spread.high)

    def draw(self, desired_speed: float, rng: np.random.Generator) -> DriverParams:
        """One driver, its parameters drawn in field order."""
        values = {f.name: getattr(self, f.name).draw(rng) for f in fields(self)}
        return DriverParams(desired_speed=desired_speed, **values)


def idm(v: float, gap: float | None, v_lead: float, p: DriverParams) -> float:
    """The IDM's acceleration [m/s^2] (module docstring) of a driver ``p`` at speed ``v``
    [m/s]; ``gap`` the bumper gap [m] to the vehicle ahead (None or ``inf``: a free road),
    floored at 0.1 m, ``v_lead`` that vehicle's speed [m/s]; the desired gap ``s*`` floored
    at 0, the desired speed at 0.1 m/s."""
    free = 1.0 - (v / max(p.desired_speed, 0.1)) ** p.delta
    if gap is None or not math.isfinite(gap):
        return p.accel * free
    s_star = p.min_gap + v * p.time_gap + v * (v - v_lead) / (2.0 * math.sqrt(p.accel * p.decel))
    return p.accel * (free - (max(s_star, 0.0) / max(gap, 0.1)) ** 2)


@dataclass(frozen=True)
class MobilAccelerations:
    """The IDM accelerations of one MOBIL decision [m/s^2] (``None``: no such vehicle).

    :param own: ``a_c``, the changing driver's now
    :param own_after: ``a~_c``, after the change
    :param new_follower: ``a_n``, the new follower's now
    :param new_follower_after: ``a~_n``
    :param old_follower: ``a_o``, the old follower's now
    :param old_follower_after: ``a~_o``
    """

    own: float
    own_after: float
    new_follower: float | None = None
    new_follower_after: float | None = None
    old_follower: float | None = None
    old_follower_after: float | None = None


def mobil_safe(acc: MobilAccelerations, safe_decel: float) -> bool:
    """MOBIL's safety criterion: ``a~_n >= -b_safe`` (true without a new follower)."""
    return acc.new_follower_after is None or acc.new_follower_after >= -safe_decel


def mobil_incentive(acc: MobilAccelerations, politeness: float) -> float:
    """MOBIL's incentive ``a~_c - a_c + p ((a~_n - a_n) + (a~_o - a_o))`` [m/s^2]; a
    missing follower contributes 0."""
    others = 0.0
    if acc.new_follower is not None and acc.new_follower_after is not None:
        others += acc.new_follower_after - acc.new_follower
    if acc.old_follower is not None and acc.old_follower_after is not None:
        others += acc.old_follower_after - acc.old_follower
    return acc.own_after - acc.own + politeness * others


def mobil_change(acc: MobilAccelerations, params: DriverParams, bias: float = 0.0) -> bool:
    """Whether MOBIL changes lane: safe and worth more than ``threshold + bias``."""
    return mobil_safe(acc, params.safe_decel) and (
        mobil_incentive(acc, params.politeness) > params.threshold + bias
    )
