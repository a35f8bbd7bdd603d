"""Running an experiment plan into a folder, so that stopping it loses nothing.

A plan (:class:`ExperimentPlan`, made by :mod:`muacp.experiments.studies.experiment`) is checked
whole before its folder is touched: the backend (a bad ``RAY_ADDRESS``), every scenario at
every point (:func:`scenario_digests`). Then the folder gets the manifest and journal of
:mod:`muacp.experiments.running.journal`, every finished episode is journalled as it completes,
and when the last is in, ``runs.csv``, the summary (``.csv`` and ``.md``),
``scenarios/*.yaml`` and ``versions.json`` are published. SIGINT or SIGTERM stops it at
once (:class:`ExperimentInterrupted`), an error after some episodes finished with
:class:`ExperimentFailed`; either way the finished episodes stay in the journal and
``resume=True`` runs only the others.
"""

from __future__ import annotations

import hashlib
import json
import signal
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from muacp.experiments.measures.tables import (
    TABLE1_COLUMNS,
    human_markdown,
    margins_markdown,
    margins_paired,
    margins_paired_markdown,
    summarize,
    table1_markdown,
    write_csv,
)
from muacp.experiments.running.jobs import (
    Execution,
    Job,
    Row,
    check_backend,
    run_jobs,
    stop_on_sigterm,
)
from muacp.experiments.running.journal import MANIFEST, Journal, publish, read_manifest
from muacp.experiments.running.run import check_simulator, scenario_for
from muacp.records import VERSIONS, json_text
from muacp.scenario import ScenarioError, dump_scenario
from muacp.visualization.plots import plot_collision_split, plot_margin_tradeoff


@dataclass(frozen=True)
class ExperimentPlan:
    """What an experiment runs and writes
    (:func:`muacp.experiments.studies.experiment.plan_from_definition` rebuilds it).

    :param definition: JSON fields that rebuild the plan (kept in ``experiment.json``)
    :param jobs: its episodes, in order
    :param keys: the columns one summary row is keyed by
    :param summary: stem of the summary files (``table1`` or ``summary``)
    :param title: title of the Markdown summary
    """

    definition: dict[str, Any]
    jobs: tuple[Job, ...]
    keys: tuple[str, ...]
    summary: str
    title: str


def scenario_digests(groups: Iterable[tuple[str, dict[str, Any], str]]) -> list[list[str]]:
    """Load and check every ``(scenario, overrides, simulator)`` an experiment runs, before
    it runs any: the scenario must load with its overrides, the simulator must be able to
    run it (:func:`muacp.experiments.running.run.check_simulator`), and two different scenarios at
    the same point must not share a name (summaries are keyed by it).

    :returns: per distinct group: scenario, overrides as JSON, simulator, SHA-256 of the
        complete scenario (what a resumed experiment must find unchanged)
    :raises ScenarioError: naming the scenario, the point and the field
    """
    digests: list[list[str]] = []
    seen: set[tuple[str, str, str]] = set()
    named: dict[tuple[str, str], str] = {}
    for source, overrides, sim in groups:
        point = json.dumps(overrides, sort_keys=True, default=str)
        if (source, point, sim) in seen:
            continue
        seen.add((source, point, sim))
        where = f"{source} {json.dumps(overrides, default=str)}" if overrides else source
        try:
            scenario = scenario_for(source, overrides, sim)
            check_simulator(scenario, sim)
        except ValueError as exc:
            raise ScenarioError(f"{where}: {exc}") from None
        other = named.setdefault((scenario.name, point), source)
        if other != source:
            raise ScenarioError(
                f"scenarios: {other} and {source} are both named {scenario.name!r} (summaries "
                "are keyed by the name); give them distinct names"
            )
        text = dump_scenario(scenario).encode()
        digests.append([source, point, sim, hashlib.sha256(text).hexdigest()])
    return digests


def write_provenance(folder: Path, jobs: list[Job]) -> None:
    """``versions.json`` and ``scenarios/<name>.yaml``: every distinct scenario the jobs
    ran (overrides applied, every default spelled out)."""
    from muacp.experiments.running.outputs import versions

    (folder / VERSIONS).write_text(json_text(versions()))
    (folder / "scenarios").mkdir()
    files: dict[str, str] = {}  # scenario text -> file name
    # grid values may be YAML mappings (a whole block): keyed by their JSON text
    distinct = {(j.scenario, json.dumps(j.overrides, sort_keys=True), j.sim): j for j in jobs}
    for job in distinct.values():
        scenario = scenario_for(job.scenario, dict(job.overrides), job.sim)
        text = dump_scenario(scenario)
        if text in files:
            continue
        same = sum(f == scenario.name or f.startswith(f"{scenario.name}-") for f in files.values())
        files[text] = scenario.name if same == 0 else f"{scenario.name}-{same}"
        (folder / "scenarios" / f"{files[text]}.yaml").write_text(text)


class ExperimentInterrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM stopped an experiment; every finished episode is in its journal.

    :param folder: the experiment folder (``--resume`` it)
    :param kept: finished episodes kept
    :param total: episodes of the experiment
    :param signum: the signal
    """

    def __init__(self, folder: Path, kept: int, total: int, signum: int) -> None:
        super().__init__(f"{signal.Signals(signum).name}: kept {kept} of {total} episodes")
        self.folder, self.kept, self.total, self.signum = Path(folder), kept, total, signum


class ExperimentFailed(RuntimeError):
    """An error stopped an experiment after some episodes finished; they are kept.

    :param folder: the experiment folder (``--resume`` it)
    :param kept: finished episodes kept
    :param total: episodes of the experiment
    """

    def __init__(self, message: str, folder: Path, kept: int, total: int) -> None:
        super().__init__(message)
        self.folder, self.kept, self.total = Path(folder), kept, total


def plain(value: Any) -> Any:
    """``value`` as it reads back from JSON (tuples become lists)."""
    return json.loads(json_text(value, indent=None))


def _journal(plan: ExperimentPlan, out: Path, resume: bool, digests: list) -> Journal:
    """The journal of a new experiment folder, or of the one being resumed (checked)."""
    manifest = {"definition": plan.definition, "episodes": len(plan.jobs), "scenarios": digests}
    if not resume:
        return Journal.create(out, plain(manifest), plan.jobs)
    found = read_manifest(out)
    mine = plain(plan.definition)
    for key in sorted(set(mine) | set(found["definition"])):
        if mine.get(key) != found["definition"].get(key):
            raise ValueError(
                f"--resume: {key} is {mine.get(key)!r} here but "
                f"{found['definition'].get(key)!r} in {out / MANIFEST}"
            )
    changed = [d for d in plain(digests) if d not in found.get("scenarios", [])]
    if changed:
        source, point = changed[0][0], changed[0][1]
        raise ValueError(
            f"--resume: scenario {source} {point} is not what {out} started with (its file or "
            "muacp changed); start a new experiment"
        )
    if (out / f"{plan.summary}.csv").is_file():
        raise ValueError(f"--resume: {out} is complete ({plan.summary}.csv exists)")
    return Journal.resume(out, plan.jobs)


def run_plan(
    plan: ExperimentPlan, out: Path, execution: Execution | None = None, resume: bool = False
) -> list[Row]:
    """Run an experiment into folder ``out`` and return its summary rows.

    Everything is checked before the folder is touched (the backend, every scenario at
    every point); then ``out`` gets the manifest and the journal, each finished episode
    is journalled, and when all are in, ``runs.csv``, the summary (``.csv``, ``.md``),
    ``scenarios/*.yaml`` and ``versions.json`` are written.

    :param execution: workers, backend and progress bar (default: one local process, quiet)
    :param resume: ``out`` is this plan's folder, stopped before its end: run only the
        episodes its journal lacks
    :raises ExperimentInterrupted: SIGINT or SIGTERM stopped it
    :raises ExperimentFailed: an error stopped it after episodes finished
    :raises ScenarioError | ValueError | FileExistsError: bad input, nothing written
    """
    ex = execution or Execution()
    check_backend(ex.backend)
    digests = scenario_digests((j.scenario, dict(j.overrides), j.sim) for j in plan.jobs)
    journal = _journal(plan, Path(out), resume, digests)
    total = len(plan.jobs)
    try:
        with stop_on_sigterm():
            run_jobs(
                plan.jobs,
                ex.workers,
                ex.backend,
                ex.progress,
                desc=str(plan.definition.get("name", plan.summary)),
                done=journal.rows,
                on_row=journal.append,
            )
    except KeyboardInterrupt as exc:
        journal.close(discard=not resume)
        signum = getattr(exc, "signum", signal.SIGINT)
        raise ExperimentInterrupted(out, len(journal.rows), total, signum) from None
    except Exception as exc:
        journal.close(discard=not resume)
        if not journal.rows:
            raise
        message = " ".join(str(exc).split()) or type(exc).__name__
        raise ExperimentFailed(message, out, len(journal.rows), total) from exc
    journal.close()
    rows = journal.ordered()
    summary = summarize(rows, plan.keys)
    publish(out, lambda stage: _write_outputs(plan, rows, summary, stage), f"{plan.summary}.csv")
    return summary


def _columns(rows: list[Row]) -> list[str]:
    """The columns of ``runs.csv``: a complete row's, then any others' (failed episodes
    have fewer)."""
    complete = [r for r in rows if not r.get("error")]
    columns = list((complete or rows)[0]) if rows else []
    for row in rows:
        columns += [k for k in row if k not in columns]
    return columns


def _write_outputs(plan: ExperimentPlan, rows: list[Row], summary: list[Row], folder: Path) -> None:
    write_csv(folder / "runs.csv", rows, _columns(rows))
    if plan.summary == "table1":
        write_csv(folder / "table1.csv", summary, TABLE1_COLUMNS)
        md = table1_markdown(summary, plan.title)
    elif plan.summary == "margins":
        write_csv(folder / "margins.csv", summary)
        md = margins_markdown(summary, plan.title)
        paired = margins_paired(rows)
        if paired:
            write_csv(folder / "margins_paired.csv", paired)
            md += "\n" + margins_paired_markdown(paired)
        plot_margin_tradeoff(summary, folder / "margins.png")
    elif plan.summary == "mixed":
        write_csv(folder / "mixed.csv", summary)
        md = margins_markdown(summary, plan.title, group="setting")
        md += "\n" + human_markdown(summary)
        paired = margins_paired(rows, group="setting")
        if paired:
            write_csv(folder / "mixed_paired.csv", paired)
            md += "\n" + margins_paired_markdown(paired, key="setting")
        plot_margin_tradeoff(summary, folder / "mixed.png", group="setting")
        plot_collision_split(summary, folder / "mixed_collisions.png", group="setting")
    else:
        write_csv(folder / "summary.csv", summary)
        cols = list(summary[0].keys())
        lines = [f"# {plan.title}", "", "| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
        for r in summary:
            cells = (f"{v:.4g}" if isinstance(v, float) else str(v) for v in r.values())
            lines.append("| " + " | ".join(cells) + " |")
        md = "\n".join(lines)
    (folder / f"{plan.summary}.md").write_text(md + "\n")
    write_provenance(folder, list(plan.jobs))
