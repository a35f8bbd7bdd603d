"""The compact summary an experiment prints to the terminal.

An experiment's summary file (``summary.csv`` of a sweep, ``margins.csv``, ``mixed.csv``,
``table1.csv``) has one row per group and 20 to 50 columns; the terminal gets the columns
that answer the experiment's question, aligned in plain text, about 100 characters wide:
the group (scenario, method, grid point, arm, setting), successes out of the runs with
their Wilson 95 % interval, collisions, navigation time [s], the smallest ground-truth gap
[m] and the backups. The full table stays in the files (the summary's ``.csv`` and
``.md``): failure reasons, formation time, headways, smoothness, solve times.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from muacp.records import read_csv_rows

GROUP_COLUMNS = ("platoon_size", "noise", "setting", "scenario", "method", "arm", "point")
"""Columns that name a summary row's group, in the order they are shown (those present)."""
POINT_WIDTH = 24
"""Widest grid-point label shown [characters]; a longer one is cut with an ellipsis."""


def _number(cell: str) -> float | None:
    try:
        value = float(cell)
    except ValueError:
        return None
    return value if math.isfinite(value) else None


def _fixed(cell: str, digits: int) -> str:
    value = _number(cell)
    return "-" if value is None else f"{value:.{digits}f}"


def _point(cell: str) -> dict[str, Any] | None:
    """A summary's grid point (``{"communication.sigma": 0.3}``), None when it is not one."""
    try:
        point = json.loads(cell) if cell else {}
    except json.JSONDecodeError:
        return None
    return point if isinstance(point, dict) else None


def point_label(cell: str, shown: Sequence[str] | None = None) -> str:
    """A grid point as ``sigma=0.3``: each key's last part, only the keys in ``shown`` (all
    when None), cut to :data:`POINT_WIDTH`."""
    point = _point(cell)
    if point is None:
        text = cell
    else:
        keep = [k for k in point if shown is None or k in shown]
        text = " ".join(f"{k.rsplit('.', 1)[-1]}={point[k]}" for k in keep) or "-"
    return text if len(text) <= POINT_WIDTH else text[: POINT_WIDTH - 1] + "…"


def varying_keys(cells: Sequence[str]) -> tuple[str, ...]:
    """The grid keys whose value differs between the points ``cells``, in their order."""
    points = [p for p in map(_point, cells) if p is not None]
    keys = dict.fromkeys(k for p in points for k in p)
    return tuple(k for k in keys if len({json.dumps(p.get(k)) for p in points}) > 1)


def compact_row(row: dict[str, str], shown: Sequence[str] | None = None) -> dict[str, str]:
    """One summary row as the terminal shows it (module docstring); of its grid point only
    the keys in ``shown`` (all when None)."""
    out = {
        c: point_label(row[c], shown) if c == "point" else row[c] for c in GROUP_COLUMNS if c in row
    }
    runs, rate = _number(row.get("runs", "")), _number(row.get("success_rate", ""))
    success = "-" if runs is None or rate is None else f"{round(runs * rate)}/{round(runs)}"
    low, high = row.get("success_ci_low", ""), row.get("success_ci_high", "")
    interval = "-" if _number(low) is None else f"[{_fixed(low, 2)}, {_fixed(high, 2)}]"
    out |= {
        "success": success,
        "95% CI": interval,
        "coll.": row.get("collisions", "-") or "-",
        "nav [s]": _fixed(row.get("navigation_time", ""), 2),
    }
    if "min_gap" in row:
        out["gap [m]"] = _fixed(row["min_gap"], 2)
    if "backup_activations" in row:
        out["backups"] = row["backup_activations"] or "-"
    return out


def text_table(rows: Sequence[dict[str, Any]]) -> str:
    """``rows`` (mappings with the same keys) as an aligned plain-text table: a header, a
    rule, one line per row; text columns left-aligned, the others right-aligned."""
    if not rows:
        return "(no rows)"
    columns = list(rows[0])
    cells = [[str(r.get(c, "")) for c in columns] for r in rows]
    widths = [max(len(c), *(len(line[k]) for line in cells)) for k, c in enumerate(columns)]
    left = [c in GROUP_COLUMNS for c in columns]

    def line(values: Sequence[str]) -> str:
        cells = zip(values, widths, left, strict=True)
        parts = [v.ljust(w) if lft else v.rjust(w) for v, w, lft in cells]
        return "  ".join(parts).rstrip()

    rule = "  ".join("-" * w for w in widths)
    return "\n".join([line(columns), rule, *(line(c) for c in cells)])


def compact_summary(path: Path) -> str:
    """The terminal summary of the experiment summary file ``path`` (a CSV file), with a
    last line naming the files that hold every column.

    :raises ValueError: the file is missing, empty or ragged, naming it
    """
    path = Path(path)
    summary = read_csv_rows(path)
    points = [r.get("point", "") for r in summary]
    shown = varying_keys(points)
    rows = [compact_row(r, shown) for r in summary]
    lines = [text_table(rows)]
    fixed = {k: v for p in map(_point, points[:1]) if p for k, v in p.items() if k not in shown}
    if fixed:
        lines.append("every point: " + " ".join(f"{k}={v}" for k, v in fixed.items()))
    full = f"{path.name} and {path.with_suffix('.md').name}"
    return "\n".join([*lines, f"(every column: {full} in {path.parent}/)"])
