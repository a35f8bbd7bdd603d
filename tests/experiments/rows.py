"""Experiment rows compared across runs: without the columns that time the machine."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

NO_DEADLINE = {"solver.deadline": None}
"""Overrides for runs compared row by row: a planning call cut short by the wall-clock
deadline on a loaded machine takes the backup, so with a deadline the rows depend on the
load."""


def timing(column: str) -> bool:
    """A wall-time column (``solve_ms_*``, ``optimizer_ms_*``): it differs run to run."""
    return column.startswith(("solve_ms", "optimizer_ms"))


def untimed(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The rows without their timing columns."""
    return [{k: v for k, v in row.items() if not timing(k)} for row in rows]


def read_csv(path: Path) -> list[dict[str, str]]:
    """A CSV file's rows, as text."""
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))
