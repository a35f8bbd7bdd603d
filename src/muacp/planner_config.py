"""Configuration of the planners: the cost weights of eq. (16)-(17), the per-vehicle MPC's
settings, its solvers' settings and the formation manager's (Sec. III), each a frozen
dataclass validated in ``__post_init__`` as :mod:`muacp.config` says; that module
re-exports every name here."""

from __future__ import annotations

from dataclasses import dataclass

from muacp.choices import SOLVERS
from muacp.models.checks import (
    at_most,
    finite,
    in_range,
    nonneg_vector,
    one_of,
    positive,
    short_repr,
)

REGULARIZER_NORMS = ("unweighted", "q_weighted", "lateral")
"""Norms of the motion regularizer of eq. (17)
(:func:`muacp.planning.problem.regularizer_weights`)."""


MARGIN_SOURCES = ("prediction", "confidence")
SLOT_RANKS = ("distance", "approach")
"""How the OBCA slots pick among the neighbours in range
(:class:`muacp.planning.neighbours.SlotAssigner`)."""
"""How an uncertainty-aware method's margin of eq. (21) is fed
(:func:`muacp.planning.neighbours.margin_confidence`)."""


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
    :param slot_rank: which neighbours in range get the ``max_neighbours`` OBCA slots:
        ``distance`` (the default), the nearest now; ``approach``, those the ego's
        reference comes closest to over the horizon, so that a stopped car ahead wins a
        slot before the cars level with the ego in the next lanes
        (:func:`muacp.planning.neighbours.closest_approach`)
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
    slot_rank: str = "distance"

    def __post_init__(self) -> None:
        one_of("slot_rank", self.slot_rank, SLOT_RANKS)
        one_of("margin_source", self.margin_source, MARGIN_SOURCES)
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
        one_of("regularizer_norm", self.regularizer_norm, REGULARIZER_NORMS)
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
        (:func:`muacp.experiments.measures.formation_check.find_deadlock`) [s]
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
