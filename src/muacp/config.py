"""Configuration of a scenario: road, vehicles, limits, weights, planner and solver settings.

Every block is a frozen dataclass validated in ``__post_init__``; a bad value raises
``ValueError`` whose message starts with the field's name. Defaults are the paper's
Evaluation section as read by SPEC section 2: ``a in [-4, 4] m/s^2``, ``|da| <= 0.3 m/s^2``
per step, ``delta in [-0.3, 0.3] rad``, ``|d delta/dt| <= 0.2 rad/s``, ``dt = 0.05 s``,
``T = 100`` steps, ``Q_z = diag(1, 100, 1, 0.1)``, ``Q_u = diag(1, 1)``, ``Q_du = diag(1, 1)``.

This module holds the whole :class:`Scenario`; the planners' blocks (weights, planner,
solver and formation settings) are in :mod:`muacp.planner_config`, the vehicles' (vehicle
entries, traffic, recorded vehicles, replay) in :mod:`muacp.vehicle_config`, and every one
of them can be imported from here.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from muacp.choices import SOLVERS as SOLVERS
from muacp.models.checks import (
    identifier,
    in_range,
    short_repr,
)
from muacp.models.driver import DriverSettings as DriverSettings
from muacp.models.driver import DriverSpread as DriverSpread
from muacp.models.limits import Limits
from muacp.models.network import SumoNetwork
from muacp.models.road import Road
from muacp.models.vehicle import VehicleGeometry as VehicleGeometry
from muacp.planner_config import MARGIN_SOURCES as MARGIN_SOURCES
from muacp.planner_config import MAX_HORIZON as MAX_HORIZON
from muacp.planner_config import (
    MAX_STEPS,
    FormationSettings,
    PlannerSettings,
    SolverSettings,
    Weights,
)
from muacp.planner_config import MAX_WEIGHT as MAX_WEIGHT
from muacp.planner_config import REGULARIZER_NORMS as REGULARIZER_NORMS
from muacp.uncertainty.faults import FaultSettings
from muacp.uncertainty.settings import (
    CommunicationSettings,
    PerceptionSettings,
    StartJitter,
    TrackingSettings,
    WeatherSettings,
)
from muacp.vehicle_config import MAX_RECORDED_STATES as MAX_RECORDED_STATES
from muacp.vehicle_config import (
    MAX_VEHICLES,
    RecordedVehicle,
    ReplaySettings,
    TrafficSettings,
    VehicleSpec,
)
from muacp.vehicle_config import REPLAY_MODES as REPLAY_MODES
from muacp.vehicle_config import ROLES as ROLES
from muacp.vehicle_config import TRUCK as TRUCK


@dataclass(frozen=True)
class Scenario:
    """A complete, validated scenario.

    :param name: short name, used for output folders: an identifier
        (:data:`muacp.models.checks.IDENTIFIER`)
    :param vehicles: the vehicles (at most 200), exactly one LV per fleet
    :param road: the road
    :param dt: control and simulation step, in [0.001, 1] [s]
    :param steps: episode length ``T``, at most 100000 [steps]
    :param seed: seed of every random stream of the run, in [0, 2^64 - 1]
    :param limits: actuator and state limits
    :param weights: cost weights
    :param planner: RC-MPC settings
    :param solver: how the MPC is solved
    :param formation: slot spacing, gap acceptance and what a formation is
    :param tested: ids of the vehicles the averaged metrics use, at least one (default, left
        out: all FVs)
    :param perception: how vehicles perceive each other
    :param communication: V2V connectivity
    :param weather: rain and grip
    :param start_jitter: random offsets of the start states, drawn per run from its seed
    :param traffic: uncontrolled traffic of an outside simulator
    :param tracking: the Kalman filter and covariance margin of the ``cov`` method
    :param faults: injected faults (:mod:`muacp.uncertainty.faults`), all off by default
    :param description: free text
    :param humans: the human-driven vehicles (``role: HV``); a vehicle of ``vehicles`` with
        that role is moved here when the scenario is made, so ``vehicles`` holds the fleets
        alone (in YAML both are listed under ``vehicles``)
    :param recorded: recorded vehicles replayed along their trajectories (2D simulator)
    :param replay: how they move (replayed, or reactive along their recorded paths)
    :param sumo: a SUMO network the road and traffic come from (inert without one)
    """

    name: str
    vehicles: tuple[VehicleSpec, ...]
    road: Road = field(default_factory=Road)
    dt: float = 0.05
    steps: int = 100
    seed: int = 0
    limits: Limits = field(default_factory=Limits)
    weights: Weights = field(default_factory=Weights)
    planner: PlannerSettings = field(default_factory=PlannerSettings)
    solver: SolverSettings = field(default_factory=SolverSettings)
    formation: FormationSettings = field(default_factory=FormationSettings)
    tested: tuple[str, ...] | None = None
    perception: PerceptionSettings = field(default_factory=PerceptionSettings)
    communication: CommunicationSettings = field(default_factory=CommunicationSettings)
    weather: WeatherSettings = field(default_factory=WeatherSettings)
    start_jitter: StartJitter = field(default_factory=StartJitter)
    traffic: TrafficSettings = field(default_factory=TrafficSettings)
    tracking: TrackingSettings = field(default_factory=TrackingSettings)
    faults: FaultSettings = field(default_factory=FaultSettings)
    description: str = ""
    humans: tuple[VehicleSpec, ...] = ()
    recorded: tuple[RecordedVehicle, ...] = ()
    replay: ReplaySettings = field(default_factory=ReplaySettings)
    sumo: SumoNetwork = field(default_factory=SumoNetwork)

    def __post_init__(self) -> None:
        identifier("name", self.name)
        if any(v.role == "HV" for v in self.vehicles):  # the fleets apart from the humans
            object.__setattr__(
                self, "humans", self.humans + tuple(v for v in self.vehicles if v.role == "HV")
            )
            object.__setattr__(self, "vehicles", tuple(v for v in self.vehicles if v.role != "HV"))
        for k, spec in enumerate(self.humans):
            if spec.role != "HV":
                raise ValueError(f"humans[{k}].role: must be HV, got {short_repr(spec.role)}")
        in_range("dt", self.dt, 1.0e-3, 1.0, "[s]")
        if (
            isinstance(self.steps, bool)
            or not isinstance(self.steps, int)
            or not 1 <= self.steps <= MAX_STEPS
        ):
            raise ValueError(
                f"steps: must be an integer in [1, {MAX_STEPS}], got {short_repr(self.steps)}"
            )
        if (
            isinstance(self.seed, bool)
            or not isinstance(self.seed, int)
            or not 0 <= self.seed < 2**64
        ):
            raise ValueError(
                f"seed: must be an integer in [0, 2^64 - 1], got {short_repr(self.seed)}"
            )
        if not self.vehicles:
            raise ValueError("vehicles: at least one fleet vehicle (an LV) is needed")
        total = len(self.vehicles) + len(self.humans)
        if total > MAX_VEHICLES:
            raise ValueError(f"vehicles: at most {MAX_VEHICLES} vehicles, got {total}")
        self._check_vehicles()
        self._check_formation_gap()

    def _check_open(self, lane: int, x: float, field_name: str) -> None:
        """Refuse a start outside the road: past the end or before the start of its lane."""
        if self.road.is_open(lane, x):
            return
        start = self.road.start_of(lane, x)  # the next start ahead
        if start is not None:
            raise ValueError(
                f"{field_name}: {x:g} m is before the start of lane {lane} ({start:g} m)"
            )
        end = self.road.stretches(lane)[-1][1]  # closed, and no start ahead: past the last end
        raise ValueError(f"{field_name}: {x:g} m is past the end of lane {lane} ({end:g} m)")

    def _check_vehicles(self) -> None:
        fleet_ids = {v.id for v in self.vehicles}
        humans: set[str] = set()
        for k, spec in enumerate(self.humans):
            if spec.id in humans or spec.id in fleet_ids:
                raise ValueError(f"humans[{k}].id: duplicate id {spec.id!r}")
            humans.add(spec.id)
            self.road.check_lane(spec.lane, f"humans[{k}].lane")
            self._check_open(spec.lane, spec.x, f"humans[{k}].x")
            if abs(spec.heading) > self.limits.phi_max:
                raise ValueError(f"humans[{k}].heading: above limits.phi_max")
        for k, rec in enumerate(self.recorded):
            if rec.id in humans or rec.id in fleet_ids:
                raise ValueError(f"recorded[{k}].id: duplicate id {rec.id!r}")
            humans.add(rec.id)
        ids: set[str] = set()
        for i, spec in enumerate(self.vehicles):
            if spec.id in ids:
                raise ValueError(f"vehicles[{i}].id: duplicate id {spec.id!r}")
            ids.add(spec.id)
            self.road.check_lane(spec.lane, f"vehicles[{i}].lane")
            self._check_open(spec.lane, spec.x, f"vehicles[{i}].x")
            if spec.target_lane is not None:
                self.road.check_lane(spec.target_lane, f"vehicles[{i}].target_lane")
                if self.road.direction(spec.target_lane) != self.road.direction(spec.lane):
                    raise ValueError(
                        f"vehicles[{i}].target_lane: lane {spec.target_lane} carries the other "
                        "direction of traffic"
                    )
            if spec.v > self.limits.v_max:
                raise ValueError(f"vehicles[{i}].v: above limits.v_max ({self.limits.v_max})")
            if abs(spec.heading) > self.limits.phi_max:
                raise ValueError(f"vehicles[{i}].heading: above limits.phi_max")
        leaders: dict[str, list[VehicleSpec]] = {}
        for spec in self.vehicles:
            leaders.setdefault(spec.fleet, [])
            if spec.role == "LV":
                leaders[spec.fleet].append(spec)
        for fleet in sorted(leaders):
            if len(leaders[fleet]) != 1:
                raise ValueError(
                    f"vehicles: fleet {fleet!r} needs exactly one LV, has {len(leaders[fleet])}"
                )
        for i, spec in enumerate(self.vehicles):
            if self.road.direction(spec.lane) != self.road.direction(leaders[spec.fleet][0].lane):
                raise ValueError(
                    f"vehicles[{i}].lane: fleet {spec.fleet!r} must drive in one direction"
                )
        for i, spec in enumerate(self.vehicles):
            goal = self.target_lane(spec)
            if self.road.end_of(goal, spec.x) is not None:
                field_name = "target_lane" if spec.target_lane is not None else "lane"
                raise ValueError(
                    f"vehicles[{i}].{field_name}: the vehicle's target lane {goal} ends "
                    f"(road.lane_ends); a formation forms in a lane that goes on"
                )
            start = self.road.start_of(goal, spec.x)
            if start is not None and self.road.direction(goal) * (spec.x - start) < 0:
                field_name = "target_lane" if spec.target_lane is not None else "lane"
                raise ValueError(
                    f"vehicles[{i}].{field_name}: the vehicle's target lane {goal} begins at "
                    f"{start:g} m, ahead of it (road.lane_starts); a formation forms in a lane "
                    "that is there"
                )
        for name, vid in self.faults.vehicle_ids():
            if vid not in ids:
                raise ValueError(f"faults.{name}: unknown vehicle id {short_repr(vid)}")
        for k, lane in enumerate(self.traffic.lanes or ()):
            self.road.check_lane(lane, f"traffic.lanes[{k}]")
        if self.tested is not None:
            if not self.tested:
                raise ValueError("tested: must name at least one vehicle (leave it out: all FVs)")
            listed: set[str] = set()
            for name in self.tested:
                if name not in ids:
                    raise ValueError(f"tested: unknown vehicle id {short_repr(name)}")
                if name in listed:
                    raise ValueError(f"tested: {name!r} is listed twice")
                listed.add(name)

    def _check_formation_gap(self) -> None:
        """A fixed formation gap must leave, between the two longest vehicles of every
        fleet (the slots are assigned from the states, so any two may end up neighbours),
        a bumper gap that the standstill gap, the merge's gap acceptance and the least
        final headway all allow at the fleet's speed (its LV's ``speed``, else its start
        speed): ``max(s_0, d_min + s_0 + T_a v, h_min v)``; a smaller one deadlocks (no FV
        can ever merge into its slot) or can never count as a formation."""
        gap = self.planner.formation_gap
        if gap is None:
            return
        form = self.formation
        for fleet in sorted({v.fleet for v in self.vehicles}):
            lengths = sorted(v.geometry.length for v in self.vehicles if v.fleet == fleet)
            if len(lengths) < 2:
                continue
            bodies = 0.5 * (lengths[-1] + lengths[-2])
            need = bodies + form.standstill_gap
            if gap < need:
                raise ValueError(
                    f"planner.formation_gap: {gap} m cannot hold fleet {fleet!r} (needs >= "
                    f"{need:g} m: vehicles of {lengths[-1]:g} m and {lengths[-2]:g} m with "
                    f"formation.standstill_gap {form.standstill_gap:g} m between)"
                )
            lv = next(v for v in self.vehicles if v.fleet == fleet and v.role == "LV")
            speed = lv.v if lv.speed is None else lv.speed
            bumper = gap - bodies
            for rule, need_bumper in (
                (
                    "the gap acceptance d_min + standstill_gap + accept_time * v",
                    self.planner.d_min + form.standstill_gap + form.accept_time * speed,
                ),
                ("min_headway * v", form.min_headway * speed),
            ):
                if bumper < need_bumper - 1e-9:
                    raise ValueError(
                        f"planner.formation_gap: {gap} m leaves fleet {fleet!r} a {bumper:g} "
                        f"m bumper gap at {speed:g} m/s, below {rule} = {need_bumper:g} m "
                        f"(needs >= {bodies + need_bumper:g} m; null: time-gap slots)"
                    )

    def vehicle(self, vehicle_id: str) -> VehicleSpec:
        """The spec of ``vehicle_id`` (a fleet vehicle or a human-driven one)."""
        for spec in (*self.vehicles, *self.humans):
            if spec.id == vehicle_id:
                return spec
        raise KeyError(vehicle_id)

    def leader_of(self, spec: VehicleSpec) -> VehicleSpec:
        """The LV of ``spec``'s fleet."""
        return next(v for v in self.vehicles if v.fleet == spec.fleet and v.role == "LV")

    def target_lane(self, spec: VehicleSpec) -> int:
        """Lane ``spec`` must end in: its own target, else its fleet's LV target / lane."""
        if spec.target_lane is not None:
            return spec.target_lane
        leader = self.leader_of(spec)
        return leader.target_lane if leader.target_lane is not None else leader.lane

    def tested_ids(self) -> tuple[str, ...]:
        """Vehicles the averaged metrics use."""
        if self.tested is not None:
            return self.tested
        fvs = tuple(v.id for v in self.vehicles if v.role == "FV")
        return fvs or tuple(v.id for v in self.vehicles)


def formation_slots(scenario: Scenario) -> dict[str, int]:
    """Slot of every FV behind its LV (1 = right behind).

    Explicit ``slot`` values are kept; the other FVs of a fleet fill the free slots in the
    order of their start position along the driving direction, front first.
    """
    slots: dict[str, int] = {}
    for fleet in sorted({v.fleet for v in scenario.vehicles}):
        fvs = [v for v in scenario.vehicles if v.fleet == fleet and v.role == "FV"]
        taken = {v.slot for v in fvs if v.slot is not None}
        if len(taken) != sum(v.slot is not None for v in fvs):
            raise ValueError(f"vehicles: fleet {fleet!r} has two FVs with the same slot")
        direction = scenario.road.direction(scenario.leader_of(fvs[0]).lane) if fvs else 1
        free = (s for s in range(1, len(fvs) + len(taken) + 1) if s not in taken)
        for spec in sorted(fvs, key=lambda v: -direction * v.x):
            slots[spec.id] = spec.slot if spec.slot is not None else next(free)
    return slots
