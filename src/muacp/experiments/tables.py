"""Summaries of experiment rows: success rates with Wilson intervals, the runs failing for
each reason (:data:`~muacp.experiments.formation_check.FAILURE_REASONS`), averages with the
number of runs they cover, Table I layout."""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from scipy.stats import binomtest, norm

from muacp.experiments.formation_check import FAILURE_REASONS

FAILURE_COLUMNS = tuple(f"failed_{reason}" for reason in FAILURE_REASONS)
"""Per reason, the runs that failed for it (a run can fail for several)."""

TABLE1_COLUMNS = (
    "platoon_size",
    "method",
    "runs",
    "errors",
    "success_rate",
    "success_ci_low",
    "success_ci_high",
    "navigation_time",
    "avg_velocity",
    "avg_heading",
    "navigation_runs",
    "formation_time",
    "formation_runs",
    "collisions",
    *FAILURE_COLUMNS,
    "final_min_headway",
    "solve_ms_median",
)

SMOOTHNESS = ("rms_heading_rate", "rms_jerk", "rms_steer_rate")
"""Per-run smoothness columns whose medians a summary reports."""


def wilson_interval(successes: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion, 95% at the default ``z``: SciPy's
    ``binomtest(successes, n).proportion_ci(method="wilson")`` at the confidence level
    ``2 Phi(z) - 1`` of ``z``; NaN for ``n = 0``."""
    if n == 0:
        return math.nan, math.nan
    level = 2.0 * float(norm.cdf(z)) - 1.0
    ci = binomtest(int(successes), int(n)).proportion_ci(confidence_level=level, method="wilson")
    return max(0.0, float(ci.low)), min(1.0, float(ci.high))


def _stat(values: list[Any], fn=np.mean) -> float | None:
    """``fn`` of the values that are numbers (not None, not NaN, not an empty CSV cell), or
    None if there are none."""
    vals = [float(v) for v in values if v is not None and v == v and v != ""]
    return float(fn(vals)) if vals else None


def failure_reasons(row: dict[str, Any]) -> tuple[str, ...]:
    """The failure reasons of a row: ``runs.csv`` joins them by ``+`` (empty: none); rows
    written before the column existed have none."""
    value = row.get("failure_reasons") or ()
    if isinstance(value, str):
        value = value.split("+")
    return tuple(r for r in value if r)


def _covered(values: list[Any]) -> int:
    """How many values are numbers (not None, not NaN, not empty)."""
    return len([v for v in values if v is not None and v == v and v != ""])


def summarize(rows: Sequence[dict[str, Any]], keys: Sequence[str]) -> list[dict[str, Any]]:
    """One summary row per distinct ``keys`` combination, in first-seen order.

    Success and collision rates come with Wilson intervals (:func:`wilson_interval`).
    Navigation time, averaged velocity and heading (each run's over its tested vehicles'
    navigation windows) are averaged over the runs where some tested vehicle reached its
    lane (``navigation_runs``), the formation time over the runs where every vehicle did
    (``formation_runs``); ``failed_<reason>`` counts the runs failing for each reason;
    ``final_min_headway`` is the smallest over the runs; the smoothness figures (RMS heading
    rate, commanded jerk and steering rate of the tested vehicles,
    :func:`muacp.experiments.metrics.smoothness`) and the solve time are medians over the
    runs (rows written before a column existed give None, or 0 for the failure counts).
    Episodes that raised (a non-empty ``error``) are counted in ``errors`` and left out of
    everything else (``runs`` included); a group of nothing else has None figures.
    """
    groups: dict[tuple, list[dict[str, Any]]] = {}
    for row in rows:
        groups.setdefault(tuple(row[k] for k in keys), []).append(row)
    out = []
    for key, everything in groups.items():
        group = [r for r in everything if not r.get("error")]
        n = len(group)
        wins = sum(bool(r["success"]) for r in group)
        low, high = wilson_interval(wins, n) if n else (None, None)
        crashes = sum(bool(r["collision"]) for r in group)
        crash_low, crash_high = wilson_interval(crashes, n) if n else (None, None)
        reasons = [failure_reasons(r) for r in group]
        nav = [r["navigation_time"] for r in group]
        formed = [r.get("formation_time") for r in group]
        out.append(
            {
                **dict(zip(keys, key, strict=True)),
                "runs": n,
                "errors": len(everything) - n,
                "success_rate": wins / n if n else None,
                "success_ci_low": low,
                "success_ci_high": high,
                "navigation_time": _stat(nav),
                "avg_velocity": _stat([r["avg_velocity"] for r in group]),
                "avg_heading": _stat([r["avg_heading"] for r in group]),
                "navigation_runs": _covered(nav),
                "formation_time": _stat(formed),
                "formation_runs": _covered(formed),
                "collisions": crashes,
                "collision_rate": crashes / n if n else None,
                "collision_ci_low": crash_low,
                "collision_ci_high": crash_high,
                **{
                    col: sum(reason in found for found in reasons)
                    for col, reason in zip(FAILURE_COLUMNS, FAILURE_REASONS, strict=True)
                },
                "final_min_headway": _stat([r.get("final_min_headway") for r in group], np.min),
                "backup_activations": sum(int(r["backup_activations"]) for r in group),
                "min_gap": _stat([r.get("min_gap") for r in group], np.min),
                **{k: _stat([r.get(k) for r in group], np.median) for k in SMOOTHNESS},
                "solve_ms_median": _stat([r["solve_ms_median"] for r in group], np.median),
                "solve_ms_p99": _stat([r.get("solve_ms_p99") for r in group], np.max),
                "solve_ms_max": _stat([r.get("solve_ms_max") for r in group], np.max),
            }
        )
    return out


def write_csv(
    path: Path, rows: Sequence[dict[str, Any]], columns: Sequence[str] | None = None
) -> None:
    """Write rows (all columns, or ``columns``) to a CSV file."""
    columns = list(columns or (rows[0].keys() if rows else []))
    with open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=columns, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)


def _fmt(value: Any, digits: int = 4) -> str:
    if value is None:
        return "n/a"
    if isinstance(value, float):
        return f"{value:.{digits}f}"
    return str(value)


def table1_markdown(summary: Sequence[dict[str, Any]], title: str) -> str:
    """The paper's Table I layout: one block per platoon size, one column per method; after
    the paper's rows, how many runs the averages cover and the runs failing for each
    reason."""
    lines = [f"# {title}", ""]
    for size in dict.fromkeys(r["platoon_size"] for r in summary):
        block = [r for r in summary if r["platoon_size"] == size]
        lines += [
            f"## {size} AVs",
            "",
            "| Approach | " + " | ".join(r["method"].upper() for r in block) + " |",
            "|---|" + "---|" * len(block),
        ]
        rows = [
            ("Runs", "runs", 0),
            ("Episodes that raised (not in the rows below)", "errors", 0),
            ("Success rate", "success_rate", 2),
            ("Success 95% CI (Wilson)", None, 2),
            ("Navigation time (s)", "navigation_time", 2),
            ("Averaged velocity (m/s)", "avg_velocity", 4),
            ("Averaged heading angle (rad)", "avg_heading", 4),
            ("Runs the three averages cover", "navigation_runs", 0),
            ("Formation time (s)", "formation_time", 2),
            ("Runs the formation time covers", "formation_runs", 0),
            ("Collisions", "collisions", 0),
            *((f"Failed: {r}", f"failed_{r}", 0) for r in FAILURE_REASONS),
            ("Min. final time headway (s)", "final_min_headway", 2),
            ("Backup activations", "backup_activations", 0),
            ("Min. ground-truth gap (m)", "min_gap", 2),
            ("Solve time median (ms)", "solve_ms_median", 1),
        ]
        for label, key, digits in rows:
            if key is None:
                cells = [
                    f"[{_fmt(r['success_ci_low'], 2)}, {_fmt(r['success_ci_high'], 2)}]"
                    for r in block
                ]
            else:
                cells = [_fmt(r[key], digits) for r in block]
            lines.append(f"| {label} | " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines)


MARGINS_COLUMNS = (
    ("arm", "arm", None),
    ("runs", "runs", 0),
    ("collision rate [95% CI]", "collision", 3),
    ("success rate [95% CI]", "success", 3),
    ("navigation time [s]", "navigation_time", 2),
    ("averaged velocity [m/s]", "avg_velocity", 2),
    ("backups", "backup_activations", 0),
    ("min gap [m]", "min_gap", 2),
    ("min final headway [s]", "final_min_headway", 2),
    ("raised", "errors", 0),
)
"""The margins table: label, summary column (or rate prefix), digits."""


def _rate(row: dict[str, Any], prefix: str, digits: int) -> str:
    rate = row[f"{prefix}_rate"]
    if rate is None:
        return "n/a"
    low, high = row[f"{prefix}_ci_low"], row[f"{prefix}_ci_high"]
    return f"{rate:.{digits}f} [{low:.{digits}f}, {high:.{digits}f}]"


def margins_markdown(summary: Sequence[dict[str, Any]], title: str) -> str:
    """One table per noise setting, one row per arm (:mod:`muacp.experiments.margins`):
    collision and success rates with their Wilson intervals, navigation time and averaged
    velocity (means over the runs where a tested vehicle reached its lane), backups, the
    smallest gap and final headway over the runs."""
    lines = [f"# {title}", ""]
    for noise in dict.fromkeys(r["noise"] for r in summary):
        lines += [
            f"## {noise}",
            "",
            "| " + " | ".join(c[0] for c in MARGINS_COLUMNS) + " |",
            "|" + "---|" * len(MARGINS_COLUMNS),
        ]
        for row in (r for r in summary if r["noise"] == noise):
            cells = [
                _rate(row, key, digits)
                if key in ("collision", "success")
                else (str(row[key]) if digits is None else _fmt(row[key], digits))
                for _, key, digits in MARGINS_COLUMNS
            ]
            lines.append("| " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines)
