"""``muacp report DIR``: one self-contained HTML page for a run or an experiment folder.

The page embeds the figures and animations muacp writes (:data:`FIGURES`, the margin
trade-off's ``margins.png``, the mixed-traffic experiment's ``mixed.png`` and
``mixed_collisions.png``) as ``data:`` URIs and inlines its tables and text, so it opens
from disk with no server and no other file: a run folder (``result.json``) gives its
metrics, per-vehicle table and figures; an experiment folder (``runs.csv`` with
``table1.csv``, ``margins.csv`` or ``summary.csv``) gives Table I, the margin trade-off
(figure and table) or the sweep summary, and the per-run table. Both end with the
scenario(s) and the package versions used, and a footer naming the command that wrote it.
A run folder is read through :class:`muacp.records.RunFolder`. The page never scrolls
sideways: a table wider than it scrolls inside its own box, long words wrap.

Nothing else of the folder is embedded: a figure is embedded only when it is a regular file
of the folder (not a symbolic link), at most :data:`MAX_FIGURE_BYTES` long and starts as a
PNG or GIF does; one that is not is named on the page as not embedded, and why.
"""

from __future__ import annotations

import base64
import contextlib
import html
import os
import stat
import time
from pathlib import Path
from typing import Any

from muacp.experiments.running.journal import MANIFEST
from muacp.records import COMPARE, RESULT, SCENARIO, VERSIONS, RunFolder, read_csv_rows

IMAGE_TYPES = {".png": "image/png", ".gif": "image/gif"}
MAGIC = {".png": (b"\x89PNG\r\n\x1a\n",), ".gif": (b"GIF87a", b"GIF89a")}
"""How a PNG and a GIF file start."""
FIGURES = (
    "trajectories.png",
    "profiles.png",
    "detections.png",
    "comparison.png",
    "animation.gif",
    "highway.gif",
)
"""The figures ``muacp run`` (with ``--animate``, ``--gif``) and ``muacp animate`` write
into a run folder, in the page's order."""
MAX_FIGURE_BYTES = 64 * 2**20
"""Largest figure embedded [bytes]."""
RUN_FIELDS = (
    "scenario",
    "method",
    "sim",
    "seed",
    "success",
    "failure_reasons",
    "collision",
    "navigation_time",
    "navigation_covered",
    "formation_time",
    "final_min_headway",
    "min_gap",
    "min_gap_traffic",
    "line_crossings",
    "road_departures",
    "avg_velocity",
    "avg_heading",
    "rms_heading_rate",
    "rms_jerk",
    "solver_failures",
    "backup_activations",
    "steps",
    "dt",
)
STYLE = """
body { font-family: sans-serif; margin: 2em auto; max-width: 1100px; color: #222; }
table { border-collapse: collapse; margin: 0.5em 0 1.5em; font-size: 0.85em; }
th, td { border: 1px solid #bbb; padding: 0.25em 0.6em; text-align: right; }
th { background: #eee; } td:first-child, th:first-child { text-align: left; }
th, td { white-space: nowrap; }
.wide { max-width: 100%; overflow-x: auto; }
h1, h2, h3, p, code { overflow-wrap: anywhere; }
.scroll { max-height: 28em; overflow: auto; }
footer { margin-top: 3em; color: #666; font-size: 0.85em; }
img { max-width: 100%; border: 1px solid #ddd; margin: 0.3em 0; }
pre { background: #f6f6f6; padding: 0.8em; overflow: auto; font-size: 0.8em; }
"""


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, dict):
        return ", ".join(f"{k} {_fmt(v)}" for k, v in value.items())
    if isinstance(value, list | tuple):  # failure reasons, as runs.csv writes them
        return "+".join(_fmt(v) for v in value)
    if value is None:
        return "-"
    return str(value)


def html_table(rows: list[dict[str, Any]], columns: list[str] | None = None) -> str:
    """An HTML table of ``rows`` (every value escaped), in a box that scrolls sideways when
    the table is wider than the page (the page itself never does)."""
    if not rows:
        return "<p>(no rows)</p>"
    cols = columns or list(rows[0])
    head = "".join(f"<th>{html.escape(c)}</th>" for c in cols)
    body = "".join(
        "<tr>" + "".join(f"<td>{html.escape(_fmt(r.get(c)))}</td>" for c in cols) + "</tr>"
        for r in rows
    )
    table = f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"
    return f'<div class="wide">{table}</div>'


def _csv_rows(path: Path) -> list[dict[str, Any]]:
    """A CSV file's rows, numbers converted (:func:`muacp.records.read_csv_rows` refuses
    empty and ragged files)."""
    rows: list[dict[str, Any]] = list(read_csv_rows(path))
    for row in rows:
        for k, v in row.items():
            with contextlib.suppress(TypeError, ValueError):
                row[k] = float(v) if any(c in v for c in ".eE") else int(v)
    return rows


def _refusal(path: Path) -> str | None:
    """Why the figure ``path`` is not embedded, or None (see the module docstring)."""
    try:
        info = os.lstat(path)
        if stat.S_ISLNK(info.st_mode):
            return "a symbolic link"
        if not stat.S_ISREG(info.st_mode):
            return "not a regular file"
        if info.st_size > MAX_FIGURE_BYTES:
            return f"larger than {MAX_FIGURE_BYTES // 2**20} MiB"
        with open(path, "rb") as fh:
            head = fh.read(8)
    except OSError as exc:
        return f"unreadable ({exc.strerror or exc})"
    if not head.startswith(MAGIC[path.suffix.lower()]):
        return f"not a {path.suffix[1:].upper()} file"
    return None


def embedded_image(path: Path) -> str:
    """An ``<img>`` whose source is the file itself, base64-encoded; a line saying why not
    when it is refused (module docstring)."""
    why = _refusal(path)
    if why is not None:
        return f"<p>{html.escape(path.name)} not embedded: {why}.</p>"
    with open(path, "rb") as fh:
        data = base64.b64encode(fh.read(MAX_FIGURE_BYTES + 1)).decode("ascii")
    mime = IMAGE_TYPES[path.suffix.lower()]
    return f'<img alt="{html.escape(path.name)}" src="data:{mime};base64,{data}">'


def _figures(folder: Path) -> str:
    paths = [folder / name for name in FIGURES if os.path.lexists(folder / name)]
    if not paths:
        return ""
    parts = ["<h2>Figures</h2>"]
    for p in paths:
        parts += [f"<h3>{html.escape(p.name)}</h3>", embedded_image(p)]
    return "\n".join(parts)


def _provenance(folder: Path) -> str:
    parts = []
    run = RunFolder(folder)
    scenarios = [folder / SCENARIO] if run.has(SCENARIO) else []
    if (folder / "scenarios").is_dir():
        scenarios += sorted((folder / "scenarios").glob("*.yaml"))
    for path in scenarios:
        label = "the scenario that ran" if path.name == SCENARIO else path.stem
        parts += [
            f"<h2>Scenario: {html.escape(label)}</h2>",
            f"<pre>{html.escape(_text(path))}</pre>",
        ]
    found, label = run.versions(), "Versions used"
    if found is not None and not isinstance(found, dict):
        raise ValueError(f"{folder / VERSIONS}: not a muacp versions file (not a mapping)")
    if found is None:
        from muacp.experiments.running.outputs import versions

        found, label = versions(), "Versions (at report time; the folder records none)"
    parts += [f"<h2>{label}</h2>", html_table([found])]
    return "\n".join(parts)


def _text(path: Path) -> str:
    """A text file of the folder.

    :raises ValueError: unreadable, naming the file
    """
    try:
        return path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path}: not a readable text file ({exc})") from None


def _mapping(value: Any, path: Path, key: str) -> dict[str, Any]:
    """``value`` (the entry ``key`` of the JSON file ``path``) when it is a mapping.

    :raises ValueError: it is not, naming the file and key
    """
    if not isinstance(value, dict):
        raise ValueError(f"{path}: {key} is not a mapping (a corrupted muacp result)")
    return value


def _run_body(run: RunFolder) -> tuple[str, str]:
    result = run.result()
    path = run.path / RESULT
    times = _mapping(result.get("solve_time_ms", {}), path, "solve_time_ms")
    events = _mapping(result.get("plant_events") or {}, path, "plant_events")
    vehicles = result.get("vehicles", [])
    if not isinstance(vehicles, list):
        raise ValueError(f"{path}: vehicles is not a list (a corrupted muacp result)")
    for k, entry in enumerate(vehicles):
        _mapping(entry, path, f"vehicles[{k}]")
    if not isinstance(result.get("failure_reasons") or [], list):
        raise ValueError(f"{path}: failure_reasons is not a list (a corrupted muacp result)")
    reasons = ", ".join(str(r) for r in result.get("failure_reasons") or ())
    verdict = "SUCCESS" if result.get("success") else "FAILURE"
    if reasons and not result.get("success"):
        verdict += f" ({reasons})"
    title = f"{result.get('scenario')} [{result.get('method')}]: {verdict}"
    parts = [
        "<h2>Result</h2>",
        html_table([{k: result.get(k) for k in RUN_FIELDS if k in result}]),
        "<h2>Solve time [ms]</h2>",
        html_table([times]),
    ]
    if events:
        parts += ["<h2>Simulator events</h2>", html_table([events])]
    if vehicles:
        parts += ["<h2>Vehicles</h2>", html_table(vehicles)]
    others = run.compare()
    for k, other in enumerate(others):
        _mapping(other, run.path / COMPARE, f"entry {k}")
    if others:
        parts += [
            "<h2>Compared methods</h2>",
            html_table([{k: o.get(k) for k in RUN_FIELDS if k in o} for o in others]),
        ]
    return title, "\n".join(parts)


def _experiment_body(folder: Path) -> tuple[str, str]:
    parts = []
    if (folder / "table1.csv").is_file():
        title = "Table I"
        md = folder / "table1.md"
        if md.is_file():
            lines = _text(md).splitlines()
            if not lines or not lines[0].strip():
                raise ValueError(f"{md}: empty or no title line (a truncated muacp table)")
            title = lines[0].lstrip("# ").strip() or title
        parts += ["<h2>Table I</h2>", html_table(_csv_rows(folder / "table1.csv"))]
    elif (folder / "margins.csv").is_file():
        title = f"Margins {folder.name}"
        parts += ["<h2>Margin trade-off</h2>"]
        if os.path.lexists(folder / "margins.png"):
            parts.append(embedded_image(folder / "margins.png"))
        parts.append(html_table(_csv_rows(folder / "margins.csv")))
        if (folder / "margins_paired.csv").is_file():
            parts += [
                "<h2>Each arm against the reference arm, seed by seed</h2>",
                html_table(_csv_rows(folder / "margins_paired.csv")),
            ]
    elif (folder / "mixed.csv").is_file():
        title = f"Mixed traffic {folder.name}"
        parts += ["<h2>Mixed traffic: margins among human drivers</h2>"]
        for figure in ("mixed.png", "mixed_collisions.png"):
            if os.path.lexists(folder / figure):
                parts.append(embedded_image(folder / figure))
        parts.append(html_table(_csv_rows(folder / "mixed.csv")))
        if (folder / "mixed_paired.csv").is_file():
            parts += [
                "<h2>Each arm against the reference arm, seed by seed</h2>",
                html_table(_csv_rows(folder / "mixed_paired.csv")),
            ]
    else:
        title = f"Experiment {folder.name}"
        if (folder / "summary.csv").is_file():
            parts += ["<h2>Summary</h2>", html_table(_csv_rows(folder / "summary.csv"))]
    runs = _csv_rows(folder / "runs.csv")
    parts += [f"<h2>Runs ({len(runs)})</h2>", f'<div class="scroll">{html_table(runs)}</div>']
    return title, "\n".join(parts)


def build_report(folder: Path, writer: str = "muacp report") -> str:
    """The HTML page of a run or experiment folder.

    :param writer: the command that writes it, named in the page's footer

    :raises ValueError: the folder is neither
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise ValueError(f"DIR: no folder {str(folder)!r}")
    if RunFolder(folder).has(RESULT):
        title, body = _run_body(RunFolder(folder))
    elif (folder / "runs.csv").is_file():
        title, body = _experiment_body(folder)
    elif (folder / MANIFEST).is_file():
        raise ValueError(
            f"DIR: {folder} is an experiment that has not finished (no runs.csv yet); "
            f"finish it with: muacp experiment --resume {folder}"
        )
    else:
        raise ValueError(
            f"DIR: {folder} is not a muacp run (result.json) or experiment (runs.csv) folder"
        )
    stamp = time.strftime("%Y-%m-%d %H:%M:%S")
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        f"<title>{html.escape(title)}</title><style>{STYLE}</style></head><body>\n"
        f"<h1>{html.escape(title)}</h1>\n"
        f"<p>Folder <code>{html.escape(str(folder))}</code></p>\n"
        f"{body}\n{_figures(folder)}\n{_provenance(folder)}\n"
        f"<footer>Written {stamp} by <code>{html.escape(writer)}</code>.</footer>\n"
        "</body></html>\n"
    )


def write_report(folder: Path, writer: str = "muacp report") -> Path:
    """Write ``report.html`` into ``folder`` (atomically) and return its path.

    :param writer: the command that writes it (``muacp run --report`` names itself)

    :raises ValueError: not a run or experiment folder, a corrupted file in it (named), or
        a folder that cannot be written
    """
    page = build_report(folder, writer)
    target = Path(folder) / "report.html"
    tmp = target.with_name(".report.html.tmp")
    try:
        tmp.write_text(page, encoding="utf-8")
        tmp.replace(target)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise ValueError(f"DIR: cannot write {target} ({exc.strerror or exc})") from None
    return target
