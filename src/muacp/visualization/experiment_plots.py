"""Experiment figures with matplotlib (Agg backend, files only), from an experiment's
summary rows; :mod:`muacp.visualization.plots` draws the figures of one episode.

* :func:`plot_margin_tradeoff`: collision and success rate against navigation time, one
  curve per method, from the margins experiment's summary;
* :func:`plot_collision_split`: who struck whom in the runs with human-driven vehicles.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from muacp.visualization.palette import colours as _colours  # noqa: E402


def _interval(rows: list[dict[str, Any]], prefix: str) -> np.ndarray:
    """Wilson error bars (below, above) of the rows' ``prefix`` rate."""
    rate = np.array([r[f"{prefix}_rate"] for r in rows], dtype=float)
    low = np.array([r[f"{prefix}_ci_low"] for r in rows], dtype=float)
    high = np.array([r[f"{prefix}_ci_high"] for r in rows], dtype=float)
    return np.vstack([rate - low, high - rate])


def plot_margin_tradeoff(
    summary: Sequence[dict[str, Any]], path: Path, group: str = "noise"
) -> None:
    """The margin trade-off (:mod:`muacp.experiments.studies.margins`): per noise setting (columns),
    collision rate (top) and success rate (bottom) against navigation time, with 95 %
    Wilson intervals; one curve per method through its arms in margin order, each point
    labelled with its margin parameter. Arms no run of which reached its lane are left
    out."""
    rows = [r for r in summary if r.get("navigation_time") is not None and r["runs"]]
    settings = list(dict.fromkeys(r[group] for r in summary))
    families = list(dict.fromkeys(r["family"] for r in summary))
    colours = dict(zip(families, _colours(len(families)), strict=True))
    fig, axes = plt.subplots(
        2, len(settings), figsize=(4.6 * len(settings), 7), squeeze=False, sharey="row"
    )
    for col, noise in enumerate(settings):
        for family in families:
            arms = [r for r in rows if r[group] == noise and r["family"] == family]
            arms.sort(key=lambda r: -1.0 if r["margin"] in (None, "") else float(r["margin"]))
            if not arms:
                continue
            x = np.array([r["navigation_time"] for r in arms], dtype=float)
            for row, prefix in ((0, "collision"), (1, "success")):
                ax = axes[row, col]
                y = np.array([r[f"{prefix}_rate"] for r in arms], dtype=float)
                ax.errorbar(
                    x,
                    y,
                    yerr=_interval(arms, prefix),
                    color=colours[family],
                    marker="o",
                    ms=4,
                    lw=1.2,
                    capsize=3,
                    label=family.upper(),
                )
                for r, xi, yi in zip(arms, x, y, strict=True):
                    if r["margin"] not in (None, ""):
                        ax.annotate(
                            f"{float(r['margin']):g}",
                            (xi, yi),
                            textcoords="offset points",
                            xytext=(4, 4),
                            fontsize=7,
                            color=colours[family],
                        )
        axes[0, col].set_title(noise)
        axes[1, col].set_xlabel("navigation time [s]")
        for ax in axes[:, col]:
            ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel("collision rate")
    axes[1, 0].set_ylabel("success rate")
    if axes[0, 0].get_legend_handles_labels()[0]:
        axes[0, 0].legend(fontsize=8)
    fig.suptitle(
        "Margin trade-off (labels: MUACP d_max, TCM d_min, COV k [m / -]; bars: 95 % Wilson)"
    )
    fig.tight_layout()
    fig.savefig(path, dpi=130, bbox_inches="tight")
    plt.close(fig)


HUMAN_KIND_LABELS = {
    "fleet_fleet": "fleet-fleet",
    "fleet_into_human": "fleet into human",
    "human_into_fleet": "human into fleet",
}
"""The collision kinds :func:`plot_collision_split` draws, as its legend names them."""


def plot_collision_split(
    summary: Sequence[dict[str, Any]], path: Path, group: str = "setting"
) -> None:
    """Runs with human-driven vehicles (:mod:`muacp.experiments.studies.mixed`): per setting (rows
    of panels), the share of runs of each arm with a collision of each kind (bars, with
    95 % Wilson intervals; a run can have several kinds), and the median over the runs of
    the smallest time to collision with a human (right panels). Settings without humans are
    left out."""
    rows = [r for r in summary if "runs_fleet_fleet" in r and r["runs"]]
    settings = list(dict.fromkeys(r[group] for r in rows))
    if not settings:
        return
    fig, axes = plt.subplots(
        len(settings),
        2,
        figsize=(13, 2.8 * len(settings)),
        squeeze=False,
        gridspec_kw={"width_ratios": [3, 1]},
    )
    colours = dict(zip(HUMAN_KIND_LABELS, _colours(len(HUMAN_KIND_LABELS)), strict=True))
    for k, setting in enumerate(settings):
        arms = [r for r in rows if r[group] == setting]
        x = np.arange(len(arms))
        width = 0.8 / len(HUMAN_KIND_LABELS)
        ax = axes[k, 0]
        for j, (kind, label) in enumerate(HUMAN_KIND_LABELS.items()):
            rate = np.array([r[f"runs_{kind}"] / r["runs"] for r in arms])
            low = np.array([r[f"{kind}_ci_low"] for r in arms], dtype=float)
            high = np.array([r[f"{kind}_ci_high"] for r in arms], dtype=float)
            ax.bar(
                x + (j - 1) * width,
                rate,
                width,
                color=colours[kind],
                label=label,
                yerr=np.vstack([rate - low, high - rate]),
                capsize=2,
            )
        ax.set_xticks(x, [r["arm"] for r in arms], rotation=30, ha="right", fontsize=8)
        ax.set_ylabel("runs with a collision")
        ax.set_title(setting, fontsize=10)
        ax.grid(alpha=0.3, axis="y")
        ttc = [np.nan if r["min_ttc_human"] is None else r["min_ttc_human"] for r in arms]
        axes[k, 1].barh(x, ttc, color="0.5")
        axes[k, 1].set_yticks(x, [r["arm"] for r in arms], fontsize=7)
        axes[k, 1].set_xlabel("median smallest TTC to a human [s]")
        axes[k, 1].grid(alpha=0.3, axis="x")
    axes[0, 0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
