"""Helpers the ``muacp`` subcommands share: output folders, progress, numbers in
summaries, workers and overrides."""

from __future__ import annotations

import argparse
import logging
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

from muacp.errors import ScenarioError

if TYPE_CHECKING:
    pass


log = logging.getLogger(__name__)


def _default_out(name: str) -> Path:
    stamp = time.strftime("%Y%m%d-%H%M%S")
    out = Path("runs") / f"{name}-{stamp}"
    n = 1
    while out.exists():
        n += 1
        out = Path("runs") / f"{name}-{stamp}-{n}"
    return out


def _show_progress(args: argparse.Namespace) -> bool:
    return not args.quiet and (args.progress or sys.stderr.isatty())


def _num(value: float | None, unit: str, digits: int = 2) -> str:
    """``value`` with its unit, or ``n/a`` when it is None."""
    return "n/a" if value is None else f"{value:.{digits}f}{unit}"


def _when(time_s: float | None) -> str:
    """A time [s], or ``never``."""
    return "never" if time_s is None else f"{time_s:.2f} s"


def _workers(args: argparse.Namespace) -> int:
    """``--jobs``, capped at the CPU count unless ``--force-jobs`` (said on stderr)."""
    from muacp.experiments.running.jobs import cpu_count

    cpus = cpu_count()
    if args.jobs > cpus and not args.force_jobs:
        print(
            f"muacp: --jobs {args.jobs} is more than the {cpus} CPUs here; using {cpus} "
            "(--force-jobs to insist)",
            file=sys.stderr,
        )
        return cpus
    return args.jobs


def _unique_overrides(texts: list[str]) -> dict[str, Any]:
    """The ``--set KEY=VALUE`` overrides by key.

    :raises ScenarioError: a bad one, or a key given twice
    """
    from muacp.scenario import parse_override

    overrides: dict[str, Any] = {}
    for text in texts:
        key, value = parse_override(text)
        if key in overrides:
            raise ScenarioError(f"--set {key}: given twice")
        overrides[key] = value
    return overrides


def _scenario_names(text: str) -> tuple[str, ...]:
    from muacp.scenario import bundled_names

    names = tuple(n.strip() for n in text.split(","))
    known = set(bundled_names())
    for name in names:
        if name not in known:
            raise ScenarioError(f"--episodes: no bundled scenario {name!r}")
    return names


def _write_bench_json(path: Path | None, value: Any, what: str = "--json") -> None:
    from muacp.experiments.running.outputs import write_output
    from muacp.records import json_text

    if path is None:
        return
    write_output(path, json_text(value), what)  # strict JSON: a NaN is written as null
    print(f"wrote {path}")
