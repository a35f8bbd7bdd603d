"""Monte Carlo experiments as independent, seeded episode jobs, run in parallel.

A job is a picklable description of one episode (scenario source, field overrides, method,
seed); :func:`run_job` turns it into one flat result row. Seeds come from
``numpy.random.SeedSequence(seed, spawn_key=(group, run))``: every run of a group gets its
own independent stream, and all methods of the same run share it (common random numbers),
so a comparison of methods is paired. Rows come back in job order whatever the backend
(``process``: a local process pool; ``ray``: a Ray cluster, ``RAY_ADDRESS`` or a local one)
and whatever the number of workers, so the same seed gives the same tables.

An episode that raises comes back as a row with its message in ``error`` (the others are
kept). Stopping: SIGINT (``KeyboardInterrupt``) and SIGTERM (:class:`Terminated`, under
:func:`stop_on_sigterm`) stop the run at once: queued jobs are cancelled, the pool's
workers are terminated and joined (they ignore SIGINT themselves and exit when their
parent dies), Ray tasks are cancelled. Rows already handed to ``on_row`` are all that
remains; :mod:`muacp.experiments.running.journal` keeps them.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import socket
import threading
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from tqdm import tqdm

BACKENDS = ("process", "ray")
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)
"""The signals that stop an experiment (exit codes 130 and 143)."""

Row = dict[str, Any]


class Terminated(KeyboardInterrupt):
    """SIGTERM arrived (raised in the main thread under :func:`stop_on_sigterm`, like
    SIGINT's ``KeyboardInterrupt``)."""

    signum = signal.SIGTERM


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
    :param sim: the simulator (``2d``, ``highway`` or ``sumo``)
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


def run_job(job: Job) -> Row:
    """Run one episode and flatten its metrics into a row; ``error`` is None, or, when the
    episode raised, the exception's type and message (the row then has only the job's
    labels, scenario, method, sim, run and seed)."""
    from muacp.experiments.running.run import make_plant, run_episode, scenario_for
    from muacp.planning.threads import limit_blas_threads

    limit_blas_threads()  # pool and Ray workers: one process per episode, one BLAS thread
    name = job.scenario
    try:
        scenario = scenario_for(job.scenario, dict(job.overrides), job.sim)
        name = scenario.name
        plant = make_plant(scenario, job.sim)
        _, m = run_episode(scenario, job.method, seed=job.seed, plant=plant)
    except Exception as exc:  # one failed episode must not lose the others
        message = " ".join(str(exc).split()) or "no message"
        head = {"scenario": name, "method": job.method, "sim": job.sim, "run": job.run}
        error = f"{type(exc).__name__}: {message}"
        return {**dict(job.labels), **head, "seed": job.seed, "error": error}
    return {**dict(job.labels), **m.row(run=job.run), "error": None}


@contextmanager
def signals_deferred() -> Iterator[None]:
    """SIGINT and SIGTERM held back until the block ends, then handled as they would have
    been: for a step that must not be cut in half (a journal line and its row, a folder
    moved into place, stopping the workers). Python runs signal handlers in the main
    thread whichever thread the kernel picked, so the handlers themselves are swapped for
    the block (blocking the signal in one thread would not defer them); elsewhere than the
    main thread nothing changes."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []
    old = {signum: signal.signal(signum, lambda n, _: caught.append(n)) for signum in STOP_SIGNALS}
    try:
        yield
    finally:
        for signum, handler in old.items():
            signal.signal(signum, handler)
        if caught:
            handler = old[caught[0]]
            if callable(handler):
                handler(caught[0], None)  # KeyboardInterrupt, Terminated
            elif handler == signal.SIG_DFL:
                signal.raise_signal(caught[0])


@contextmanager
def stop_on_sigterm() -> Iterator[None]:
    """Within the block, SIGTERM raises :class:`Terminated` in the main thread (as SIGINT
    raises ``KeyboardInterrupt``), so that cleanup runs; elsewhere, and outside the main
    thread, nothing changes."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum: int, frame: Any) -> None:
        raise Terminated()

    old = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


def _watch_parent(parent: int) -> None:
    while os.getppid() == parent:
        time.sleep(0.5)
    os._exit(1)  # the experiment's process died (SIGKILL): no orphan keeps computing


def _worker_init(parent: int) -> None:
    """In each pool worker: SIGINT ignored (the parent decides), SIGTERM kills, and the
    worker exits when its parent is gone."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True).start()


def cpu_count() -> int:
    """The CPUs this process may run on."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def _progress(total: int, show: bool, desc: str) -> tqdm:
    return tqdm(total=total, desc=desc, unit="run", disable=not show)


def run_jobs(
    jobs: Sequence[Job],
    workers: int = 1,
    backend: str = "process",
    progress: bool = False,
    desc: str = "episodes",
    runner: Callable[[Job], Row] | None = None,
    done: Mapping[int, Row] | None = None,
    on_row: Callable[[Job, Row], None] | None = None,
) -> list[Row]:
    """Run every job and return the rows in job order.

    :param workers: parallel worker processes (``process`` backend; never more than jobs)
    :param backend: ``process`` or ``ray``
    :param runner: what runs a job (default :func:`run_job`)
    :param done: rows already computed, by job index: those jobs are not run again
    :param on_row: called in this process with each job and its row as it completes
    :raises ValueError: unknown backend, or ``ray`` without the ``muacp[ray]`` extra or
        with an unreachable ``RAY_ADDRESS``
    """
    check_backend(backend)
    run = runner or run_job
    rows: dict[int, Row] = dict(done or {})
    todo = [job for job in jobs if job.index not in rows]
    with _progress(len(jobs), progress, desc) as bar:
        bar.update(len(jobs) - len(todo))
        if backend == "ray":
            results = _ray_results(todo, run)
        elif min(workers, len(todo)) <= 1:
            results = ((job, run(job)) for job in todo)
        else:
            results = _pool_results(todo, run, min(workers, len(todo)))
        try:
            for job, row in results:
                rows[job.index] = row
                if on_row is not None:
                    on_row(job, row)
                bar.update()
        finally:
            results.close()  # stops the pool or the Ray tasks now, not when collected
    return [rows[job.index] for job in jobs]


def _pool_results(
    jobs: Sequence[Job], runner: Callable[[Job], Row], workers: int
) -> Iterator[tuple[Job, Row]]:
    """Rows from a local process pool as they complete; on any exception (a signal
    included) the queued jobs are cancelled and the workers terminated and joined."""
    before = set(multiprocessing.active_children())
    pool = ProcessPoolExecutor(workers, initializer=_worker_init, initargs=(os.getpid(),))
    try:
        futures = {pool.submit(runner, job): job for job in jobs}
        for fut in as_completed(futures):
            yield futures[fut], fut.result()
    except BaseException:
        with signals_deferred():
            pool.shutdown(wait=False, cancel_futures=True)
            started = [p for p in multiprocessing.active_children() if p not in before]
            for proc in started:
                proc.terminate()
            for proc in started:
                proc.join(5.0)
                if proc.is_alive():
                    proc.kill()
                    proc.join()
        raise
    pool.shutdown()


HTTP2_PREFACE = b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n" + bytes((0, 0, 0, 4, 0, 0, 0, 0, 0))
"""An HTTP/2 client's first bytes: the connection preface and an empty SETTINGS frame."""


def speaks_grpc(host: str, port: int, timeout: float) -> str | None:
    """Whether ``host:port`` answers as a gRPC server does (a Ray GCS or Ray Client server
    speaks gRPC): to an HTTP/2 preface it must reply with a SETTINGS frame within
    ``timeout`` [s]. None if it does, else why not.

    A port some other program listens on (a web server, ssh) answers otherwise or not at
    all, where ``ray.init`` would retry for minutes without a word.
    """
    try:
        with socket.create_connection((host, port), timeout=timeout) as conn:
            conn.settimeout(timeout)
            conn.sendall(HTTP2_PREFACE)
            head = b""
            while len(head) < 9:
                chunk = conn.recv(9 - len(head))
                if not chunk:
                    return "it closed the connection, no gRPC reply"
                head += chunk
    except TimeoutError:
        return f"no gRPC reply within {timeout:g} s"
    except OSError as exc:
        return exc.strerror or str(exc) or type(exc).__name__
    if head[3] != 4:  # frame type 4: SETTINGS, a gRPC (HTTP/2) server's first frame
        shown = head.decode("ascii", "replace").split("\r")[0][:40]
        return f"it is not a Ray (gRPC) server: it answered {shown!r}"
    return None


def check_backend(backend: str, timeout: float = 3.0) -> None:
    """Refuse an unknown backend, and for ``ray`` a missing extra or a ``RAY_ADDRESS``
    that is malformed, unreachable, or not a Ray (gRPC) server within ``timeout`` [s]
    (:func:`speaks_grpc`; connecting to a bad address would otherwise hang for minutes).

    :raises ValueError: naming ``--backend`` or ``RAY_ADDRESS``
    """
    if backend not in BACKENDS:
        raise ValueError(f"--backend: must be one of {', '.join(BACKENDS)}, got {backend!r}")
    if backend != "ray":
        return
    try:
        import ray  # noqa: F401
    except ImportError:
        raise ValueError("--backend: ray needs the extra: pip install 'muacp[ray]'") from None
    address = os.environ.get("RAY_ADDRESS", "").strip()
    if address in ("", "auto", "local"):
        return
    host, sep, port = address.removeprefix("ray://").rpartition(":")
    host = host.strip("[]")
    if not sep or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ValueError(
            f"RAY_ADDRESS: expected HOST:PORT, ray://HOST:PORT, auto or local, got {address!r}"
        )
    reason = speaks_grpc(host, int(port), timeout)
    if reason is not None:
        raise ValueError(f"RAY_ADDRESS: cannot reach {address!r} ({reason})")


def _ray_results(jobs: Iterable[Job], runner: Callable[[Job], Row]) -> Iterator[tuple[Job, Row]]:
    """Rows from Ray tasks as they complete; on any exception the pending tasks are
    cancelled."""
    import ray

    started_here = not ray.is_initialized()
    if started_here:
        try:
            ray.init(
                address=os.environ.get("RAY_ADDRESS") or None,
                include_dashboard=False,
                log_to_driver=False,
                ignore_reinit_error=True,
            )
        except (ConnectionError, RuntimeError, ValueError) as exc:
            message = " ".join(str(exc).split())
            raise ValueError(f"RAY_ADDRESS: Ray did not start or connect ({message})") from None
    pending: dict[Any, Job] = {}
    try:
        remote = ray.remote(num_cpus=1)(runner)
        pending = {remote.remote(job): job for job in jobs}
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            for ref in done:
                yield pending.pop(ref), ray.get(ref)
    except BaseException:
        with signals_deferred():
            for ref in pending:
                ray.cancel(ref, force=True)
        raise
    finally:
        if started_here:
            ray.shutdown()
