"""The compiled SQP iteration (:mod:`muacp.planning.iteration`): the same linearization,
rows, keys and plans as the NumPy linearization, and the NumPy path wherever compiling is
off."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest
from tests.helpers import lane_change_problem, make_mpc_spec

from muacp.models.prediction import constant_velocity
from muacp.planning import compiled as C
from muacp.planning import iteration
from muacp.planning.sqp import FastMPC, Fixed, build_fast

needs_cc = pytest.mark.skipif(C.compiler() is None, reason="no C compiler here")


def _near_problem(spec):
    """A lane change past two close neighbours, so that plane rows enter the QP."""
    n = spec.horizon
    nbs = [
        constant_velocity(np.array([5.5, 1.9, 0.05, 14.0]), n, spec.dt),
        constant_velocity(np.array([-6.0, 3.0, -0.02, 15.5]), n, spec.dt),
    ]
    return lane_change_problem(spec, nbs, 0.8)


def _linearizations(spec, p, u, exact, alpha=0.0):
    """The compiled and the NumPy linearization of ``p`` at inputs ``u``."""
    fast, plain = FastMPC(spec), FastMPC(spec, compiled=False)
    assert fast._iteration[exact] is not None and plain._iteration[exact] is None
    n = spec.horizon
    fixed = Fixed(
        np.asarray(p.u_prev, float),
        np.asarray(p.zref, float),
        np.asarray(p.active, bool),
        fast._bounds(p.y_bounds, p.v_cap),
    )
    margins = np.asarray(p.margins, float)
    z0 = np.asarray(p.z0, float)
    ratios = np.tile(np.asarray(p.regularizer[1:], float), n)
    kappa = p.curvatures(n) if spec.curved else None
    fast._set_iteration(p, z0, fixed, margins, kappa, (alpha, ratios))
    got = fast._linearize_compiled(fast._iteration[exact], u, fixed, alpha)
    states, sens = plain._rollout(u, z0, kappa)
    motion = None
    if alpha > 0.0:
        z_hat, s_hat = plain._rollout(u * ratios, z0, kappa)
        motion = (alpha, (z_hat - states).reshape(-1), s_hat * ratios - sens)
    planes = plain._planes(states, p.nb_poses, p.nb_half, margins, exact)
    want = plain._linearize(u, (states, sens), fixed, planes, motion)
    return got, want


def _assert_same(got, want):
    for name in got._fields:
        a, b = getattr(got, name), getattr(want, name)
        if name in ("keys", "pair_keys", "column"):
            np.testing.assert_array_equal(a, b, err_msg=name)
        else:
            np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-9, err_msg=name)


@needs_cc
@pytest.mark.parametrize("exact", [True, False])
def test_compiled_linearization_equals_numpys(exact):
    spec = make_mpc_spec(horizon=10, slots=2)
    p = _near_problem(spec)
    rng = np.random.default_rng(3)
    for _ in range(5):
        u = rng.uniform([-3.0, -0.1], [2.0, 0.1], (10, 2)).reshape(-1)
        got, want = _linearizations(spec, p, u, exact)
        assert want.pair_keys.size > 0  # plane rows are in it
        _assert_same(got, want)


@needs_cc
@pytest.mark.slow
def test_compiled_linearization_with_the_regularizer_equals_numpys():
    spec = replace(make_mpc_spec(horizon=10, slots=2), regularizer=True)
    p = replace(_near_problem(spec), regularizer=(500.0, 0.6, 0.7))
    u = np.random.default_rng(4).uniform([-3.0, -0.1], [2.0, 0.1], (10, 2)).reshape(-1)
    got, want = _linearizations(spec, p, u, True, alpha=500.0)
    _assert_same(got, want)


@needs_cc
@pytest.mark.slow
def test_compiled_linearization_on_a_curved_road_equals_numpys():
    spec = replace(make_mpc_spec(horizon=10, slots=2), curved=True)
    p = replace(_near_problem(spec), curvature=np.linspace(0.002, 0.01, 10))
    u = np.random.default_rng(5).uniform([-3.0, -0.1], [2.0, 0.1], (10, 2)).reshape(-1)
    for exact in (True, False):
        got, want = _linearizations(spec, p, u, exact)
        _assert_same(got, want)


@needs_cc
def test_compiled_and_numpy_solves_give_the_same_plan():
    spec = make_mpc_spec(horizon=10, slots=2)
    p = _near_problem(spec)
    a = FastMPC(spec).solve(p, np.zeros((10, 2)))
    b = FastMPC(spec, compiled=False).solve(p, np.zeros((10, 2)))
    assert a.success and b.success and a.status == b.status and a.iterations == b.iterations
    np.testing.assert_allclose(a.inputs, b.inputs, atol=1e-9)
    np.testing.assert_allclose(a.states, b.states, atol=1e-9)
    assert a.cost == pytest.approx(b.cost, rel=1e-10)


def test_without_a_compiler_the_fast_path_linearizes_with_numpy(monkeypatch):
    # as compiled_together() without a compiler
    monkeypatch.setattr(iteration, "compiled_together", lambda name, fns: fns)
    spec = make_mpc_spec(horizon=8, slots=1)
    fn = build_fast(spec).sensitivity
    corners = build_fast(spec).corners
    assert iteration.iteration_functions(spec, fn, corners) == {True: None, False: None}


@needs_cc
def test_muacp_compile_0_solves_alike_uncompiled(tmp_path):
    """A process with ``MUACP_COMPILE=0`` (and an empty cache) builds nothing, takes the
    NumPy path and finds the compiled path's plan."""
    code = (
        "import json, numpy as np, sys; sys.path.insert(0, '.');"
        "from tests.planning.test_compiled_iteration import _near_problem;"
        "from tests.helpers import make_mpc_spec; from muacp.planning.sqp import FastMPC;"
        "spec = make_mpc_spec(horizon=10, slots=2); f = FastMPC(spec);"
        "assert f._iteration[True] is None and f._iteration[False] is None;"
        "s = f.solve(_near_problem(spec), np.zeros((10, 2)));"
        "print(s.status); print(json.dumps(s.inputs.reshape(-1).tolist()))"
    )
    env = {**os.environ, "MUACP_COMPILE": "0", "MUACP_CACHE": str(tmp_path)}
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    ).stdout.split("\n")
    spec = make_mpc_spec(horizon=10, slots=2)
    want = FastMPC(spec).solve(_near_problem(spec), np.zeros((10, 2)))
    assert out[0] == want.status
    np.testing.assert_allclose(np.array(json.loads(out[1])), want.inputs.reshape(-1), atol=1e-9)
    assert not list(tmp_path.iterdir())  # nothing built
