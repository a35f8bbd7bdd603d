"""``muacp bench --scaling``: the growth fit on synthetic timings, and a tiny real run that
writes the figure and every point (timings themselves are measured, not asserted)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from muacp.cli import main
from muacp.experiments.benchmarks import scaling
from muacp.experiments.benchmarks.scaling import points, power_fit, scaling_bench, scaling_fits

FIGURES = ("median_ms", "cpu_median_ms")


def test_power_fit_recovers_a_known_exponent():
    n = np.array([10, 20, 30, 40, 50, 60], dtype=float)
    exact = power_fit(n, 0.03 * n**1.7)
    assert exact["exponent"] == pytest.approx(1.7, abs=1e-12)
    assert exact["coefficient"] == pytest.approx(0.03, rel=1e-12)
    assert exact["r2"] == pytest.approx(1.0)
    noisy = 0.03 * n**1.7 * np.exp(np.random.default_rng(3).normal(0.0, 0.05, n.size))
    fit = power_fit(n, noisy)
    assert fit["exponent"] == pytest.approx(1.7, abs=0.15) and 0.95 < fit["r2"] < 1.0


@pytest.mark.parametrize(
    ("x", "t"), [([10, 10], [1.0, 2.0]), ([10], [1.0]), ([0, 10], [1.0, 2.0]), ([1, 2], [1, -1])]
)
def test_power_fit_refuses_what_has_no_slope(x, t):
    with pytest.raises(ValueError, match="power_fit"):
        power_fit(x, t)


def _row(config, n, m, sweeps, ms):
    return {"config": config, "N": n, "neighbours": m, "sweeps": sweeps, "median_ms": ms}


def test_scaling_fits_per_config_and_sweep_leave_out_zero_neighbours():
    rows = []
    for config, p in (("default", 1.3), ("reference", 2.1)):
        for n in (10, 20, 40):
            rows.append(_row(config, n, 5, ["N"], 0.01 * n**p))
        crossing = 0.01 * 30**p  # N = 30, M = 5 lies on both laws
        for m in (0, 1, 2, 5):
            sweeps = ["neighbours"] + (["N"] if m == 5 else [])
            rows.append(_row(config, 30, m, sweeps, crossing * (0.5 + 0.1 * m)))
    fits = {(f["config"], f["sweep"]): f for f in scaling_fits(rows, keys=("median_ms",))}
    assert fits["default", "N"]["exponent"] == pytest.approx(1.3)
    assert fits["reference", "N"]["exponent"] == pytest.approx(2.1)
    assert fits["default", "N"]["points"] == 4  # N = 30 counts in both sweeps
    neighbours = fits["default", "neighbours"]
    assert neighbours["points"] == 3  # M = 0 has no logarithm
    assert 0 < neighbours["exponent"] < 1  # a + b M with a > 0 grows slower than M
    crossing = 0.01 * 30**1.3
    assert neighbours["linear_ms_per_neighbour"] == pytest.approx(0.1 * crossing)
    assert neighbours["linear_ms_at_0"] == pytest.approx(0.5 * crossing)


def test_points_share_the_crossing_once():
    assert points((10, 30), (0, 5)) == [(10, 5), (30, 5), (30, 0)]


def test_tiny_scaling_run_writes_the_figure_and_every_point(tmp_path):
    rows = scaling_bench((10, 15), (0, 1, 2), steps=3, reference=True, at_m=2, at_n=10)
    assert [(r["config"], r["N"], r["neighbours"]) for r in rows] == [
        (c, n, m) for n, m in ((10, 2), (15, 2), (10, 0), (10, 1)) for c in ("reference", "default")
    ]
    assert all(r["failures"] == 0 and r["median_ms"] > 0 and r["cpu_median_ms"] > 0 for r in rows)
    assert all(0 < r["cpu_median_ms"] <= r["plan_cpu_median_ms"] for r in rows)
    fits = scaling_fits(rows)
    assert {(f["config"], f["sweep"], f["of"]) for f in fits} == {
        (c, s, k) for c in ("reference", "default") for s in ("N", "neighbours") for k in FIGURES
    }
    figure, data = tmp_path / "scaling.png", tmp_path / "out" / "scaling.json"
    scaling.write_scaling(rows, fits, figure, data)
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    written = json.loads(data.read_text())
    assert [(p["config"], p["N"], p["neighbours"]) for p in written["points"]] == [
        (r["config"], r["N"], r["neighbours"]) for r in rows
    ]
    assert len(written["fits"]) == len(fits)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "scaling.png"]


def test_bench_scaling_cli_writes_table_figure_and_json(tmp_path, monkeypatch, capsys):
    def tiny(steps, reference, progress):
        rows = scaling_bench((10, 15), (1, 2), steps=2, reference=reference, at_m=2, at_n=10)
        for row in rows:
            progress(row)
        return rows

    monkeypatch.setattr(scaling, "scaling_bench", tiny)
    assert main(["bench", "--scaling", "--quick", "--out", str(tmp_path / "o")]) == 0
    out = capsys.readouterr().out
    assert "| default | 15 | 2 |" in out and "default: CPU solve median ~ N^" in out
    assert sorted(p.name for p in (tmp_path / "o").iterdir()) == ["scaling.json", "scaling.png"]
    assert [p["config"] for p in json.loads((tmp_path / "o/scaling.json").read_text())["points"]]


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--reference"], "--reference: only with --scaling"),
        (["--out", "o"], "--out: only with --scaling"),
        (["--episodes", "nowhere_7"], "--episodes: no bundled scenario 'nowhere_7'"),
        (["--scaling", "--episodes", "platoon_20"], "--episodes: not with --scaling"),
    ],
)
def test_bench_option_errors_are_one_line(tmp_path, monkeypatch, capsys, args, needle):
    def refuse(*a, **k):
        raise AssertionError("benchmarked before checking the options")

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(scaling, "scaling_bench", refuse)
    assert main(["bench", *args]) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and "\n" not in err and not list(tmp_path.iterdir())


def test_the_fits_are_the_ones_the_measured_scaling_holds():
    """SciPy's ``linregress`` gives, on a measured ``scaling.json``'s points, the exponents,
    coefficients, r² and straight lines its ``fits`` hold, written by the NumPy least
    squares (``polyfit``) it replaced."""
    import json
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "docs" / "data" / "bench" / "scaling"
    measured = json.loads((path / "scaling.json").read_text())
    fits = scaling_fits(measured["points"])
    assert len(fits) == len(measured["fits"]) == 8
    for new, old in zip(fits, measured["fits"], strict=True):
        assert new.keys() == old.keys()
        for key, value in old.items():
            assert new[key] == (
                pytest.approx(value, rel=1e-9) if isinstance(value, float) else value
            )
