"""Configuration of the vehicles: a scenario's vehicle entries, its human-driven traffic,
recorded vehicles and how they are replayed, each a frozen dataclass validated in
``__post_init__`` as :mod:`muacp.config` says; that module re-exports every name here."""

from __future__ import annotations

from dataclasses import dataclass, field

from muacp.models.checks import (
    at_most,
    finite,
    identifier,
    in_range,
    positive,
    short_repr,
)
from muacp.models.driver import DriverSettings, DriverSpread
from muacp.models.vehicle import VehicleGeometry, scaled_geometry

ROLES = ("LV", "FV", "HV")
"""Vehicle roles: a fleet's leader and followers, and human-driven vehicles (in no fleet)."""


MAX_VEHICLES = 200
"""Most vehicles of a scenario (and of its uncontrolled traffic) [-]."""


MAX_RECORDED_STATES = 100000
"""Most states of one recorded trajectory [-]."""


@dataclass(frozen=True)
class RecordedVehicle:
    """A recorded vehicle (e.g. of a CommonRoad benchmark) replayed along its trajectory: it
    is in no fleet, never sends or hears V2V, and does not react to anyone; fleet vehicles
    know it only through perception (:mod:`muacp.simulation.replay`).

    :param id: its id, an identifier unique in the scenario
    :param states: ``(x, y, phi, v)`` in the road's frame at ``start``, ``start + step``, ...
        [m, m, rad, m/s]
    :param start: time of the first state [s]
    :param step: time between two states, in [0.001, 10] [s]
    :param length: body length [m]
    :param width: body width [m]
    """

    id: str
    states: tuple[tuple[float, float, float, float], ...]
    start: float = 0.0
    step: float = 0.1
    length: float = 4.5
    width: float = 1.8

    def __post_init__(self) -> None:
        identifier("id", self.id)
        if not 1 <= len(self.states) <= MAX_RECORDED_STATES:
            raise ValueError(
                f"states: needs 1 to {MAX_RECORDED_STATES} states, got {len(self.states)}"
            )
        for k, state in enumerate(self.states):
            for j, value in enumerate(state):
                finite(f"states[{k}][{j}]", value)
        in_range("start", self.start, 0.0, 1.0e6, "[s]")
        in_range("step", self.step, 1.0e-3, 10.0, "[s]")
        VehicleGeometry(length=self.length, width=self.width)  # checks both

    @property
    def geometry(self) -> VehicleGeometry:
        """Its body, with axles scaled from muacp's default car by its length."""
        return scaled_geometry(self.length, self.width)


REPLAY_MODES = ("replay", "reactive")
"""How recorded vehicles move: along their records, or along their recorded paths at IDM
speeds (:mod:`muacp.simulation.replay`)."""


@dataclass(frozen=True)
class ReplaySettings:
    """How the recorded vehicles of ``recorded`` move.

    :param mode: ``replay`` (their recorded trajectories, reacting to no one) or
        ``reactive`` (their recorded paths, at the speed of an IDM driver whose desired
        speed is the recorded one, behind whatever is ahead on the path)
    :param driver: that IDM driver (default: the ``normal`` style; ``desired_speed`` is
        the record's and cannot be set)
    """

    mode: str = "replay"
    driver: DriverSettings = field(default_factory=DriverSettings)

    def __post_init__(self) -> None:
        if self.mode not in REPLAY_MODES:
            raise ValueError(
                f"mode: must be one of {', '.join(REPLAY_MODES)}, got {short_repr(self.mode)}"
            )
        if self.driver.desired_speed is not None:
            raise ValueError("driver.desired_speed: a recorded vehicle's is its record's")


@dataclass(frozen=True)
class VehicleSpec:
    """One vehicle of the scenario and its task.

    :param id: unique name, an identifier (:data:`muacp.models.checks.IDENTIFIER`)
    :param role: ``LV`` (leader, one per fleet), ``FV`` (follower) or ``HV`` (human-driven:
        in no fleet, never sends or hears V2V, driven by its ``driver``; known to the fleet
        only through perception)
    :param fleet: name of the platoon the vehicle belongs to, an identifier (not used for
        an HV)
    :param lane: start lane index
    :param x: start longitudinal position, in [-1e5, 1e5] [m]
    :param v: start speed, in [0, 100] and at most ``limits.v_max`` [m/s]
    :param target_lane: lane of the formation (FV default: its LV's target lane; LV: own lane)
    :param y_offset: start lateral offset from the lane centre, in [-20, 20] [m]
    :param heading: start heading relative to the lane direction, at most
        ``limits.phi_max`` in magnitude [rad]
    :param slot: formation slot behind the LV, 1 = right behind (default: by start position)
    :param speed: desired cruise speed of an LV or an HV, in (0, 100] [m/s] (default: start
        speed)
    :param geometry: body and axle geometry
    :param driver: an HV's driver model (:class:`muacp.models.driver.DriverSettings`;
        default: the ``normal`` style)
    """

    id: str
    role: str
    lane: int
    x: float
    v: float
    fleet: str = "A"
    target_lane: int | None = None
    y_offset: float = 0.0
    heading: float = 0.0
    slot: int | None = None
    speed: float | None = None
    geometry: VehicleGeometry = field(default_factory=VehicleGeometry)
    driver: DriverSettings | None = None

    def __post_init__(self) -> None:
        identifier("id", self.id)
        if self.role not in ROLES:
            raise ValueError(f"role: must be 'LV', 'FV' or 'HV', got {short_repr(self.role)}")
        if self.role == "HV":
            for name in ("target_lane", "slot"):
                if getattr(self, name) is not None:
                    raise ValueError(f"{name}: a human-driven vehicle (HV) has no {name}")
        elif self.driver is not None:
            raise ValueError("driver: only a human-driven vehicle (role HV) has a driver model")
        identifier("fleet", self.fleet)
        in_range("x", self.x, -1.0e5, 1.0e5, "[m]")
        in_range("y_offset", self.y_offset, -20.0, 20.0, "[m]")
        finite("heading", self.heading)  # and below limits.phi_max, checked by the scenario
        in_range("v", self.v, 0.0, 100.0, "[m/s]")
        if self.speed is not None:
            in_range("speed", self.speed, 0.0, 100.0, "[m/s]", open_low=True)
        if self.slot is not None and (
            isinstance(self.slot, bool)
            or not isinstance(self.slot, int)
            or not 1 <= self.slot <= MAX_VEHICLES
        ):
            raise ValueError(
                f"slot: must be an integer in [1, {MAX_VEHICLES}], got {short_repr(self.slot)}"
            )
        if self.role == "LV" and self.slot is not None:
            raise ValueError("slot: only followers (FV) have a formation slot")


TRUCK = VehicleGeometry(length=12.0, width=2.5, lf=3.5, lr=3.5)
"""Body of a truck among the ``traffic:`` block's cars [m]."""


@dataclass(frozen=True)
class TrafficSettings:
    """Traffic that is not part of any fleet.

    In the embedded 2D simulator these are human-driven cars (IDM and MOBIL,
    :mod:`muacp.models.driver`), drawn per run from the run's seed: ``density`` cars per
    kilometre in every lane of ``lanes`` (or ``vehicles`` cars in all, spread over them),
    placed uniformly at random between ``extent[0]`` behind the rearmost and ``extent[1]``
    ahead of the foremost fleet vehicle of their direction, anywhere a car fits (inside the
    gaps the fleet merges into too): every bumper gap at least ``min_start_gap`` plus
    ``start_headway`` times the speed of the car behind, and every footprint at least 1 m
    from every other. Outside simulators own their traffic (``--sim highway``: highway-env's
    IDM / MOBIL vehicles placed by its ``create_random`` ahead of the fleet; ``sumo``: SUMO's
    cars around it) and take ``vehicles`` only. The fleet perceives traffic like any other
    vehicle but never hears it over V2V.

    :param vehicles: how many, at most 200 [-]
    :param speed: range their initial (and desired) speeds are drawn from, within [0, 100]
        [m/s]
    :param spacing: spacing ratio of highway-env's generator (1 = its default, 2 = twice as
        sparse), in (0, 100] [-]
    :param lanes: lanes they may start in (default: every lane of the road)
    :param density: human-driven cars per kilometre and lane (2D), in [0, 150] [1/km]
    :param extent: ``(behind, ahead)`` of the fleet over which the 2D simulator places them
        [m]
    :param speed_offset: when set, each car's speed is drawn from this range around the
        mean start speed of the fleet vehicles of its direction instead of from ``speed``
        [m/s] (2D)
    :param trucks: share of the cars that are trucks (12 m x 2.5 m), in [0, 1] [-] (2D)
    :param driver: the distribution their drivers are drawn from (2D)
    :param min_start_gap: least bumper gap between two cars of one lane at the start [m]
        (2D)
    :param start_headway: time headway added to it at the start, times the speed of the
        car behind [s] (2D)
    """

    vehicles: int = 0
    speed: tuple[float, float] = (10.0, 15.0)
    spacing: float = 1.0
    lanes: tuple[int, ...] | None = None
    density: float = 0.0
    extent: tuple[float, float] = (100.0, 150.0)
    speed_offset: tuple[float, float] | None = None
    trucks: float = 0.0
    driver: DriverSpread = field(default_factory=DriverSpread)
    min_start_gap: float = 3.0
    start_headway: float = 0.5

    def __post_init__(self) -> None:
        if (
            isinstance(self.vehicles, bool)
            or not isinstance(self.vehicles, int)
            or not 0 <= self.vehicles <= MAX_VEHICLES
        ):
            raise ValueError(
                f"vehicles: must be an integer in [0, {MAX_VEHICLES}], got "
                f"{short_repr(self.vehicles)}"
            )
        lo, hi = self.speed
        if not (
            isinstance(lo, int | float) and isinstance(hi, int | float) and 0 <= lo <= hi <= 100
        ):
            raise ValueError(
                f"speed: must be [low, high] with 0 <= low <= high <= 100 [m/s], got "
                f"{short_repr(self.speed)}"
            )
        positive("spacing", self.spacing)
        at_most("spacing", self.spacing, 100.0)
        if self.lanes is not None and not self.lanes:
            raise ValueError("lanes: must list at least one lane")
        in_range("density", self.density, 0.0, 150.0, "[1/km]")
        for k, value in enumerate(self.extent):
            in_range(f"extent[{k}]", value, 0.0, 10_000.0, "[m]")
        if self.speed_offset is not None:
            lo, hi = self.speed_offset
            in_range("speed_offset[0]", lo, -100.0, 100.0, "[m/s]")
            in_range("speed_offset[1]", hi, lo, 100.0, "[m/s]")
        in_range("trucks", self.trucks, 0.0, 1.0)
        in_range("min_start_gap", self.min_start_gap, 0.0, 100.0, "[m]")
        in_range("start_headway", self.start_headway, 0.0, 10.0, "[s]")
        if self.density > 0 and self.vehicles > 0:
            raise ValueError("density: give density or vehicles, not both")

    @property
    def active(self) -> bool:
        """The block asks for any car."""
        return self.vehicles > 0 or self.density > 0
