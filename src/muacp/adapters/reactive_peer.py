"""CommonRoad's reactive planner as a peer on a benchmark's planning problems (extra
``muacp[peer]``: commonroad-reactive-planner).

The reactive planner (Werling et al., ICRA 2010: quintic / quartic polynomials in a Frenet
frame, sampled and ranked by cost, the best one that passes its kinematic and collision checks
driven) plans one ego per planning problem, closed loop, in its usual setting:

* the reference path is the CommonRoad route planner's shortest route through the goal,
  extended straight by :data:`EXTEND_BACK` / :data:`EXTEND_AHEAD` (a route ends where its last
  lanelet ends and the planner cannot sample beyond its reference), in the reactive planner's
  curvilinear frame (commonroad-clcs, spline-smoothed);
* its collision checker holds the file's recorded obstacles with their whole recorded futures
  (it knows where they will be) and the road boundary;
* it replans every recorded step (``dt`` is the file's) with a :attr:`PeerSettings.horizon`
  horizon, the package's own sampling and cost defaults, the BMW 320i, one process;
* it drives from the planning problem's initial time step to its latest goal time step (the
  span muacp's episode covers), not stopping at the goal; a step where it finds no trajectory
  (or raises) is a *failure*: the ego goes on along its last plan, and stops where that ends.

Planning time per step is the CPU time (``time.process_time`` unless a clock is injected) of
one cycle: desired speed, ``plan()``, the state taken, the planner's reset to it.

The trajectory (the planner's rear-axle states shifted to the vehicle centre, as CommonRoad
solutions take them) is written as a KS / BMW 320i / SM1 solution and checked as
:func:`muacp.adapters.commonroad_solution.check_solution` checks muacp's: ``feasible``,
``collision_free`` (against the file's recorded obstacles), ``goal_reached``, ``cost``.
"""

from __future__ import annotations

import copy
import logging
import tempfile
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

log = logging.getLogger(__name__)

EXTEND_BACK = 50.0
"""Straight extension of the reference path behind its start [m]."""
EXTEND_AHEAD = 300.0
"""Straight extension of the reference path beyond its end [m] (a 6 s horizon at 40 m/s
looks 240 m ahead of the ego, which may be past the route's end)."""
INSTALL = "install it with: pip install 'muacp[peer]'"


@dataclass(frozen=True)
class PeerSettings:
    """How the reactive planner is run.

    :param horizon: planning horizon [s] (the package's default: 60 steps of its default 0.1 s)
    :param low_speed: below this speed the planner samples lateral motion over arc length
        instead of time [m/s] (the package's ``low_vel_mode_threshold``)
    """

    horizon: float = 6.0
    low_speed: float = 4.0

    def __post_init__(self) -> None:
        if not self.horizon > 0:
            raise ValueError(f"horizon: must be positive [s], got {self.horizon}")
        if not self.low_speed >= 0:
            raise ValueError(f"low_speed: must be >= 0 [m/s], got {self.low_speed}")


@dataclass(frozen=True)
class PeerProblem:
    """The reactive planner's drive of one planning problem.

    :param problem_id: the planning problem's id
    :param first: its initial time step
    :param track: ``(K+1, 5)`` KS rows ``[x, y, phi, v, delta]`` from ``first`` (vehicle centre
        [m], orientation [rad], rear-axle speed [m/s], steering angle [rad])
    :param plan_cpu_s: CPU time of each planning cycle [s]
    :param failures: cycles that found no trajectory
    :param error: the first exception a cycle raised, if any
    """

    problem_id: int
    first: int
    track: np.ndarray
    plan_cpu_s: tuple[float, ...]
    failures: int
    error: str | None = None


@dataclass(frozen=True)
class PeerRun:
    """The reactive planner on one CommonRoad file.

    :param benchmark: the file's scenario id
    :param dt: its time step, the planner's [s]
    :param problems: one drive per planning problem
    :param setup_cpu_s: CPU time of the set-up (route, frame, collision checker) [s]
    :param checks: the solution checks (module docstring), as ``check_solution`` gives them
    """

    benchmark: str
    dt: float
    problems: tuple[PeerProblem, ...]
    setup_cpu_s: float
    checks: dict[str, Any] = field(default_factory=dict)


def require_peer() -> None:
    """:raises ValueError: the reactive planner (or its CommonRoad dependencies) is missing"""
    try:
        import commonroad_dc  # noqa: F401
        import commonroad_route_planner  # noqa: F401
        import commonroad_rp  # noqa: F401
    except ImportError as exc:
        raise ValueError(
            f"peer: needs commonroad-reactive-planner ({exc.name} is missing); {INSTALL}"
        ) from None


def extend_path(path: np.ndarray, back: float, ahead: float, step: float = 1.0) -> np.ndarray:
    """``path`` ``(n, 2)`` [m] with straight pieces of ``back`` and ``ahead`` metres added
    along its first and last segments, points ``step`` apart."""
    p = np.asarray(path, float)
    head = (p[1] - p[0]) / np.linalg.norm(p[1] - p[0])
    tail = (p[-1] - p[-2]) / np.linalg.norm(p[-1] - p[-2])
    before = np.arange(np.ceil(back / step), 0, -1)[:, None] * step
    after = np.arange(1, np.ceil(ahead / step) + 1)[:, None] * step
    return np.vstack([p[0] - before * head, p, p[-1] + after * tail])


def _config(cr: Any, problem: Any, problems: Any, settings: PeerSettings) -> Any:
    """The reactive planner's configuration for ``problem`` (module docstring)."""
    from commonroad_rp.utility.config import (
        DebugConfiguration,
        PlanningConfiguration,
        ReactivePlannerConfiguration,
    )
    from omegaconf import OmegaConf

    dt = float(cr.dt)
    config = ReactivePlannerConfiguration(
        planning=PlanningConfiguration(
            dt=dt,
            time_steps_computation=max(1, round(settings.horizon / dt)),
            replanning_frequency=1,
            low_vel_mode_threshold=settings.low_speed,
        ),
        debug=DebugConfiguration(multiproc=False, logging_level="ERROR"),
    )
    config.vehicle.update_vehicle_config(OmegaConf.create({}))  # BMW 320i (vehicle type 2)
    config.update(scenario=cr, planning_problem=copy.deepcopy(problem))  # the planner edits it
    config.planning_problem_set = problems
    return config


def closed_loop(
    planner: Any, steps: int, clock: Callable[[], float] = time.process_time
) -> tuple[list[float], int, str | None]:
    """Drive ``planner`` (a set-up ``ReactivePlanner``) ``steps`` steps, replanning every step
    (module docstring); its ``record_state_list`` holds the drive.

    :return: each cycle's time on ``clock`` [s], the failed cycles, the first exception a
        cycle raised
    """
    planner.record_state_and_input(planner.x_0)
    times: list[float] = []
    failures, error, plan, k = 0, None, None, 0
    for _ in range(steps):
        start = clock()
        planner.set_desired_velocity(current_speed=planner.x_0.velocity)
        try:
            found = planner.plan()
        except Exception as exc:  # the planner raises bare Exceptions (e.g. off its frame)
            found, error = None, error or f"{type(exc).__name__}: {exc}"[:300]
        if found:
            plan, k = found, 1
        else:
            failures, k = failures + 1, k + 1
        if plan is None or k >= len(plan[0].state_list):
            times.append(clock() - start)
            break
        state = plan[0].state_list[k]
        planner.record_state_and_input(state)
        planner.reset(
            initial_state_cart=state,
            initial_state_curv=(plan[1][k], plan[2][k]),  # as the package's own loop does
            collision_checker=planner.collision_checker,
            coordinate_system=planner.coordinate_system,
        )
        times.append(clock() - start)
    return times, failures, error


def drive(
    cr: Any,
    problem: Any,
    problems: Any,
    settings: PeerSettings = PeerSettings(),
    clock: Callable[[], float] = time.process_time,
) -> tuple[PeerProblem, float]:
    """The reactive planner's closed-loop drive of ``problem`` (module docstring) and the CPU
    time of its set-up [s]."""
    from commonroad_rp.reactive_planner import ReactivePlanner
    from commonroad_rp.state import ReactivePlannerState
    from commonroad_rp.utility.utils_coordinate_system import (
        create_coordinate_system,
        create_initial_ref_path,
    )

    start = clock()
    config = _config(cr, problem, problems, settings)
    path = create_initial_ref_path(cr.lanelet_network, problem)
    with warnings.catch_warnings():  # scipy's quad on the spline's arc length: accuracy notes
        warnings.simplefilter("ignore")
        frame = create_coordinate_system(extend_path(path, EXTEND_BACK, EXTEND_AHEAD))
    planner = ReactivePlanner(config)
    planner.set_reference_path(coordinate_system=frame)
    setup = clock() - start

    first = int(problem.initial_state.time_step)
    last = max(int(s.time_step.end) for s in problem.goal.state_list)
    times, failures, error = closed_loop(planner, last - first, clock)
    rear = config.vehicle.wb_rear_axle
    centre = [
        ReactivePlannerState.shift_state_to_center(s, rear) for s in planner.record_state_list
    ]
    track = np.array(
        [[*s.position, s.orientation, s.velocity, s.steering_angle] for s in centre], float
    )
    if failures:
        log.info(
            "reactive planner: %d failed cycles on problem %s",
            failures,
            problem.planning_problem_id,
        )
    done = PeerProblem(
        int(problem.planning_problem_id), first, track, tuple(times), failures, error
    )
    return done, setup


def run_peer(
    xml: Path,
    out_dir: Path | None = None,
    settings: PeerSettings = PeerSettings(),
    clock: Callable[[], float] = time.process_time,
) -> PeerRun:
    """Drive every planning problem of CommonRoad file ``xml`` with the reactive planner and
    check the solution (module docstring).

    :param out_dir: where the solution XML goes (default: a temporary folder, removed)
    :raises ValueError: the package is missing, or the file cannot be read
    """
    require_peer()
    from commonroad.common.file_reader import CommonRoadFileReader

    from muacp.adapters.commonroad_solution import check_ks_tracks

    try:
        cr, problems = CommonRoadFileReader(str(xml)).open()
    except (OSError, ValueError) as exc:
        raise ValueError(f"{xml}: cannot read a CommonRoad scenario ({exc})") from None
    setup, drives = 0.0, []
    for problem in problems.planning_problem_dict.values():
        done, cost = drive(cr, problem, problems, settings, clock)
        drives.append(done)
        setup += cost
    tracks = {d.problem_id: (d.first, d.track) for d in drives}
    if out_dir is not None:
        checks = check_ks_tracks(cr, problems, tracks, Path(out_dir))
    else:
        with tempfile.TemporaryDirectory(prefix="muacp-peer-") as tmp:
            checks = check_ks_tracks(cr, problems, tracks, Path(tmp))
    return PeerRun(str(cr.scenario_id), float(cr.dt), tuple(drives), setup, checks)
