"""Configuration of a scenario: road, vehicles, limits, weights, planner and solver settings.

Every block is a frozen dataclass validated in ``__post_init__``; a bad value raises
``ValueError`` whose message starts with the field's name. Defaults are the paper's
Evaluation section as read by SPEC section 2: ``a in [-4, 4] m/s^2``, ``|da| <= 0.3 m/s^2``
per step, ``delta in [-0.3, 0.3] rad``, ``|d delta/dt| <= 0.2 rad/s``, ``dt = 0.05 s``,
``T = 100`` steps, ``Q_z = diag(1, 100, 1, 0.1)``, ``Q_u = diag(1, 1)``, ``Q_du = diag(1, 1)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from muacp.choices import SOLVERS
from muacp.models.checks import (
    at_most,
    finite,
    identifier,
    in_range,
    nonneg_vector,
    positive,
    short_repr,
)
from muacp.models.driver import DriverSettings, DriverSpread
from muacp.models.limits import Limits
from muacp.models.road import Road
from muacp.models.vehicle import VehicleGeometry, scaled_geometry
from muacp.uncertainty.faults import FaultSettings
from muacp.uncertainty.settings import (
    CommunicationSettings,
    PerceptionSettings,
    StartJitter,
    TrackingSettings,
    WeatherSettings,
)

ROLES = ("LV", "FV", "HV")
"""Vehicle roles: a fleet's leader and followers, and human-driven vehicles (in no fleet)."""
REGULARIZER_NORMS = ("unweighted", "q_weighted", "lateral")
"""Norms of the motion regularizer of eq. (17)
(:func:`muacp.planning.problem.regularizer_weights`)."""
MARGIN_SOURCES = ("prediction", "confidence")
"""How an uncertainty-aware method's margin of eq. (21) is fed
(:func:`muacp.planning.neighbours.margin_confidence`)."""

MAX_VEHICLES = 200
"""Most vehicles of a scenario (and of its uncontrolled traffic) [-]."""
MAX_STEPS = 100_000
"""Longest episode [steps] (5000 s at the default 0.05 s step)."""
MAX_HORIZON = 200
"""Longest MPC horizon [steps]."""
MAX_WEIGHT = 1.0e12
"""Largest cost weight [-]."""


@dataclass(frozen=True)
class Weights:
    """Cost weights of eq. (16) (diagonals) and of the road-edge slack.

    :param q_z: state tracking weights for ``[x, y, phi, v]``
    :param q_u: input weights for ``[a, delta]``
    :param q_du: input-rate weights for ``[da, ddelta]``
    :param road_slack: weight of the soft road-edge constraint's slack [1/m and 1/m^2]; above
        ``margin_slack``, so that a vehicle squeezed between a neighbour's margin and the
        road edge gives up margin (a hedge against uncertainty), not the road
    :param margin_slack: weight of the soft collision margins' slack (eq. 14a)
    """

    q_z: tuple[float, float, float, float] = (1.0, 100.0, 1.0, 0.1)
    q_u: tuple[float, float] = (1.0, 1.0)
    q_du: tuple[float, float] = (1.0, 1.0)
    road_slack: float = 2.0e5
    margin_slack: float = 1.0e5

    def __post_init__(self) -> None:
        nonneg_vector("q_z", self.q_z, 4)
        nonneg_vector("q_u", self.q_u, 2)
        nonneg_vector("q_du", self.q_du, 2)
        positive("road_slack", self.road_slack)
        positive("margin_slack", self.margin_slack)
        for name in ("q_z", "q_u", "q_du", "road_slack", "margin_slack"):
            value = getattr(self, name)
            at_most(name, max(value) if isinstance(value, tuple) else value, MAX_WEIGHT)


_PLANNER_CAPS = (
    ("horizon", MAX_HORIZON, "[steps]"),
    ("max_neighbours", 50, "[-]"),
    ("check_steps", MAX_HORIZON, "[steps]"),
    ("feedback_window", 10_000, "[steps]"),
    ("plan_memory", MAX_STEPS, "[steps]"),
    ("d_min", 50.0, "[m]"),
    ("d_max", 50.0, "[m]"),
    ("formation_gap", 1000.0, "[m]"),
    ("neighbour_range", 10_000.0, "[m]"),
    ("check_tolerance", 10.0, "[m]"),
    ("lane_change_factor", 100.0, "[-]"),
    ("gap_time_constant", 1000.0, "[s]"),
    ("slot_catch_up", 10.0, "[-]"),
    ("backup_decel", 20.0, "[m/s^2]"),
    ("lane_change_heading", 1.5, "[rad]"),
    ("lane_change_accel", 50.0, "[m/s^2]"),
    ("reference_reset", 100.0, "[m]"),
    ("alpha", 1.0e6, "[-]"),
    ("alpha_rain", 500.0, "[mm/h]"),
)
"""Plausibility bounds of :class:`PlannerSettings` (name, largest value, unit)."""


@dataclass(frozen=True)
class PlannerSettings:
    """Settings of the RC-MPC planner shared by every vehicle of a scenario.

    :param horizon: MPC horizon ``N`` [steps]; 30 (1.5 s) by default: on the
        interaction suite and Table I no worse than 20 anywhere (docs/results/)
    :param model: dynamics inside the MPC: ``exact`` (eq. 2) or ``small_angle`` (eq. 11)
    :param d_min: minimum safe distance between footprints, eq. (13)-(14) [m]
    :param formation_gap: a fixed centre-to-centre gap between formation slots (the paper's
        reading) [m]; None (the default) spaces slots by the ``formation`` block's time gap;
        a gap that the standstill gap, the merge's gap acceptance or ``min_headway`` at the
        fleet's speed cannot allow is refused by the scenario
    :param max_neighbours: OBCA neighbour slots of each vehicle's MPC, fixed at build [-]
    :param neighbour_range: vehicles farther than this get no slot [m]
    :param check_steps: plan steps checked by the pre-collision check; 0 turns the check off
        (plans are executed unchecked, a failed solve still brakes) [steps]
    :param check_tolerance: distance below the margin tolerated by the check [m]
    :param lane_change_factor: lane-change duration over the jerk-limited minimum [-]
    :param gap_time_constant: time constant for closing a formation-slot error [s]
    :param slot_catch_up: largest speed offset the reference uses to close a slot error, as
        a fraction of the slot's speed (at least 2 m/s) [-]
    :param d_max: margin added at zero detection confidence, ``d_max_k`` of eq. (21) [m]
    :param backup_decel: the least braking of the backup plan [m/s^2]
    :param lane_change_heading: largest heading the lane-change reference asks for [rad]
    :param lane_change_accel: largest lateral acceleration the reference asks for [m/s^2]
    :param reference_reset: lateral error that restarts the reference from the state [m]
    :param alpha: the motion regularizer's penalty index ``alpha_t`` at rain rate
        ``alpha_rain`` (eq. 17); ``alpha_t = alpha * r_t / alpha_rain`` [-]
    :param alpha_rain: rain rate at which ``alpha_t = alpha`` [mm/h]; None (the default):
        the scenario's reference heavy rain ``weather.rain_ref`` (SPEC 4; until December
        2026 it was 1 mm/h, i.e. ``alpha`` per mm/h)
    :param regularizer_norm: the norm of ``||z_hat - z||^2`` in eq. (17): ``unweighted``
        (the default, the paper's), ``q_weighted`` (with ``Q_z``) or ``lateral`` (the
        lateral position only)
    :param feedback_window: steps of wheel feedback the mismatch estimate uses [-]
    :param plan_memory: how many steps a neighbour's last broadcast plan still predicts it
        when no fresh message arrives (V2V loss), the plan read at its age; 0 uses only the
        last step's messages, the paper's literal reading [steps]
    :param margin_source: what the ``rho`` of eq. (21) is for an uncertainty-aware method
        (MUACP): ``prediction`` (the default) follows the source of each neighbour's
        prediction, the plan's age for one predicted from a broadcast plan (fresh or
        remembered), the fused box's confidence for one predicted from perception;
        ``confidence``, the literal reading, takes the fused box's confidence whatever
        predicts the neighbour (:func:`muacp.planning.neighbours.margin_confidence`)
    """

    horizon: int = 30
    model: str = "exact"
    d_min: float = 0.5
    formation_gap: float | None = None
    max_neighbours: int = 5
    neighbour_range: float = 60.0
    check_steps: int = 10
    check_tolerance: float = 0.05
    lane_change_factor: float = 1.6
    gap_time_constant: float = 1.0
    slot_catch_up: float = 0.4
    d_max: float = 2.0
    backup_decel: float = 2.0
    lane_change_heading: float = 0.25
    lane_change_accel: float = 3.0
    reference_reset: float = 0.75
    alpha: float = 0.1
    alpha_rain: float | None = None
    regularizer_norm: str = "unweighted"
    feedback_window: int = 20
    plan_memory: int = 10
    margin_source: str = "prediction"

    def __post_init__(self) -> None:
        if self.margin_source not in MARGIN_SOURCES:
            raise ValueError(
                f"margin_source: must be one of {', '.join(MARGIN_SOURCES)}, "
                f"got {short_repr(self.margin_source)}"
            )
        for name in ("d_max", "backup_decel", "alpha"):
            finite(name, getattr(self, name))
            if getattr(self, name) < 0:
                raise ValueError(f"{name}: must be >= 0, got {getattr(self, name)!r}")
        for name in ("horizon", "max_neighbours", "feedback_window"):
            _integer(name, getattr(self, name), 1)
        _integer("check_steps", self.check_steps, 0)
        _integer("plan_memory", self.plan_memory, 0)
        if self.model not in ("exact", "small_angle"):
            raise ValueError(f"model: must be 'exact' or 'small_angle', got {self.model!r}")
        finite("d_min", self.d_min)
        if self.d_min < 0:
            raise ValueError(f"d_min: must be >= 0 [m], got {self.d_min!r}")
        if self.formation_gap is not None:
            positive("formation_gap", self.formation_gap)
        for name in (
            "neighbour_range",
            "lane_change_factor",
            "gap_time_constant",
            "slot_catch_up",
            "lane_change_heading",
            "lane_change_accel",
            "reference_reset",
        ):
            positive(name, getattr(self, name))
        if self.alpha_rain is not None:
            positive("alpha_rain", self.alpha_rain)
        if self.regularizer_norm not in REGULARIZER_NORMS:
            raise ValueError(
                f"regularizer_norm: must be one of {', '.join(REGULARIZER_NORMS)}, "
                f"got {short_repr(self.regularizer_norm)}"
            )
        finite("check_tolerance", self.check_tolerance)
        if self.check_tolerance < 0:
            raise ValueError(f"check_tolerance: must be >= 0 [m], got {self.check_tolerance!r}")
        if self.lane_change_factor < 1:
            raise ValueError(f"lane_change_factor: must be >= 1, got {self.lane_change_factor!r}")
        for name, high, unit in _PLANNER_CAPS:
            at_most(name, getattr(self, name), high, unit)


@dataclass(frozen=True)
class SolverSettings:
    """How the MPC of eq. (16) is solved: the transcription and its knobs, apart from what
    the planner does (:class:`PlannerSettings`).

    :param name: ``fast`` (sequential QP with fixed separating planes, IPOPT as fallback),
        ``ipopt`` (primal-dual warm-started IPOPT) or ``reference`` (plain IPOPT, primal
        warm start only; the benchmark's baseline)
    :param max_iter: IPOPT iteration limit per solve: the planning call's deterministic
        deadline (a solve that reaches it is a missed deadline, ``backup:deadline``) [-]
    :param tol: IPOPT convergence tolerance [-]
    :param fallback_hold: steps IPOPT keeps planning after the fast path failed [steps]
    :param sqp_iterations: most SQP iterations per fast solve [-]
    :param sqp_trust: initial SQP trust region on every input [m/s^2 or rad]
    :param sqp_tolerance: largest hard-constraint violation of an accepted fast plan; a
        margin intrusion beyond it marks the plan soft [m, rad, m/s]
    :param sqp_step_tol: the SQP stops when no input moves more than this [m/s^2 or rad]
    :param deadline: wall time a planning call may take: the whole call's optimizer, fast
        path and IPOPT fallback alike, stops once the call has run ``deadline`` less 5 ms
        (kept for the safety check): the SQP between its QPs and each QP by DAQP's time
        limit, IPOPT by its iteration hook, and no IPOPT solve runs longer than
        ``deadline`` (its ``max_wall_time``); the safety net behind ``max_iter`` and
        ``sqp_iterations`` on a loaded machine (it makes a run depend on the machine's
        speed, so it sits above what those iterations take); a fast solve stopped there
        keeps its last accepted plan when that plan meets every hard constraint, otherwise
        the solve counts as failed, no fallback runs, and the backup plan is taken,
        ``backup:deadline`` [s]; None: no deadline (the benchmark's plain-IPOPT reference)
    :param qp_warm_start: start each QP of a fast solve after the first from the last QP's
        multipliers, matched row by row (:mod:`muacp.planning.sqp`): far fewer DAQP
        iterations where many rows bind (soft margins), the same QP optima within DAQP's
        tolerances (plans can differ at the SQP's step tolerance where the penalized
        objective is flat); off by default: with it on, the suites keep their successes
        but the fast path falls back to IPOPT more often (docs/results/benchmark.md)
    :param qp_iterations: DAQP's active-set iteration limit per QP of a fast solve (a QP
        that reaches it is a failed QP: the trust region shrinks); the QPs of one solve are
        at most ``sqp_iterations``, and each also stops at the call's deadline (DAQP's own
        time limit) [-]
    """

    name: str = "fast"
    max_iter: int = 25
    tol: float = 1.0e-6
    fallback_hold: int = 0
    sqp_iterations: int = 6
    sqp_trust: float = 1.0
    sqp_tolerance: float = 1.0e-3
    sqp_step_tol: float = 1.0e-4
    deadline: float | None = 0.05
    qp_warm_start: bool = False
    qp_iterations: int = 2000

    def __post_init__(self) -> None:
        if self.name not in SOLVERS:
            shown = short_repr(self.name)
            raise ValueError(f"name: must be one of {', '.join(SOLVERS)}, got {shown}")
        _integer("max_iter", self.max_iter, 1)
        _integer("sqp_iterations", self.sqp_iterations, 1)
        _integer("fallback_hold", self.fallback_hold, 0)
        _integer("qp_iterations", self.qp_iterations, 1)
        for name in ("tol", "sqp_trust", "sqp_tolerance", "sqp_step_tol"):
            positive(name, getattr(self, name))
        if not isinstance(self.qp_warm_start, bool):
            raise ValueError(f"qp_warm_start: must be true or false, got {self.qp_warm_start!r}")
        if self.deadline is not None:
            positive("deadline", self.deadline)
            finite("deadline", self.deadline)
        for name, high in (
            ("max_iter", 10_000),  # IPOPT takes an int32; past this a solve never ends
            ("sqp_iterations", 1000),
            ("qp_iterations", 1_000_000),
            ("fallback_hold", MAX_STEPS),
            ("tol", 1.0),
            ("sqp_trust", 100.0),
            ("sqp_tolerance", 10.0),
            ("sqp_step_tol", 10.0),
            ("deadline", 3600.0),
        ):
            at_most(name, getattr(self, name), high)


def _integer(name: str, value: object, least: int) -> None:
    """Raise ``ValueError`` naming ``name`` unless ``value`` is an integer ``>= least``."""
    if isinstance(value, bool) or not isinstance(value, int) or value < least:
        raise ValueError(f"{name}: must be an integer >= {least}, got {short_repr(value)}")


@dataclass(frozen=True)
class FormationSettings:
    """The formation manager (:mod:`muacp.planning.formation`) and what a formation is.

    Slots are spaced CACC-style: bumper gap ``standstill_gap + time_gap * v`` at the
    formation speed ``v``; an FV crosses into a lane only when every vehicle there leaves it
    ``margin + standstill_gap + accept_time * v``; the MPC keeps ``headway * v`` more than
    the margin to the vehicle ahead in its lane; at the end of a successful run every bumper
    gap is at least ``standstill_gap`` and every follower's time headway at least
    ``min_headway``. Keep ``headway <= accept_time <= min_headway <= time_gap``: a merge the
    acceptance allows must not violate the headway rows, and slots must make a success.

    :param standstill_gap: bumper gap ``s_0`` at rest [m]
    :param time_gap: time gap ``T_g`` of the slot spacing [s]
    :param accept_time: time gap ``T_a`` of the gap acceptance [s]
    :param headway: time headway ``h`` the MPC keeps to the vehicle ahead in its lane, on top
        of the margin; 0 turns it off [s]
    :param min_headway: least final time headway of a successful run [s]
    :param closing: add to the headway the distance the ego needs to brake down to the speed
        of the vehicle ahead, ``max(v^2 - v_ahead^2, 0) / (2 b)`` with ``b = -a_min``
        (the RSS rule with both braking alike), so that a follower closing fast on a
        braking vehicle brakes early; false keeps the pure time headway
    :param deadlock_time: a formation that makes no progress for this long (no FV gains a
        lane towards its target lane and no waiting FV's gap opens by more than
        ``deadlock_gap``) while an FV still waits is a deadlock
        (:func:`muacp.experiments.formation_check.find_deadlock`) [s]
    :param deadlock_gap: how far a waiting FV's gap must open to count as progress [m]
    :param stretch: FVs ahead of their slots fall back on one schedule, each in proportion
        to its slot error, so every gap of the formation opens at once
        (:func:`muacp.planning.stretch.stretch_schedule`); false: each closes its own
        error at the largest speed offset
    :param stretch_speed: the stretch's largest speed relative to the LV, as a fraction of
        the LV's speed (at least 2 m/s): the FV farthest from its place falls back at it
        [-]
    """

    standstill_gap: float = 2.0
    time_gap: float = 0.6
    accept_time: float = 0.4
    headway: float = 0.3
    min_headway: float = 0.5
    closing: bool = True
    deadlock_time: float = 5.0
    deadlock_gap: float = 1.0
    stretch: bool = True
    stretch_speed: float = 0.6

    def __post_init__(self) -> None:
        positive("standstill_gap", self.standstill_gap)
        in_range("stretch_speed", self.stretch_speed, 0.05, 1.0, "[-]")
        positive("deadlock_time", self.deadlock_time)
        at_most("deadlock_time", self.deadlock_time, 1.0e4, "[s]")
        positive("deadlock_gap", self.deadlock_gap)
        at_most("deadlock_gap", self.deadlock_gap, 1.0e3, "[m]")
        finite("standstill_gap", self.standstill_gap)
        at_most("standstill_gap", self.standstill_gap, 100.0, "[m]")
        for name in ("time_gap", "accept_time", "headway", "min_headway"):
            finite(name, getattr(self, name))
            if getattr(self, name) < 0:
                raise ValueError(f"{name}: must be >= 0 [s], got {getattr(self, name)!r}")
            at_most(name, getattr(self, name), 10.0, "[s]")
        for name in ("closing", "stretch"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"{name}: must be true or false, got {getattr(self, name)!r}")
        if self.time_gap < self.min_headway:
            raise ValueError(
                f"time_gap: {self.time_gap} s is below min_headway ({self.min_headway} s): "
                "the slots could never make a successful formation"
            )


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

    def _check_vehicles(self) -> None:
        fleet_ids = {v.id for v in self.vehicles}
        humans: set[str] = set()
        for k, spec in enumerate(self.humans):
            if spec.id in humans or spec.id in fleet_ids:
                raise ValueError(f"humans[{k}].id: duplicate id {spec.id!r}")
            humans.add(spec.id)
            self.road.check_lane(spec.lane, f"humans[{k}].lane")
            end = self.road.end_of(spec.lane)
            if end is not None and self.road.direction(spec.lane) * (spec.x - end) >= 0:
                raise ValueError(
                    f"humans[{k}].x: {spec.x:g} m is past the end of lane {spec.lane} ({end:g} m)"
                )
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
            end = self.road.end_of(spec.lane)
            if end is not None and self.road.direction(spec.lane) * (spec.x - end) >= 0:
                raise ValueError(
                    f"vehicles[{i}].x: {spec.x:g} m is past the end of lane {spec.lane} ({end:g} m)"
                )
            self.road.check_lane(spec.lane, f"vehicles[{i}].lane")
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
            if self.road.end_of(goal) is not None:
                field_name = "target_lane" if spec.target_lane is not None else "lane"
                raise ValueError(
                    f"vehicles[{i}].{field_name}: the vehicle's target lane {goal} ends "
                    f"(road.lane_ends); a formation forms in a lane that goes on"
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
