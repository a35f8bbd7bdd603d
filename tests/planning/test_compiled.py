"""Compiled CasADi functions: the same numbers as CasADi's virtual machine, a disk cache,
and the uncompiled function wherever compiling is off or fails."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from muacp.planning import compiled as C
from muacp.planning.planes import pair_function
from muacp.planning.qp import Buffered


@pytest.fixture
def fresh_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("MUACP_CACHE", str(tmp_path))
    C._load.cache_clear()
    yield tmp_path
    C._load.cache_clear()


def _small() -> ca.Function:
    x = ca.SX.sym("x", 3)
    return ca.Function("muacp_test_small", [x], [ca.sin(x[0]) * x[1] + x[2] * x[2]])


def test_compiled_planes_equal_the_virtual_machine_bit_for_bit():
    if C.compiler() is None:
        pytest.skip("no C compiler here")
    rng = np.random.default_rng(7)
    k = 400
    for exact in (True, False):
        vm = pair_function(exact).map("vm", "serial", k, [3], [])
        built = C.compiled(vm)
        assert built is not vm  # really compiled
        a, b = Buffered(vm), Buffered(built)
        for trial in range(20):
            ego = np.column_stack(
                [rng.uniform(-20, 20, k), rng.uniform(-6, 6, k), rng.normal(0, 0.3, k)]
            )
            if trial % 2:
                ego[:, :2] *= 0.1  # many overlapping boxes
            nb = np.column_stack(
                [rng.uniform(-20, 20, k), rng.uniform(-6, 6, k), rng.normal(0, 0.3, k)]
            )
            half = np.column_stack([rng.uniform(1, 8, k), rng.uniform(0.8, 1.3, k)])
            ego_half = np.array([2.25, 0.9])
            want = [r.copy() for r in a(ego, nb, half, ego_half)]
            got = b(ego, nb, half, ego_half)
            for w, g in zip(want, got, strict=True):
                assert np.array_equal(w, g)


def test_a_build_is_cached_on_disk_and_reused(fresh_cache):
    if C.compiler() is None:
        pytest.skip("no C compiler here")
    fn = _small()
    first = C.compiled(fn)
    libs = list(fresh_cache.glob("muacp_test_small-*.so"))
    assert len(libs) == 1 and first is not fn
    stamp = libs[0].stat().st_mtime_ns
    C._load.cache_clear()  # a new process: it finds the library, does not build again
    second = C.compiled(fn)
    assert libs[0].stat().st_mtime_ns == stamp
    x = [0.3, -1.2, 2.0]
    assert float(second(x)) == float(fn(x)) == float(first(x))


def test_compiling_off_or_failing_gives_the_function_itself(fresh_cache, monkeypatch, caplog):
    fn = _small()
    monkeypatch.setenv("MUACP_COMPILE", "0")
    assert C.compiler() is None
    assert C.compiled(fn) is fn
    monkeypatch.setenv("MUACP_COMPILE", "1")
    monkeypatch.setenv("CC", "false")  # a "compiler" that always fails
    C._load.cache_clear()
    with caplog.at_level("WARNING", logger="muacp.planning.compiled"):
        assert C.compiled(fn) is fn
    assert "compiling muacp_test_small failed" in caplog.text
    assert not list(fresh_cache.glob("*.so"))  # nothing half-written left behind


def test_functions_compiled_together_share_one_library(fresh_cache, monkeypatch):
    if C.compiler() is None:
        pytest.skip("no C compiler here")
    inner = _small()
    x = ca.MX.sym("x", 3)
    first = ca.Function("muacp_test_first", [x], [inner(x) + 1.0])
    second = ca.Function("muacp_test_second", [x], [2.0 * inner(x)])
    built = C.compiled_together("muacp_test_pair", [first, second])
    assert all(b is not f for b, f in zip(built, (first, second), strict=True))
    assert len(list(fresh_cache.glob("muacp_test_pair-*.so"))) == 1  # one library
    point = [0.3, -1.2, 2.0]
    assert float(built[0](point)) == float(first(point))
    assert float(built[1](point)) == float(second(point))
    monkeypatch.setenv("MUACP_COMPILE", "0")
    C._load_all.cache_clear()
    assert C.compiled_together("muacp_test_pair", [first, second]) == [first, second]
    C._load_all.cache_clear()
