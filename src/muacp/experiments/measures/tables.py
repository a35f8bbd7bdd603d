"""Summaries of experiment rows: success rates with Wilson intervals, the runs failing for
each reason (:data:`~muacp.experiments.measures.formation_check.FAILURE_REASONS`), averages with the
number of runs they cover, Table I layout."""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from scipy.stats import binomtest, norm, ttest_rel

from muacp.experiments.measures.formation_check import FAILURE_REASONS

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


def _over_bound(group: Sequence[dict[str, Any]]) -> list[float]:
    """Each run's formation time over its lower bound (``formation_bound``), where it has
    both."""
    out = []
    for r in group:
        t, b = r.get("formation_time"), r.get("formation_bound")
        if t not in (None, "") and b not in (None, "") and float(b) > 0 and t == t:
            out.append(float(t) / float(b))
    return out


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
    (``formation_runs``), and ``formation_over_bound`` is the median over the runs of the
    formation time over its lower bound (``formation_bound``, rows that have one);
    ``failed_<reason>`` counts the runs failing for each reason;
    ``final_min_headway`` is the smallest over the runs; the smoothness figures (RMS heading
    rate, commanded jerk and steering rate of the tested vehicles,
    :func:`muacp.experiments.measures.metrics.smoothness`) and the solve time are medians over the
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
                "formation_over_bound": _stat(_over_bound(group), np.median),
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
                **_human_figures(group),
            }
        )
    return out


HUMAN_KINDS = ("fleet_fleet", "fleet_into_human", "human_into_fleet", "human_human")
"""The collision kinds of a run with human-driven vehicles
(:func:`muacp.experiments.measures.metrics.human_summary`)."""


def _human_figures(group: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """With human-driven vehicles (rows with ``human_*`` columns): the runs with a collision
    of each kind (``runs_<kind>``, with Wilson intervals), the median over the runs of each
    run's smallest time to collision with a human and the smallest gap to one over them
    all; nothing for rows without humans."""
    if not any("human_vehicles" in r for r in group):
        return {}
    n = len(group)
    out: dict[str, Any] = {}
    for kind in HUMAN_KINDS:
        hits = sum(int(_as_number(r.get(f"human_{kind}")) or 0) > 0 for r in group)
        low, high = wilson_interval(hits, n) if n else (None, None)
        out |= {f"runs_{kind}": hits, f"{kind}_ci_low": low, f"{kind}_ci_high": high}
    out["min_ttc_human"] = _stat([_as_number(r.get("human_min_ttc")) for r in group], np.median)
    out["min_gap_human"] = _stat([_as_number(r.get("human_min_gap")) for r in group], np.min)
    out["human_vehicles"] = _stat([_as_number(r.get("human_vehicles")) for r in group])
    return out


def _as_number(value: Any) -> float | None:
    """A cell as a number: None for empty or missing (``runs.csv`` text included)."""
    if value is None or value == "":
        return None
    return float(value)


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


def margins_markdown(summary: Sequence[dict[str, Any]], title: str, group: str = "noise") -> str:
    """One table per noise setting, one row per arm (:mod:`muacp.experiments.studies.margins`):
    collision and success rates with their Wilson intervals, navigation time and averaged
    velocity (means over the runs where a tested vehicle reached its lane), backups, the
    smallest gap and final headway over the runs."""
    lines = [f"# {title}", ""]
    for noise in dict.fromkeys(r[group] for r in summary):
        lines += [
            f"## {noise}",
            "",
            "| " + " | ".join(c[0] for c in MARGINS_COLUMNS) + " |",
            "|" + "---|" * len(MARGINS_COLUMNS),
        ]
        for row in (r for r in summary if r[group] == noise):
            cells = [
                _rate(row, key, digits)
                if key in ("collision", "success")
                else (str(row[key]) if digits is None else _fmt(row[key], digits))
                for _, key, digits in MARGINS_COLUMNS
            ]
            lines.append("| " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines)


def human_markdown(summary: Sequence[dict[str, Any]], key: str = "setting") -> str:
    """Per setting with human-driven vehicles, per arm: the runs with a collision of each
    kind (:data:`HUMAN_KINDS`) with Wilson intervals, the median smallest TTC to a human
    and the smallest gap to one ("" when no row has humans)."""
    rows = [r for r in summary if "runs_fleet_fleet" in r]
    lines: list[str] = []
    for setting in dict.fromkeys(r[key] for r in rows):
        lines += [
            f"## {setting}: collisions by kind (runs with one) and closest approach to humans",
            "",
            "| arm | runs | fleet-fleet | fleet into human | human into fleet | human-human "
            "(not the fleet's) | median min TTC to a human [s] | min gap to a human [m] |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for r in (r for r in rows if r[key] == setting):
            cells = [r["arm"], str(r["runs"])]
            for kind in HUMAN_KINDS:
                low, high = r[f"{kind}_ci_low"], r[f"{kind}_ci_high"]
                ci = "" if low is None else f" [{low:.2f}, {high:.2f}]"
                cells.append(f"{r[f'runs_{kind}']}{ci}")
            cells += [_fmt(r["min_ttc_human"], 2), _fmt(r["min_gap_human"], 2)]
            lines.append("| " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines)


PAIRED_REFERENCE = "muacp d_max=2"
"""The arm every other arm of a margins experiment is compared with, seed by seed: MUACP at
the paper's ``d_max``."""


def paired_difference_interval(
    both: int, arm_only: int, reference_only: int, neither: int, z: float = 1.959964
) -> tuple[float, float, float]:
    """The difference ``p_arm - p_ref`` of two proportions measured on the same units, and
    its 95 % interval (at the default ``z``) by Newcombe's method 10 (R. G. Newcombe,
    "Improved confidence intervals for the difference between binomial proportions based
    on paired data", Stat. Med. 17, 1998): the Wilson intervals of the two proportions,
    combined with the phi correlation of the paired outcomes. NaN for no pairs.

    :param both: units where both outcomes are positive (``a`` of the 2x2 table)
    :param arm_only: positive for the arm only (``b``)
    :param reference_only: positive for the reference only (``c``)
    :param neither: negative for both (``d``)
    """
    a, b, c, d = both, arm_only, reference_only, neither
    n = a + b + c + d
    if n == 0:
        return math.nan, math.nan, math.nan
    p1, p2 = (a + b) / n, (a + c) / n
    l1, u1 = wilson_interval(a + b, n, z)
    l2, u2 = wilson_interval(a + c, n, z)
    denominator = (a + b) * (c + d) * (a + c) * (b + d)
    phi = (a * d - b * c) / math.sqrt(denominator) if denominator > 0 else 0.0
    delta = p1 - p2
    low = delta - math.sqrt(
        max((p1 - l1) ** 2 - 2 * phi * (p1 - l1) * (u2 - p2) + (u2 - p2) ** 2, 0.0)
    )
    high = delta + math.sqrt(
        max((u1 - p1) ** 2 - 2 * phi * (u1 - p1) * (p2 - l2) + (p2 - l2) ** 2, 0.0)
    )
    return delta, max(low, -1.0), min(high, 1.0)


def _flag(value: Any) -> bool:
    """A boolean cell: a bool, or ``runs.csv``'s ``True`` / ``False`` text."""
    return value.strip().lower() in ("true", "1") if isinstance(value, str) else bool(value)


def _number(value: Any) -> float | None:
    """A numeric cell, or None when empty or NaN."""
    if value is None or value == "":
        return None
    value = float(value)
    return None if math.isnan(value) else value


_CELLS = ((True, True), (True, False), (False, True), (False, False))
"""The 2x2 table's cells in :func:`paired_difference_interval`'s order: (arm, reference)."""


def paired_mean_interval(arm: np.ndarray, reference: np.ndarray) -> dict[str, Any]:
    """The mean of ``arm - reference`` over paired runs and its Student-t 95 % interval,
    SciPy's ``ttest_rel(arm, reference).confidence_interval()`` (None for fewer than two
    pairs; the mean itself at both ends when every difference is the same), keyed as
    :func:`margins_paired` writes them."""
    n = int(arm.size)
    row: dict[str, Any] = {"navigation_pairs": n}
    row["navigation_diff"] = float(np.mean(arm - reference)) if n else None
    if n < 2:
        return row | {"navigation_low": None, "navigation_high": None}
    ci = ttest_rel(arm, reference).confidence_interval(confidence_level=0.95)
    return row | {"navigation_low": float(ci.low), "navigation_high": float(ci.high)}


def margins_paired(
    rows: Sequence[dict[str, Any]], reference: str = PAIRED_REFERENCE, group: str = "noise"
) -> list[dict[str, Any]]:
    """Every arm of a margins experiment against ``reference`` on the same seeds, per noise
    setting (runs matched by ``run`` and ``seed``; episodes that raised are left out):
    the success and collision differences (arm less reference) with Newcombe's paired
    interval (:func:`paired_difference_interval`), the runs only the arm / only the
    reference succeeded in, the exact McNemar p-value of the success difference (two-sided
    binomial test of the discordant runs), and the mean navigation-time difference over the
    runs where both have one, with its Student-t 95 % interval (None for fewer than two).
    Settings without the reference arm give no rows."""
    out = []
    for noise in dict.fromkeys(r[group] for r in rows):
        setting = [r for r in rows if r[group] == noise and not r.get("error")]
        base = {(r["run"], r["seed"]): r for r in setting if r["arm"] == reference}
        if not base:
            continue
        for arm in dict.fromkeys(r["arm"] for r in setting if r["arm"] != reference):
            pairs = [
                (r, base[(r["run"], r["seed"])])
                for r in setting
                if r["arm"] == arm and (r["run"], r["seed"]) in base
            ]
            row: dict[str, Any] = {group: noise, "arm": arm, "reference": reference}
            row["pairs"] = len(pairs)
            for outcome in ("success", "collision"):
                flags = [(_flag(x[outcome]), _flag(y[outcome])) for x, y in pairs]
                table = [sum(f == cell for f in flags) for cell in _CELLS]
                diff, low, high = paired_difference_interval(*table)
                row |= {f"{outcome}_diff": diff, f"{outcome}_low": low, f"{outcome}_high": high}
                discordant = table[1] + table[2]
                p_value = float(binomtest(table[1], discordant).pvalue) if discordant else 1.0
                if outcome == "success":
                    row |= {"arm_only": table[1], "reference_only": table[2]}
                    row["mcnemar_p"] = p_value
                else:
                    row["collision_mcnemar_p"] = p_value
            times = [
                (_number(x["navigation_time"]), _number(y["navigation_time"])) for x, y in pairs
            ]
            both = [(t, u) for t, u in times if t is not None and u is not None]
            pairs_t = np.array(both, dtype=float).reshape(-1, 2)
            row |= paired_mean_interval(pairs_t[:, 0], pairs_t[:, 1])
            out.append(row)
    return out


def margins_paired_markdown(paired: Sequence[dict[str, Any]], key: str = "noise") -> str:
    """The tables of :func:`margins_paired`, one per setting of ``key`` ("" for none)."""
    lines: list[str] = []
    for noise in dict.fromkeys(r[key] for r in paired):
        group = [r for r in paired if r[key] == noise]
        lines += [
            f"## {noise}: each arm against {group[0]['reference']} on the same seeds",
            "",
            "| arm | pairs | success difference [95% CI] | succeeded only here / only in the "
            "reference | McNemar p | collision difference [95% CI] | collision McNemar p "
            "| navigation-time difference [s] [95% CI] (pairs) |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for r in group:
            nav = "n/a"
            if r["navigation_diff"] is not None:
                nav = f"{r['navigation_diff']:+.2f}"
                if r["navigation_low"] is not None:
                    nav += f" [{r['navigation_low']:+.2f}, {r['navigation_high']:+.2f}]"
                nav += f" ({r['navigation_pairs']})"
            cells = [
                r["arm"],
                str(r["pairs"]),
                _signed(r, "success"),
                f"{r['arm_only']} / {r['reference_only']}",
                f"{r['mcnemar_p']:.3f}",
                _signed(r, "collision"),
                f"{r['collision_mcnemar_p']:.3f}",
                nav,
            ]
            lines.append("| " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines)


def _signed(row: dict[str, Any], prefix: str) -> str:
    diff = row[f"{prefix}_diff"]
    if diff is None or math.isnan(diff):
        return "n/a"
    return f"{diff:+.3f} [{row[f'{prefix}_low']:+.3f}, {row[f'{prefix}_high']:+.3f}]"
