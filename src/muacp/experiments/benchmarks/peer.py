"""``muacp peer``: muacp and CommonRoad's reactive planner side by side on the same benchmarks.

For each CommonRoad file both plan its planning problem's ego and are judged by the same
CommonRoad checks (:mod:`muacp.adapters.commonroad_solution`: goal reached, collision-free
against the file's recorded obstacles, KS-feasible, SM1 cost):

* **muacp**, a fleet of 1 (:func:`muacp.adapters.commonroad_import.scenario_from_commonroad`),
  the other recorded vehicles replayed along their records, through :func:`run_episode`'s
  steps (planners built, the 2D simulator, the episode's metrics) with each planner on a
  :class:`~muacp.experiments.benchmarks.bench.CpuClock`; the run is written as ``muacp run``
  writes it and its solution checked there;
* the **reactive planner** (:mod:`muacp.adapters.reactive_peer`), which knows the recorded
  obstacles' futures.

Planning time is CPU time (``time.process_time``) per planning call: muacp calls its planner
every planner step (``dt``, 0.05 s where the file's step allows), the reactive planner every
recorded step. ``failures``: muacp's steps with no usable solver plan, the reactive planner's
cycles that found no trajectory.
"""

from __future__ import annotations

import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from muacp.adapters.reactive_peer import PeerSettings

MUACP, PEER = "muacp", "reactive planner"
"""The two planners' names in the table."""


@dataclass(frozen=True)
class PeerRow:
    """One planner on one benchmark.

    :param file: the file's name
    :param planner: :data:`MUACP` or :data:`PEER`
    :param dt: the planner's step [s]
    :param calls: planning calls
    :param goal_reached: CommonRoad's goal check (None: the check raised)
    :param collision_free: CommonRoad's collision check against the recorded obstacles
    :param feasible: CommonRoad's KS feasibility check
    :param cost: SM1, summed over the file's planning problems
    :param plan_ms_median: planning CPU time per call, median [ms]
    :param plan_ms_p99: its 99th percentile [ms]
    :param setup_s: CPU time of the set-up before the first call [s]
    :param failures: failed planning calls (module docstring)
    :param errors: what a check raised, by check
    """

    file: str
    planner: str
    dt: float
    calls: int
    goal_reached: bool | None
    collision_free: bool | None
    feasible: bool | None
    cost: float | None
    plan_ms_median: float
    plan_ms_p99: float
    setup_s: float
    failures: int
    errors: dict[str, str] | None = None


def _row(
    xml: Path,
    planner: str,
    dt: float,
    cpu_s: list[float],
    setup: float,
    failures: int,
    checks: dict[str, Any],
) -> PeerRow:
    ms = np.asarray(cpu_s, float) * 1e3
    costs = checks.get("cost")
    errors = checks.get("error")
    return PeerRow(
        file=Path(xml).name,
        planner=planner,
        dt=dt,
        calls=len(ms),
        goal_reached=checks.get("goal_reached"),
        collision_free=checks.get("collision_free"),
        feasible=checks.get("feasible"),
        cost=None if not costs else float(sum(costs.values())),
        plan_ms_median=float(np.median(ms)) if len(ms) else float("nan"),
        plan_ms_p99=float(np.percentile(ms, 99)) if len(ms) else float("nan"),
        setup_s=setup,
        failures=failures,
        errors=errors if isinstance(errors, dict) else None,
    )


def run_muacp(xml: Path, folder: Path) -> PeerRow:
    """muacp alone (a fleet of 1) on benchmark ``xml``, its run written into ``folder``."""
    from muacp.adapters.commonroad_import import scenario_from_commonroad
    from muacp.adapters.commonroad_solution import solution_writer
    from muacp.experiments.benchmarks.bench import CpuClock
    from muacp.experiments.measures.metrics import episode_metrics
    from muacp.experiments.running.outputs import write_run
    from muacp.experiments.running.run import make_plant
    from muacp.planning.factory import make_planners
    from muacp.records import RunFolder
    from muacp.simulation.simulator import Simulator

    scenario = scenario_from_commonroad(xml, fleet=1)
    start = time.process_time()
    planners = {vid: CpuClock(p) for vid, p in make_planners(scenario, MUACP).items()}
    setup = time.process_time() - start
    plant = make_plant(scenario)
    try:
        episode = Simulator(scenario, plant=plant).run(planners, MUACP)
    finally:
        plant.close()
    metrics = episode_metrics(episode)
    write_run(episode, metrics, folder, figures=False, extra=[solution_writer(xml)])
    checks = RunFolder(folder).result().get("commonroad") or {}
    cpu = [t for p in planners.values() for t in p.plan_cpu_s]
    failures = metrics.solver_failures
    return _row(xml, MUACP, scenario.dt, cpu, setup, failures, checks)


def run_reactive(xml: Path, folder: Path, settings: PeerSettings | None = None) -> PeerRow:
    """The reactive planner on benchmark ``xml``, its solution written into ``folder``."""
    from muacp.adapters.reactive_peer import PeerSettings, run_peer

    run = run_peer(xml, folder, settings or PeerSettings())
    cpu = [t for p in run.problems for t in p.plan_cpu_s]
    failures = sum(p.failures for p in run.problems)
    return _row(xml, PEER, run.dt, cpu, run.setup_cpu_s, failures, run.checks)


def compare(
    files: list[Path], out: Path | None = None, settings: PeerSettings | None = None
) -> list[PeerRow]:
    """Both planners on every file (module docstring); their runs go under ``out`` (one
    folder per file: ``muacp/``, ``reactive/``), else into a temporary folder, removed.

    :param settings: how the reactive planner runs (default: :class:`PeerSettings`'s)

    :raises ValueError: the reactive planner missing, or a file muacp cannot import
    """
    from muacp.adapters.reactive_peer import require_peer

    require_peer()  # refused before the first run
    with tempfile.TemporaryDirectory(prefix="muacp-peer-") as tmp:
        root = Path(out) if out is not None else Path(tmp)
        rows = []
        for xml in files:
            folder = root / Path(xml).stem
            rows.append(run_muacp(Path(xml), folder / "muacp"))
            rows.append(run_reactive(Path(xml), folder / "reactive", settings))
        return rows


def _yes(value: bool | None) -> str:
    return "error" if value is None else ("yes" if value else "no")


def table(rows: list[PeerRow]) -> str:
    """The rows as a Markdown table."""
    head = (
        "| file | planner | dt [s] | calls | goal reached | collision-free | feasible | "
        "SM1 cost | plan CPU median [ms] | plan CPU p99 [ms] | set-up CPU [s] | failures |"
    )
    lines = [head, "|" + "---|" * 12]
    for r in rows:
        cost = "n/a" if r.cost is None else f"{r.cost:.1f}"
        lines.append(
            f"| {r.file} | {r.planner} | {r.dt:g} | {r.calls} | {_yes(r.goal_reached)} | "
            f"{_yes(r.collision_free)} | {_yes(r.feasible)} | {cost} | "
            f"{r.plan_ms_median:.1f} | {r.plan_ms_p99:.1f} | {r.setup_s:.2f} | {r.failures} |"
        )
    return "\n".join(lines)


def rows_json(rows: list[PeerRow]) -> list[dict[str, Any]]:
    """The rows as JSON-ready dicts."""
    return [asdict(r) for r in rows]
