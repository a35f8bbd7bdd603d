"""Experiments: the paper's Table I protocol and general sweeps from a YAML file.

``table1``: the bundled ``table1_3`` and ``table1_6`` scenarios (the Table I protocol on the
3- and 6-AV lane changes: perception deviations ``dx, dy ~ U[-1, 1] m``,
``dphi ~ U[-0.5, 0.5] rad``, ``dv ~ U[-1, 1] m/s``, ``rho = 0.7``, ``d_max = 2 m``,
``sigma = 0.1``, no rain), ``runs`` seeded runs of each with MUACP, TCM and SEM.

A sweep file::

    name: sigma_sweep
    scenarios: [table1_3, my/scenario.yaml]
    methods: [muacp, tcm]
    runs: 20
    seed: 0
    grid:                        # dotted scenario fields, every combination is run
      communication.sigma: [0.1, 0.5, 1.0]
      perception.confidence: [0.5, 0.9]

Outputs: ``runs.csv`` (one row per episode) and ``summary.csv`` / ``summary.md`` (one row per
scenario, method and grid point); ``table1`` writes ``table1.csv`` / ``table1.md`` in the
paper's layout instead of the summary.
"""

from __future__ import annotations

import itertools
import json
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from muacp.experiments.jobs import Execution, Job, run_jobs, run_seed
from muacp.experiments.outputs import staged_dir
from muacp.experiments.tables import (
    TABLE1_COLUMNS,
    summarize,
    table1_markdown,
    write_csv,
)
from muacp.planning.factory import METHODS
from muacp.scenario import ScenarioError, load_scenario, read_yaml

TABLE1_SCENARIOS = ("table1_3", "table1_6")


@dataclass(frozen=True)
class SweepConfig:
    """A sweep: scenarios x methods x grid points x runs.

    :param name: name of the sweep
    :param scenarios: bundled names or YAML paths
    :param methods: planning methods
    :param runs: runs per scenario, method and grid point
    :param seed: experiment seed
    :param grid: dotted scenario field -> list of values
    :param steps: episode length override (None: each scenario's own)
    :param sim: the simulator every episode runs in (``2d`` or ``highway``)
    """

    name: str
    scenarios: tuple[str, ...]
    methods: tuple[str, ...] = ("muacp", "tcm", "sem")
    runs: int = 10
    seed: int = 0
    grid: dict[str, tuple[Any, ...]] = field(default_factory=dict)
    steps: int | None = None
    sim: str = "2d"

    def points(self) -> list[dict[str, Any]]:
        """Every combination of the grid's values."""
        keys = list(self.grid)
        return [
            dict(zip(keys, values, strict=True))
            for values in itertools.product(*(self.grid[k] for k in keys))
        ]


def sweep_from_file(path: str | Path) -> SweepConfig:
    """Load and check a sweep file; every scenario and grid point is validated up front.

    :raises ScenarioError: a bad field, named
    """
    data = read_yaml(path, what="experiment")
    if not isinstance(data, dict):
        raise ScenarioError("experiment: must be a mapping")
    allowed = {"name", "scenarios", "methods", "runs", "seed", "grid", "steps", "sim"}
    for key in data:
        if key not in allowed:
            raise ScenarioError(
                f"{key}: unknown key (expected one of {', '.join(sorted(allowed))})"
            )
    if not isinstance(data.get("name"), str):
        raise ScenarioError("name: missing or not a string")
    scenarios = data.get("scenarios")
    if (
        not isinstance(scenarios, list)
        or not scenarios
        or not all(isinstance(s, str) for s in scenarios)
    ):
        raise ScenarioError("scenarios: must be a non-empty list of names or paths")
    methods = data.get("methods", ["muacp", "tcm", "sem"])
    if not isinstance(methods, list) or not methods or any(m not in METHODS for m in methods):
        raise ScenarioError(f"methods: must be a list of {', '.join(METHODS)}, got {methods!r}")
    for key in ("runs", "seed", "steps"):
        value = data.get(key)
        low = 0 if key == "seed" else 1
        if value is not None and (
            isinstance(value, bool) or not isinstance(value, int) or value < low
        ):
            raise ScenarioError(f"{key}: must be an integer >= {low}, got {value!r}")
    grid = data.get("grid") or {}
    if not isinstance(grid, dict) or any(not isinstance(v, list) or not v for v in grid.values()):
        raise ScenarioError("grid: must map dotted scenario fields to non-empty lists")
    sim = data.get("sim", "2d")
    if sim not in ("2d", "highway"):
        raise ScenarioError(f"sim: must be '2d' or 'highway', got {sim!r}")
    base = Path(path).parent
    resolved = tuple(str(base / s) if (base / s).is_file() else s for s in scenarios)
    config = SweepConfig(
        data["name"],
        resolved,
        tuple(methods),
        data.get("runs", 10),
        data.get("seed", 0),
        {k: tuple(v) for k, v in grid.items()},
        data.get("steps"),
        sim,
    )
    for scenario in config.scenarios:
        for point in config.points():
            try:
                load_scenario(scenario, _overrides(point, config.steps))
            except ScenarioError as exc:
                raise ScenarioError(f"{scenario} {json.dumps(point)}: {exc}") from None
    return config


def _overrides(point: dict[str, Any], steps: int | None) -> dict[str, Any]:
    return {**point, **({"steps": steps} if steps is not None else {})}


def sweep_jobs(config: SweepConfig) -> list[Job]:
    """The jobs of a sweep; all methods of a run share its seed."""
    jobs = []
    group = 0
    for scenario in config.scenarios:
        for point in config.points():
            for run in range(config.runs):
                seed = run_seed(config.seed, group, run)
                for method in config.methods:
                    labels = (("point", json.dumps(point, sort_keys=True)),) if point else ()
                    jobs.append(
                        Job(
                            len(jobs),
                            scenario,
                            method,
                            seed,
                            run,
                            tuple(_overrides(point, config.steps).items()),
                            labels,
                            config.sim,
                        )
                    )
            group += 1
    return jobs


def table1_jobs(
    runs: int,
    seed: int,
    steps: int | None = None,
    solver: str | None = None,
    overrides: dict[str, Any] | None = None,
) -> list[Job]:
    """The Table I protocol: both platoon sizes, three methods, ``runs`` seeded runs.

    :param solver: ``solver.name`` of every episode (default: the scenarios' own)
    :param overrides: dotted scenario fields set in every episode, e.g.
        ``{"planner.horizon": 30}`` (the seeds do not depend on them)
    :raises ScenarioError: an override that makes a Table I scenario invalid
    """
    config = SweepConfig("table1", TABLE1_SCENARIOS, ("muacp", "tcm", "sem"), runs, seed, {}, steps)
    extra = dict(overrides or {})
    if solver is not None:
        extra["solver.name"] = solver
    sizes = {s: len(load_scenario(s, extra or None).vehicles) for s in TABLE1_SCENARIOS}
    jobs = [replace(j, overrides=(*j.overrides, *extra.items())) for j in sweep_jobs(config)]
    return [
        Job(
            j.index,
            j.scenario,
            j.method,
            j.seed,
            j.run,
            j.overrides,
            (("platoon_size", sizes[j.scenario]),),
        )
        for j in jobs
    ]


def write_provenance(folder: Path, jobs: list[Job]) -> None:
    """``versions.json`` and ``scenarios/<name>.yaml``: every distinct scenario the jobs
    ran (overrides applied, every default spelled out)."""
    from muacp.experiments.outputs import versions
    from muacp.records import VERSIONS
    from muacp.scenario import dump_scenario, load_scenario

    (folder / VERSIONS).write_text(json.dumps(versions(), indent=2) + "\n")
    (folder / "scenarios").mkdir()
    files: dict[str, str] = {}  # scenario text -> file name
    # grid values may be YAML mappings (a whole block): keyed by their JSON text
    distinct = {(j.scenario, json.dumps(j.overrides, sort_keys=True)): j for j in jobs}
    for job in distinct.values():
        scenario = load_scenario(job.scenario, dict(job.overrides) or None)
        text = dump_scenario(scenario)
        if text in files:
            continue
        same = sum(f == scenario.name or f.startswith(f"{scenario.name}-") for f in files.values())
        files[text] = scenario.name if same == 0 else f"{scenario.name}-{same}"
        (folder / "scenarios" / f"{files[text]}.yaml").write_text(text)


def run_table1(
    out: Path,
    runs: int,
    seed: int,
    steps: int | None = None,
    solver: str | None = None,
    overrides: dict[str, Any] | None = None,
    execution: Execution | None = None,
) -> list[dict[str, Any]]:
    """Run Table I and write ``runs.csv``, ``table1.csv`` and ``table1.md`` into ``out``
    (``steps``, ``solver``, ``overrides``: see :func:`table1_jobs`).

    :param execution: workers, backend and progress bar (default: one local process, quiet)
    """
    ex = execution or Execution()
    jobs = table1_jobs(runs, seed, steps, solver, overrides)
    with staged_dir(out) as tmp:
        rows = run_jobs(jobs, ex.workers, ex.backend, ex.progress, desc="table1")
        summary = summarize(rows, ("platoon_size", "method"))
        write_csv(tmp / "runs.csv", rows)
        write_csv(tmp / "table1.csv", summary, TABLE1_COLUMNS)
        title = f"Table I: {runs} runs per method and platoon size, seed {seed}"
        if overrides:
            title += ", " + ", ".join(f"{k} = {v}" for k, v in overrides.items())
        (tmp / "table1.md").write_text(table1_markdown(summary, title) + "\n")
        write_provenance(tmp, jobs)
    return summary


def run_sweep(
    config: SweepConfig, out: Path, execution: Execution | None = None
) -> list[dict[str, Any]]:
    """Run a sweep and write ``runs.csv``, ``summary.csv`` and ``summary.md`` into ``out``.

    :param execution: workers, backend and progress bar (default: one local process, quiet)
    """
    ex = execution or Execution()
    jobs = sweep_jobs(config)
    with staged_dir(out) as tmp:
        rows = run_jobs(jobs, ex.workers, ex.backend, ex.progress, desc=config.name)
        keys = ("scenario", "method") + (("point",) if config.grid else ())
        summary = summarize(rows, keys)
        write_csv(tmp / "runs.csv", rows)
        write_csv(tmp / "summary.csv", summary)
        cols = list(summary[0].keys())
        md = [f"# {config.name}", "", "| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
        for r in summary:
            md.append(
                "| "
                + " | ".join(f"{v:.4g}" if isinstance(v, float) else str(v) for v in r.values())
                + " |"
            )
        (tmp / "summary.md").write_text("\n".join(md) + "\n")
        write_provenance(tmp, jobs)
    return summary
