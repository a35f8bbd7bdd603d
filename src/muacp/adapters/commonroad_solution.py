"""The solution of a CommonRoad benchmark that muacp drove, written and checked by CommonRoad's
own tools (extra ``muacp[commonroad]``).

After ``muacp run FILE.xml`` the run folder gets ``commonroad/solution_<benchmark>.xml``: one
planning-problem solution per ego (ids ``ego<planning problem id>``), its trajectory in the
world frame (a curved road's curvilinear states mapped back,
:meth:`muacp.models.road.Road.to_world`), sampled at the file's own time step, as KS states
of the BMW 320i (:func:`muacp.adapters.commonroad.ks_track`) with cost function SM1. It is
checked against the original file with commonroad-drivability-checker's
``solution_checker``:

* ``feasible``: every trajectory is feasible for KS (``solution_feasible``);
* ``collision_free``: no ego touches a recorded obstacle of the file (``obstacle_collision``;
  the file's recorded trajectories, not the replay muacp ran against);
* ``goal_reached``: every ego reaches its goal region in its goal time (``goal_reached``);
* ``cost``: SM1 per planning problem (``CostFunctionEvaluator``).

Each check that raises says so as ``error`` instead of a value; the whole block goes into
``result.json`` as ``commonroad``.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from muacp.records import RunFolder

log = logging.getLogger(__name__)


def _update_result(run_dir: Path, values: dict[str, Any]) -> None:
    from muacp.adapters.criticality import _update_result as update

    update(run_dir, values)


def ego_tracks(run_dir: Path, recorded_dt: float) -> dict[int, np.ndarray]:
    """World-frame states ``(K, 4)`` of every ego of a run, at the recorded step, keyed by
    planning problem id."""
    sc, frames = RunFolder(run_dir).episode()  # frames in their own vehicle order
    ratio = max(1, round(recorded_dt / sc.dt))
    states = sc.road.to_world(np.asarray(frames.states, float))
    out = {}
    for k, vid in enumerate(str(i) for i in frames.ids):
        if vid.startswith("ego") and vid[3:].isdigit():
            out[int(vid[3:])] = states[::ratio, k]
    return out


def check_solution(xml: Path, run_dir: Path) -> dict[str, Any]:
    """Write the run's solution of benchmark ``xml`` into ``run_dir/commonroad/`` and check it
    (module docstring)."""
    from commonroad.common.file_reader import CommonRoadFileReader

    from muacp.adapters.commonroad import ks_track

    cr, problems = CommonRoadFileReader(str(xml)).open()
    tracks = ego_tracks(run_dir, float(cr.dt))
    known = problems.planning_problem_dict
    rows = {
        pid: (
            int(known[pid].initial_state.time_step),
            ks_track(track, float(cr.dt), float(known[pid].initial_state.orientation)),
        )
        for pid, track in sorted(tracks.items())
        if pid in known
    }
    if not rows:
        return {
            "benchmark": str(cr.scenario_id),
            "problems": sorted(tracks),
            "error": "no ego of the file was planned",
        }
    return check_ks_tracks(cr, problems, rows, run_dir / "commonroad")


def check_ks_tracks(
    cr: Any, problems: Any, tracks: dict[int, tuple[int, np.ndarray]], folder: Path
) -> dict[str, Any]:
    """Write KS rows ``tracks`` (planning problem id: first time step, rows) as a KS / BMW 320i
    / SM1 solution into ``folder`` and check it (module docstring); :func:`check_solution`
    for muacp's runs, :mod:`muacp.adapters.reactive_peer` for the peer's."""
    from commonroad.common.solution import (
        CommonRoadSolutionWriter,
        CostFunction,
        PlanningProblemSolution,
        Solution,
        VehicleModel,
        VehicleType,
    )
    from commonroad_dc.feasibility import solution_checker as check

    from muacp.adapters.commonroad import _trajectory

    pps = [
        PlanningProblemSolution(
            planning_problem_id=pid,
            vehicle_model=VehicleModel.KS,
            vehicle_type=VehicleType.BMW_320i,
            cost_function=CostFunction.SM1,
            trajectory=_trajectory(rows, first),
        )
        for pid, (first, rows) in sorted(tracks.items())
    ]
    out: dict[str, Any] = {"benchmark": str(cr.scenario_id), "problems": sorted(tracks)}
    solution = Solution(cr.scenario_id, pps)
    folder.mkdir(parents=True, exist_ok=True)
    CommonRoadSolutionWriter(solution).write_to_file(
        str(folder), f"solution_{cr.scenario_id}.xml", overwrite=True
    )
    checks: dict[str, Callable[[], Any]] = {
        "feasible": lambda: all(
            r[0] for r in check.solution_feasible(solution, cr.dt, problems).values()
        ),
        "collision_free": lambda: not check.obstacle_collision(cr, problems, solution),
        "goal_reached": lambda: bool(check.goal_reached(cr, problems, solution)),
        "cost": lambda: _costs(cr, problems, solution),
    }
    for name, run in checks.items():
        try:
            out[name] = run()
        except Exception as exc:  # the checkers raise their own exceptions for failures
            out[name] = None
            out.setdefault("error", {})[name] = f"{type(exc).__name__}: {exc}"[:300]
    return out


def _costs(cr: Any, problems: Any, solution: Any) -> dict[str, float]:
    """SM1 of every planning problem's solution."""
    from commonroad_dc.costs.evaluation import CostFunctionEvaluator

    evaluator = CostFunctionEvaluator.init_from_solution(solution)
    out = {}
    for pps in solution.planning_problem_solutions:
        problem = problems.planning_problem_dict[pps.planning_problem_id]
        result = evaluator.evaluate_pp_solution(cr, problem, pps.trajectory)
        out[str(pps.planning_problem_id)] = float(result.total_costs)
    return out


def checker_available() -> bool:
    """commonroad-drivability-checker, which checks a solution, is installed."""
    import importlib.util

    return importlib.util.find_spec("commonroad_dc") is not None


def solution_writer(xml: Path) -> Callable[[Path], object]:
    """A writer for :func:`muacp.experiments.running.outputs.write_run`'s ``extra``: the checked
    solution of benchmark ``xml`` into the run folder and ``result.json`` (``commonroad``);
    without the checker, ``commonroad`` says so and nothing is checked."""
    if not checker_available():
        log.warning("no CommonRoad solution check: commonroad-drivability-checker is missing")
        note = {"error": "commonroad-drivability-checker is not installed: no solution check"}
        return lambda run_dir: _update_result(Path(run_dir), {"commonroad": note})

    def write(run_dir: Path) -> dict[str, Any]:
        values = check_solution(Path(xml), Path(run_dir))
        _update_result(Path(run_dir), {"commonroad": values})
        log.info("CommonRoad solution of %s: %s", values.get("benchmark"), values)
        return values

    return write
