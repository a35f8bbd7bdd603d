"""One BLAS thread per planning process.

The fast path's linear algebra (the Gauss-Newton Hessian ``S^T Q_z S`` of eq. 16, the rows'
reach ``|A| x_max``) is small dense BLAS work: ``(2N x 4N)`` by ``(4N x 2N)`` at horizon
``N``. From about ``N = 40`` OpenBLAS splits such products over its threads, which costs
more than it saves on matrices this size, and oversubscribes the cores when several
episodes run side by side (``muacp experiment --jobs``): on a 2-core machine with an
experiment beside it, the bench's median solve at ``N = 40`` took 3.5-3.9 ms of CPU with
one BLAS thread and 28-30 ms with two (``muacp bench --scaling --quick``, with and without
``OPENBLAS_NUM_THREADS=2``; docs/results/benchmark.md). Parallelism in this project is
one process per episode (the process pool, Ray), never threads inside a solve.

:func:`limit_blas_threads` caps BLAS at one thread through ``threadpoolctl`` (it works after
NumPy is loaded, unlike ``OPENBLAS_NUM_THREADS``), unless the user has chosen a thread count
in the environment (``OPENBLAS_NUM_THREADS``, ``OMP_NUM_THREADS``, ``MKL_NUM_THREADS``):
that choice is left alone. The command line calls it at start and every experiment job
calls it in its worker; a program that drives the planner itself calls it once
(docs/guide/python-api.md).
"""

from __future__ import annotations

import os
from collections.abc import Mapping

THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
"""Environment variables by which a user chooses the BLAS thread count themselves."""

_applied = False


def user_chose_threads(environ: Mapping[str, str] | None = None) -> bool:
    """Whether the environment sets a BLAS thread count (then it is not overridden)."""
    env = os.environ if environ is None else environ
    return any(env.get(name, "").strip() for name in THREAD_VARIABLES)


def limit_blas_threads() -> bool:
    """Cap the BLAS libraries loaded in this process at one thread, once per process; False
    (nothing done) when the environment chose a count or ``threadpoolctl`` is missing, True
    when the cap is in place."""
    global _applied
    if _applied:
        return True
    if user_chose_threads():
        return False
    import numpy  # noqa: F401 - loads its BLAS, so that the cap finds it

    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # pragma: no cover - a core dependency; kept optional for embedders
        return False
    threadpool_limits(limits=1, user_api="blas")
    _applied = True
    return True
