"""``muacp bench --scaling``: how the per-vehicle solve time grows with the horizon and the
neighbours.

Each point is one run of the solver benchmark's seeded receding-horizon lane change
(:func:`muacp.experiments.benchmarks.bench.solver_row`): horizon ``N`` in ``HORIZONS`` with ``AT_M``
neighbours, and ``M`` in ``NEIGHBOURS`` neighbours at ``N = AT_N`` (the point shared by both
sweeps is run once). The default configuration always, the plain-IPOPT reference too on
request, interleaved per point as in ``muacp bench``.

The growth exponent is the least-squares slope of ``log t = log c + p log x`` over a sweep's
points (``t`` the median solve time [ms], in wall and in process CPU time, ``x`` the
horizon or the neighbour count; ``M = 0`` has no logarithm and is left out of the
neighbours' fit, which also reports the straight line ``t = a + b M`` over every point):
``p = 1`` is linear growth, ``p = 2`` quadratic.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from scipy.stats import linregress

from muacp.experiments.benchmarks.bench import solver_row
from muacp.experiments.running.outputs import write_output
from muacp.records import json_text
from muacp.visualization.scaling import plot_scaling

HORIZONS = (10, 20, 30, 40, 50, 60)
"""Horizons of the ``N`` sweep [steps]."""
NEIGHBOURS = (0, 1, 2, 5, 10)
"""Neighbour counts of the ``M`` sweep."""
AT_M = 5
"""Neighbours of the ``N`` sweep."""
AT_N = 30
"""Horizon of the ``M`` sweep [steps]."""


def power_fit(x: Sequence[float], t: Sequence[float]) -> dict[str, float]:
    """Least-squares fit of ``t = c x^p`` in log-log space (SciPy's ``linregress`` of
    ``log t`` on ``log x``).

    :param x: positive abscissae (at least two distinct)
    :param t: positive values, one per ``x``
    :returns: ``exponent`` ``p``, ``coefficient`` ``c`` and ``r2`` (of the log-log line)
    :raises ValueError: fewer than two distinct ``x``, or a value that is not positive
    """
    xs, ts = np.asarray(x, dtype=float), np.asarray(t, dtype=float)
    if xs.shape != ts.shape or len(np.unique(xs)) < 2:
        raise ValueError("power_fit: needs at least two distinct x, one t each")
    both = np.concatenate([xs, ts])
    if not (np.all(np.isfinite(both)) and np.all(both > 0)):
        raise ValueError("power_fit: x and t must be positive and finite")
    fit = linregress(np.log(xs), np.log(ts))
    r2 = float(fit.rvalue) ** 2 if np.ptp(ts) > 0 else 1.0  # equal times: a perfect fit
    return {"exponent": float(fit.slope), "coefficient": float(np.exp(fit.intercept)), "r2": r2}


def points(
    horizons: Sequence[int], neighbours: Sequence[int], at_m: int = AT_M, at_n: int = AT_N
) -> list[tuple[int, int]]:
    """The ``(N, M)`` points of both sweeps, each once, the ``N`` sweep first."""
    pts = [(n, at_m) for n in horizons] + [(at_n, m) for m in neighbours]
    return list(dict.fromkeys(pts))


def scaling_bench(
    horizons: Sequence[int] = HORIZONS,
    neighbours: Sequence[int] = NEIGHBOURS,
    steps: int = 60,
    reference: bool = False,
    at_m: int = AT_M,
    at_n: int = AT_N,
    progress: Callable[[dict[str, Any]], None] | None = None,
) -> list[dict[str, Any]]:
    """Every point's row per configuration (``reference`` first when asked, then
    ``default``), with ``sweeps``: the sweeps (``"N"``, ``"neighbours"``) it belongs to.

    :param steps: receding-horizon steps per point
    :param at_m: neighbours of the ``N`` sweep
    :param at_n: horizon of the neighbours' sweep [steps]
    """
    configs = ("reference", "default") if reference else ("default",)
    rows = []
    for n, m in points(horizons, neighbours, at_m, at_n):
        sweeps = []
        if n in horizons and m == at_m:
            sweeps.append("N")
        if m in neighbours and n == at_n:
            sweeps.append("neighbours")
        for config in configs:
            rows.append({**solver_row(config, n, m, steps), "sweeps": sweeps})
            if progress:
                progress(rows[-1])
    return rows


def scaling_fits(
    rows: Sequence[dict[str, Any]], keys: Sequence[str] = ("median_ms", "cpu_median_ms")
) -> list[dict[str, Any]]:
    """Per configuration, sweep and figure in ``keys`` (wall and CPU solve median), the
    growth exponent (see the module docstring); a sweep with fewer than two usable points
    gives none."""
    fits = []
    for config in dict.fromkeys(r["config"] for r in rows):
        for sweep in ("N", "neighbours"):
            for key in keys:
                pts = sorted(
                    (r[sweep], r[key])
                    for r in rows
                    if r["config"] == config and sweep in r["sweeps"]
                )
                logged = [(x, t) for x, t in pts if x > 0]
                if len({x for x, _ in logged}) < 2:
                    continue
                fit = {"config": config, "sweep": sweep, "of": key}
                fit.update(power_fit(*zip(*logged, strict=True)), points=len(logged))
                if sweep == "neighbours":
                    line = linregress(*np.array(pts, dtype=float).T)
                    fit["linear_ms_per_neighbour"] = float(line.slope)
                    fit["linear_ms_at_0"] = float(line.intercept)
                fits.append(fit)
    return fits


def table(rows: Sequence[dict[str, Any]], fits: Sequence[dict[str, Any]]) -> str:
    """The points (solve median / p99 and the planning call's median less the solve's, in
    wall and in CPU time [ms]) and the fitted exponents, as a Markdown table and lines."""
    lines = [
        "| config | N | M | solve median | p99 | plan - solve | CPU solve median | CPU p99 "
        "| CPU plan - solve | fallbacks |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in sorted(rows, key=lambda r: (r["config"] != "default", r["N"], r["neighbours"])):
        lines.append(
            f"| {r['config']} | {r['N']} | {r['neighbours']} | {r['median_ms']:.2f} | "
            f"{r['p99_ms']:.2f} | {r['overhead_median_ms']:.2f} | {r['cpu_median_ms']:.2f} | "
            f"{r['cpu_p99_ms']:.2f} | {r['overhead_cpu_median_ms']:.2f} | {r['fallbacks']} |"
        )
    for f in fits:
        what = "CPU" if f["of"].startswith("cpu") else "wall"
        line = (
            f"{f['config']}: {what} solve median ~ {f['sweep']}^{f['exponent']:.2f} "
            f"(r2 {f['r2']:.3f}, {f['points']} points)"
        )
        if "linear_ms_per_neighbour" in f:
            line += (
                f"; linear {f['linear_ms_at_0']:.2f} ms + "
                f"{f['linear_ms_per_neighbour']:.3f} ms per neighbour"
            )
        lines.append(line)
    return "\n".join(lines)


def write_scaling(
    rows: Sequence[dict[str, Any]], fits: Sequence[dict[str, Any]], figure: Path, data: Path
) -> None:
    """The two-panel figure (:func:`muacp.visualization.scaling.plot_scaling`) at ``figure``
    and ``{"points": rows, "fits": fits}`` as strict JSON at ``data``, each written whole or
    not at all.

    :raises OSError: the figure cannot be written
    :raises ValueError: the data cannot be (:func:`muacp.experiments.running.outputs.write_output`)
    """
    n_sweep = [r["neighbours"] for r in rows if "N" in r["sweeps"]]
    m_sweep = [r["N"] for r in rows if "neighbours" in r["sweeps"]]
    for path in (figure, data):
        path.parent.mkdir(parents=True, exist_ok=True)
    staged = figure.with_name(f".{figure.stem}.tmp{figure.suffix}")
    plot_scaling(
        rows,
        fits,
        staged,
        at_m=n_sweep[0] if n_sweep else AT_M,
        at_n=m_sweep[0] if m_sweep else AT_N,
    )
    staged.replace(figure)
    write_output(data, json_text({"points": list(rows), "fits": list(fits)}), "--json")
