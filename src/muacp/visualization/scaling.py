"""The figure of ``muacp bench --scaling``: per-vehicle solve time against the horizon
(log-log, with the fitted power law ``t = c N^p``) and against the neighbours."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.ticker import FixedFormatter, FixedLocator, NullLocator  # noqa: E402

_COLOURS = {"default": "tab:blue", "reference": "tab:red"}


def _sweep(rows: Sequence[dict[str, Any]], config: str, sweep: str) -> np.ndarray:
    """``(k, 4)``: the sweep's abscissa, median and p99 solve time and CPU median [ms],
    sorted."""
    pts = sorted(
        (r[sweep], r["median_ms"], r["p99_ms"], r["cpu_median_ms"])
        for r in rows
        if r["config"] == config and sweep in r["sweeps"]
    )
    return np.array(pts, dtype=float).reshape(-1, 4)


def _fit(fits: Sequence[dict[str, Any]], config: str, sweep: str, of: str) -> dict[str, Any] | None:
    return next(
        (f for f in fits if (f["config"], f["sweep"], f["of"]) == (config, sweep, of)), None
    )


def plot_scaling(
    rows: Sequence[dict[str, Any]],
    fits: Sequence[dict[str, Any]],
    path: Path,
    at_m: int,
    at_n: int,
) -> None:
    """Two panels: median (line), p99 (dashed) and CPU-time median (triangles) of the solve
    [ms] against ``N`` (log-log, ``at_m`` neighbours) with the fitted power law of the
    median (dash-dotted), and against the neighbours (``N = at_n``); one colour per configuration.

    :param rows: :func:`muacp.experiments.benchmarks.scaling.scaling_bench`'s rows
    :param fits: :func:`muacp.experiments.benchmarks.scaling.scaling_fits`'s fits
    """
    fig, (ax_n, ax_m) = plt.subplots(1, 2, figsize=(10, 4))
    for config in dict.fromkeys(r["config"] for r in rows):
        colour = _COLOURS.get(config)
        for ax, sweep in ((ax_n, "N"), (ax_m, "neighbours")):
            pts = _sweep(rows, config, sweep)
            if not len(pts):
                continue
            fit = _fit(fits, config, sweep, "median_ms")
            cpu = _fit(fits, config, sweep, "cpu_median_ms")
            label = config + (f" (p = {fit['exponent']:.2f})" if fit else "")
            ax.plot(pts[:, 0], pts[:, 1], "o-", color=colour, label=f"{label} median")
            ax.plot(pts[:, 0], pts[:, 2], "s--", color=colour, alpha=0.6, label=f"{config} p99")
            label = f"{config} CPU median" + (f" (p = {cpu['exponent']:.2f})" if cpu else "")
            ax.plot(pts[:, 0], pts[:, 3], "^:", color=colour, alpha=0.8, label=label)
            if fit and sweep == "N":
                x = np.geomspace(pts[:, 0].min(), pts[:, 0].max(), 50)
                y = fit["coefficient"] * x ** fit["exponent"]
                ax.plot(x, y, "-.", color=colour, lw=0.8, label=f"{config} fit c N^p")
    ax_n.set_xscale("log")
    ax_n.set_yscale("log")
    horizons = sorted({r["N"] for r in rows if "N" in r["sweeps"]})
    ax_n.xaxis.set_major_locator(FixedLocator(horizons))
    ax_n.xaxis.set_major_formatter(FixedFormatter([str(n) for n in horizons]))
    ax_n.xaxis.set_minor_locator(NullLocator())
    ax_n.set_xlabel("horizon N [steps]")
    ax_n.set_title(f"solve time vs horizon ({at_m} neighbours)")
    ax_m.set_yscale("log")
    ax_m.set_xlabel("neighbours M")
    ax_m.set_title(f"solve time vs neighbours (N = {at_n})")
    for ax in (ax_n, ax_m):
        ax.set_ylabel("solve time per vehicle [ms]")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
