"""Monte Carlo experiments as independent, seeded episode jobs, run in parallel.

A job is a picklable description of one episode (scenario source, field overrides, method,
seed); :func:`run_job` turns it into one flat result row. Seeds come from
``numpy.random.SeedSequence(seed, spawn_key=(group, run))``: every run of a group gets its
own independent stream, and all methods of the same run share it (common random numbers),
so a comparison of methods is paired. Rows come back in job order whatever the backend
(``process``: a local process pool; ``ray``: a Ray cluster, ``RAY_ADDRESS`` or a local one)
and whatever the number of workers, so the same seed gives the same tables.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from tqdm import tqdm

BACKENDS = ("process", "ray")


@dataclass(frozen=True)
class Job:
    """One episode of an experiment.

    :param index: position in the experiment (rows are returned in this order)
    :param scenario: bundled scenario name or YAML path
    :param method: planning method
    :param seed: the episode's seed
    :param run: run number within its group
    :param overrides: dotted-key field overrides of the scenario
    :param labels: extra columns copied into the result row (e.g. the grid point)
    :param sim: the simulator (``2d`` or ``highway``)
    """

    index: int
    scenario: str
    method: str
    seed: int
    run: int
    overrides: tuple[tuple[str, Any], ...] = ()
    labels: tuple[tuple[str, Any], ...] = field(default=())
    sim: str = "2d"


@dataclass(frozen=True)
class Execution:
    """How an experiment's jobs are run (not what they compute: rows do not depend on it).

    :param workers: parallel worker processes (``process`` backend)
    :param backend: ``process`` (a local pool) or ``ray``
    :param progress: show a progress bar on stderr
    """

    workers: int = 1
    backend: str = "process"
    progress: bool = False


def run_seed(seed: int, group: int, run: int) -> int:
    """The seed of run ``run`` of group ``group`` under experiment seed ``seed``."""
    return int(np.random.SeedSequence(seed, spawn_key=(group, run)).generate_state(1)[0])


def run_job(job: Job) -> dict[str, Any]:
    """Run one episode and flatten its metrics into a row."""
    from muacp.experiments.run import make_plant, run_episode
    from muacp.scenario import load_scenario

    scenario = load_scenario(job.scenario, dict(job.overrides))
    _, m = run_episode(scenario, job.method, seed=job.seed, plant=make_plant(scenario, job.sim))
    return {**dict(job.labels), **m.row(run=job.run)}


def _progress(total: int, show: bool, desc: str) -> tqdm:
    return tqdm(total=total, desc=desc, unit="run", disable=not show)


def run_jobs(
    jobs: Sequence[Job],
    workers: int = 1,
    backend: str = "process",
    progress: bool = False,
    desc: str = "episodes",
    runner: Callable[[Job], dict[str, Any]] = run_job,
) -> list[dict[str, Any]]:
    """Run every job and return the rows in job order.

    :param workers: parallel worker processes (``process`` backend)
    :param backend: ``process`` or ``ray``
    :raises ValueError: unknown backend, or ``ray`` without the ``muacp[ray]`` extra
    """
    if backend not in BACKENDS:
        raise ValueError(f"--backend: must be one of {', '.join(BACKENDS)}, got {backend!r}")
    rows: dict[int, dict[str, Any]] = {}
    with _progress(len(jobs), progress, desc) as bar:
        if backend == "ray":
            for job, row in _ray_results(jobs, runner):
                rows[job.index] = row
                bar.update()
        elif workers <= 1:
            for job in jobs:
                rows[job.index] = runner(job)
                bar.update()
        else:
            with ProcessPoolExecutor(max_workers=workers) as pool:
                futures = {pool.submit(runner, job): job for job in jobs}
                for fut in as_completed(futures):
                    rows[futures[fut].index] = fut.result()
                    bar.update()
    return [rows[job.index] for job in jobs]


def _ray_results(jobs: Iterable[Job], runner: Callable[[Job], dict[str, Any]]):
    try:
        import ray
    except ImportError:
        raise ValueError("--backend: ray needs the extra: pip install 'muacp[ray]'") from None
    started_here = not ray.is_initialized()
    if started_here:
        ray.init(
            address=os.environ.get("RAY_ADDRESS"),
            include_dashboard=False,
            log_to_driver=False,
            ignore_reinit_error=True,
        )
    try:
        remote = ray.remote(num_cpus=1)(runner)
        pending = {remote.remote(job): job for job in jobs}
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            for ref in done:
                yield pending.pop(ref), ray.get(ref)
    finally:
        if started_here:
            ray.shutdown()
