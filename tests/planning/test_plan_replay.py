"""The fast path and the planning pipeline against recorded plans (``plan_replay.py``):
the bench ego's 60 problems solved alone, and whole episodes (soft margins and backups,
the motion regularizer, a curved road), each against the plans stored in
``tests/data/plans/`` by the straightforward implementation of the same algorithm. The
buffers, caches and vectorized loops of the fast path and the pipeline must give the same
plans: within 1e-12 (bit for bit in practice) with the BLAS kernel that stored them
(:data:`RECORDED_BLAS`). Another kernel sums the products in another order: the solves,
each alone, then agree within 1e-9, and the closed-loop episodes, where such differences
can grow from step to step, are not compared."""

from __future__ import annotations

import numpy as np
import pytest
from tests.planning.plan_replay import (
    DATA,
    EPISODES,
    bench_scenario,
    episode_outputs,
    record_problems,
    solve_all,
    unpack_problems,
)
from threadpoolctl import threadpool_info

from muacp.planning.sqp import build_fast

RECORDED_BLAS = ("openblas", "Haswell")
"""The BLAS (``threadpoolctl``'s ``internal_api`` and ``architecture``) of the stored plans."""


def _recorded_blas() -> bool:
    return any(
        (d.get("internal_api"), d.get("architecture")) == RECORDED_BLAS for d in threadpool_info()
    )


TOL = 1e-12 if _recorded_blas() else 1e-9


def _compiled(spec) -> bool:
    return build_fast(spec).iteration[True] is not None


def _close(got: np.ndarray, want: np.ndarray) -> None:
    assert got.shape == want.shape
    np.testing.assert_allclose(got, want, rtol=0.0, atol=TOL)


@pytest.fixture(scope="module")
def stored():
    return np.load(DATA / "bench_solves.npz")


@pytest.fixture(scope="module")
def bench_spec():
    from muacp.planning.factory import make_planners

    return make_planners(bench_scenario(1))["ego"].chain.spec


@pytest.mark.parametrize("label", ["compiled", "numpy"])
def test_bench_solves_equal_the_stored_plans(stored, bench_spec, label):
    if label == "compiled" and not _compiled(bench_spec):
        pytest.skip("no compiled iteration (no compiler or MUACP_COMPILE=0)")
    got = solve_all(bench_spec, unpack_problems(stored), label == "compiled")
    _close(got["inputs"], stored[f"{label}_inputs"])
    _close(got["cost"], stored[f"{label}_cost"])
    assert list(got["iterations"]) == list(stored[f"{label}_iterations"])
    assert list(got["status"]) == list(stored[f"{label}_status"])
    assert list(got["success"]) == list(stored[f"{label}_success"])


def test_the_bench_gives_the_stored_problems(stored, bench_spec):
    """The pipeline before the solve: the bench ego's problems themselves (compiled
    linearization: the stored problems came from its plans)."""
    if not _compiled(bench_spec):
        pytest.skip("no compiled iteration (no compiler or MUACP_COMPILE=0)")
    calls, _spec = record_problems()
    want = unpack_problems(stored)
    assert len(calls) == len(want)
    for (p, g), (q, h) in zip(calls, want, strict=True):
        _close(g, h)
        for f in ("z0", "u_prev", "zref", "nb_poses", "nb_half", "margins"):
            _close(np.asarray(getattr(p, f), float), getattr(q, f))
        assert np.array_equal(p.active, q.active)
        _close(np.array(p.y_bounds, float), np.array(q.y_bounds, float))
        assert (p.v_cap is None) == (q.v_cap is None)


@pytest.mark.slow
@pytest.mark.parametrize("name", list(EPISODES))
def test_episodes_equal_the_stored_plans(name, bench_spec):
    if not _recorded_blas():
        pytest.skip(f"closed-loop plans are compared only with the BLAS {RECORDED_BLAS}")
    label = "compiled" if _compiled(bench_spec) else "numpy"
    want = np.load(DATA / f"{name}_{label}.npz")
    got = episode_outputs(name, EPISODES[name])
    for key in ("controls", "input_sums", "states"):
        _close(got[key], want[key])
    assert np.array_equal(got["iterations"], want["iterations"])
    assert np.array_equal(got["status"], want["status"])
