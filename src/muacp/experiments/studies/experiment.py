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

Outputs: ``runs.csv`` (one row per episode; an episode that raised has its message in
``error``) and ``summary.csv`` / ``summary.md`` (one row per scenario, method and grid point);
``table1`` writes ``table1.csv`` / ``table1.md`` in the paper's layout instead of the summary.
Everything is validated before the first episode runs: every scenario at every grid point
(loaded, and checked against the simulator), no scenario, method or grid value listed twice,
no two scenarios sharing a name, at most :data:`MAX_RUNS` runs, :data:`MAX_POINTS` grid
points and :data:`MAX_EPISODES` episodes. While it runs, the folder holds the manifest and
the journal of :mod:`muacp.experiments.running.journal`; a stopped experiment keeps every finished
episode and :func:`resume_experiment` runs the rest.
"""

from __future__ import annotations

import itertools
import json
import math
from collections.abc import Iterable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from muacp.experiments.running.jobs import Execution, Job, Row, run_seed
from muacp.experiments.running.journal import MANIFEST, read_manifest
from muacp.experiments.running.runner import ExperimentPlan, plain, run_plan, scenario_digests
from muacp.experiments.studies.defaults import MAX_EPISODES as MAX_EPISODES  # re-exported
from muacp.experiments.studies.defaults import MAX_POINTS as MAX_POINTS
from muacp.experiments.studies.defaults import MAX_RUNS as MAX_RUNS
from muacp.experiments.studies.defaults import check_size
from muacp.models.checks import identifier
from muacp.planning.factory import METHODS
from muacp.scenario import ScenarioError, bundled_names, load_scenario, read_yaml

TABLE1_SCENARIOS = ("table1_3", "table1_6")


@dataclass(frozen=True)
class SweepConfig:
    """A sweep: scenarios x methods x grid points x runs.

    :param name: name of the sweep
    :param scenarios: bundled names or YAML paths (a bundled name always means the bundled
        scenario; another name is a file beside the sweep file, if there is one)
    :param methods: planning methods
    :param runs: runs per scenario, method and grid point
    :param seed: experiment seed
    :param grid: dotted scenario field -> list of values
    :param steps: episode length override (None: each scenario's own)
    :param sim: the simulator every episode runs in (``2d``, ``highway`` or ``sumo``)
    """

    name: str
    scenarios: tuple[str, ...]
    methods: tuple[str, ...] = ("muacp", "tcm", "sem")
    runs: int = 10
    seed: int = 0
    grid: dict[str, tuple[Any, ...]] = field(default_factory=dict)
    steps: int | None = None
    sim: str = "2d"

    @property
    def point_count(self) -> int:
        """How many grid points there are (without listing them)."""
        return math.prod(len(values) for values in self.grid.values())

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
    try:  # it names the output folder, runs/<name>-<timestamp>/
        identifier("name", data["name"])
    except ValueError as exc:
        raise ScenarioError(str(exc)) from None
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
    if sim not in ("2d", "highway", "sumo"):
        raise ScenarioError(f"sim: must be '2d', 'highway' or 'sumo', got {sim!r}")
    base, bundled = Path(path).parent, set(bundled_names())
    resolved = tuple(  # a bundled name is the bundled scenario, as in muacp run
        s if s in bundled or not (base / s).is_file() else str((base / s).resolve())
        for s in scenarios
    )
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
    check_sweep(config)
    scenario_digests(
        (s, _overrides(point, config.steps), sim)
        for s in config.scenarios
        for point in config.points()
    )
    return config


def _twice(values: Iterable[Any]) -> Any | None:
    """The first value listed twice (compared as JSON), or None."""
    seen: set[str] = set()
    for value in values:
        text = json.dumps(value, sort_keys=True, default=str)
        if text in seen:
            return value
        seen.add(text)
    return None


def check_sweep(config: SweepConfig) -> None:
    """Refuse a sweep that lists a scenario, method or grid value twice (its summary would
    count those runs twice, or merge them), or one too large (:func:`check_size`).

    :raises ScenarioError: naming the field
    """
    for key, values in (("scenarios", config.scenarios), ("methods", config.methods)):
        again = _twice(values)
        if again is not None:
            raise ScenarioError(f"{key}: {again} is listed twice")
    for key, values in config.grid.items():
        again = _twice(values)
        if again is not None:
            raise ScenarioError(f"grid: {key} lists {json.dumps(again, default=str)} twice")
    points = config.point_count
    episodes = points * config.runs * len(config.scenarios) * len(config.methods)
    check_size(config.runs, points, episodes)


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
    check_sweep(config)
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


def table1_plan(
    runs: int,
    seed: int,
    steps: int | None = None,
    solver: str | None = None,
    overrides: dict[str, Any] | None = None,
) -> ExperimentPlan:
    """The plan of Table I (arguments as :func:`table1_jobs`)."""
    jobs = table1_jobs(runs, seed, steps, solver, overrides)
    title = f"Table I: {runs} runs per method and platoon size, seed {seed}"
    if overrides:
        title += ", " + ", ".join(f"{k} = {v}" for k, v in overrides.items())
    definition = {
        "kind": "table1",
        "runs": runs,
        "seed": seed,
        "steps": steps,
        "solver": solver,
        "overrides": dict(overrides or {}),
    }
    return ExperimentPlan(definition, tuple(jobs), ("platoon_size", "method"), "table1", title)


def sweep_plan(config: SweepConfig) -> ExperimentPlan:
    """The plan of a sweep (checked by :func:`check_sweep`)."""
    check_sweep(config)
    definition = {
        "kind": "sweep",
        "name": config.name,
        "scenarios": list(config.scenarios),
        "methods": list(config.methods),
        "runs": config.runs,
        "seed": config.seed,
        "grid": {k: list(v) for k, v in config.grid.items()},
        "steps": config.steps,
        "sim": config.sim,
    }
    keys = ("scenario", "method") + (("point",) if config.grid else ())
    return ExperimentPlan(definition, tuple(sweep_jobs(config)), keys, "summary", config.name)


def plan_from_definition(definition: dict[str, Any]) -> ExperimentPlan:
    """The plan a manifest's ``definition`` describes.

    :raises ValueError: not a definition muacp wrote
    """
    fields = dict(definition)
    kind = fields.pop("kind", None)
    try:
        if kind == "table1":
            return table1_plan(**fields)
        if kind == "margins":
            from muacp.experiments.studies.margins import margins_plan  # it imports this module

            return margins_plan(**fields)
        if kind == "mixed":
            from muacp.experiments.studies.mixed import mixed_plan  # it imports this module

            return mixed_plan(**fields)
        if kind == "sweep":
            grid = {k: tuple(v) for k, v in fields.pop("grid").items()}
            scenarios, methods = tuple(fields.pop("scenarios")), tuple(fields.pop("methods"))
            config = SweepConfig(scenarios=scenarios, methods=methods, grid=grid, **fields)
            return sweep_plan(config)
    except (TypeError, KeyError, AttributeError) as exc:
        raise ValueError(f"{MANIFEST}: not a muacp experiment definition ({exc})") from None
    raise ValueError(f"{MANIFEST}: unknown experiment kind {kind!r}")


def resume_experiment(
    folder: Path, execution: Execution | None = None, expect: dict[str, Any] | None = None
) -> tuple[ExperimentPlan, list[Row]]:
    """Continue the experiment of ``folder`` (see :func:`run_plan`).

    :param expect: definition fields the caller asked for (e.g. ``{"runs": 50}``): each
        must be the folder's
    :returns: the plan and its summary rows
    :raises ValueError: not an experiment folder, one that is complete, or ``expect``
        differs, naming the field
    """
    folder = Path(folder)
    definition = read_manifest(folder)["definition"]
    for key, value in (expect or {}).items():
        if plain(value) != definition.get(key):
            raise ValueError(
                f"--resume: {key} is {plain(value)!r} here but {definition.get(key)!r} in "
                f"{folder / MANIFEST}"
            )
    plan = plan_from_definition(definition)
    return plan, run_plan(plan, folder, execution, resume=True)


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
    (``steps``, ``solver``, ``overrides``: see :func:`table1_jobs`; the rest: see
    :func:`run_plan`).

    :param execution: workers, backend and progress bar (default: one local process, quiet)
    """
    return run_plan(table1_plan(runs, seed, steps, solver, overrides), out, execution)


def run_sweep(
    config: SweepConfig, out: Path, execution: Execution | None = None
) -> list[dict[str, Any]]:
    """Run a sweep and write ``runs.csv``, ``summary.csv`` and ``summary.md`` into ``out``
    (see :func:`run_plan`).

    :param execution: workers, backend and progress bar (default: one local process, quiet)
    """
    return run_plan(sweep_plan(config), out, execution)
