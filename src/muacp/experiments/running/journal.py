"""An experiment folder while it runs: nothing finished is lost, an interrupted one resumes.

Before the first episode starts, the folder gets ``experiment.json`` (the manifest: what
rebuilds the experiment's jobs, and a SHA-256 of every distinct scenario it runs, overrides
applied and every default spelled out) and an empty ``runs.jsonl`` (the journal). Every
episode, as it completes, appends one line to the journal: the job's index, its identity
(scenario, point, method, run, seed) and its row, in strict JSON (NaN written as null), with
SIGINT and SIGTERM held back while the line is written and synced. A stopped experiment (a
signal, an error) keeps both files; resuming rebuilds the jobs, refuses a folder whose
journal does not belong to them, skips the jobs in the journal and runs the rest. The
tables are always computed from the rows as the journal holds them, so an interrupted and
resumed experiment gives the tables an uninterrupted one gives. When the last episode is
in, the tables are written into a staging folder inside and moved into place one by one,
the summary last (its presence marks a complete experiment).
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import IO, Any

from muacp.experiments.running.jobs import Job, Row, signals_deferred
from muacp.records import JSONRefused, json_text, parse_json, read_json

try:
    import fcntl
except ImportError:  # Windows: no lock, one process per folder is the user's business
    fcntl = None

MANIFEST = "experiment.json"
JOURNAL = "runs.jsonl"


def job_key(job: Job) -> list[Any]:
    """What identifies a job across runs of the program: scenario, overrides (the grid
    point and any ``--set``), method, run and seed."""
    overrides = json_text([list(kv) for kv in job.overrides], indent=None)
    return [job.scenario, overrides, job.method, job.run, job.seed]


def _cannot_write(folder: Path, exc: OSError) -> ValueError:
    return ValueError(f"--out: cannot write to {folder} ({exc.strerror or exc})")


def read_manifest(folder: Path) -> dict[str, Any]:
    """``experiment.json`` of an experiment folder.

    :raises ValueError: no such folder or file, or not a manifest, naming it
    """
    path = Path(folder) / MANIFEST
    if not path.is_file():
        raise ValueError(f"--resume: {folder} has no {MANIFEST} (not a muacp experiment folder)")
    data = read_json(path)
    if not isinstance(data, dict) or not isinstance(data.get("definition"), dict):
        raise ValueError(f"{path}: not a muacp experiment manifest")
    return data


class Journal:
    """The journal of an experiment folder: the rows of its finished episodes, by job index.

    :param folder: the experiment folder
    :param jobs: the experiment's jobs
    :param rows: finished rows, by job index
    """

    def __init__(self, folder: Path, jobs: Sequence[Job], rows: dict[int, Row]) -> None:
        self.folder = Path(folder)
        self.jobs = list(jobs)
        self.rows = rows
        self.made = False  # the folder was created for this journal
        self._keys = {job.index: job_key(job) for job in self.jobs}
        self._fh: IO[str] | None = None

    @property
    def path(self) -> Path:
        return self.folder / JOURNAL

    @classmethod
    def create(cls, folder: Path, manifest: dict[str, Any], jobs: Sequence[Job]) -> Journal:
        """Start an experiment folder: ``folder`` (created, or an empty folder) gets the
        manifest and an empty journal.

        :raises FileExistsError: ``folder`` exists and is not an empty folder
        :raises ValueError: ``folder`` cannot be written
        """
        folder = Path(folder)
        if folder.exists() and (not folder.is_dir() or any(folder.iterdir())):
            raise FileExistsError(f"--out: {folder} exists and is not an empty folder")
        made = not folder.exists()
        try:
            folder.mkdir(parents=True, exist_ok=True)
            (folder / MANIFEST).write_text(json_text(manifest))
            (folder / JOURNAL).touch()
        except OSError as exc:
            if made:
                shutil.rmtree(folder, ignore_errors=True)
            raise _cannot_write(folder, exc) from None
        journal = cls(folder, jobs, {})
        journal.made = made
        journal._open()
        return journal

    @classmethod
    def resume(cls, folder: Path, jobs: Sequence[Job]) -> Journal:
        """The journal of a started experiment folder, its rows read back.

        A last line cut short (the process was killed while writing it) is dropped.

        :raises ValueError: a line that is not JSON or not one of ``jobs``, naming the
            file and line
        """
        journal = cls(folder, jobs, {})
        path = journal.path
        try:
            data = path.read_bytes() if path.exists() else b""
        except OSError as exc:
            raise ValueError(f"{path}: not a readable journal ({exc})") from None
        good = 0  # bytes of complete lines
        lines = data.split(b"\n")
        for number, line in enumerate(lines, 1):
            last = number == len(lines)
            if line.strip():
                try:
                    entry = parse_json(line, f"{path}: line {number}")
                except JSONRefused:
                    raise
                except ValueError:
                    if last:  # cut short while being written: that episode runs again
                        break
                    raise ValueError(
                        f"{path}: line {number} is not JSON (a corrupted journal)"
                    ) from None
                journal._take(entry, path, number)
            good += len(line) + (0 if last else 1)
        journal._open(truncate_to=good if good < len(data) else None)
        return journal

    def _take(self, entry: Any, path: Path, number: int) -> None:
        """Check a journal line against the jobs and keep its row."""
        index = entry.get("index") if isinstance(entry, dict) else None
        if (
            not isinstance(index, int)
            or not isinstance(entry.get("row"), dict)
            or self._keys.get(index) != entry.get("key")
        ):
            raise ValueError(
                f"{path}: line {number} is not an episode of this experiment (the folder "
                "belongs to another experiment, or its journal is corrupted)"
            )
        self.rows.setdefault(index, entry["row"])

    def _open(self, truncate_to: int | None = None) -> None:
        try:
            if truncate_to is not None:
                with open(self.path, "r+") as fh:
                    fh.truncate(truncate_to)
            self._fh = open(self.path, "a")  # noqa: SIM115 - closed by close()
        except OSError as exc:
            raise _cannot_write(self.folder, exc) from None
        if fcntl is not None:
            try:
                fcntl.flock(self._fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                self.close()
                raise ValueError(
                    f"--resume: {self.folder} is in use by another muacp process"
                ) from None

    def append(self, job: Job, row: Row) -> None:
        """Record a finished episode (one line, synced to disk, not to be cut by a signal)
        and keep its row as the journal holds it."""
        line = json_text({"index": job.index, "key": job_key(job), "row": row}, indent=None)
        kept = json.loads(line)["row"]
        if self._fh is None:
            raise ValueError(f"{self.path}: the journal is closed")
        with signals_deferred():  # a signal now is delivered after the line and the row
            self._fh.write(line + "\n")
            self._fh.flush()
            os.fsync(self._fh.fileno())
            self.rows[job.index] = kept

    def ordered(self) -> list[Row]:
        """Every row, in job order (all jobs must be finished)."""
        return [self.rows[job.index] for job in self.jobs]

    def close(self, discard: bool = False) -> None:
        """Close the journal; with ``discard`` and no episode finished, remove the manifest,
        the journal and the folder if it was created for them (nothing worth keeping)."""
        if self._fh is not None:
            self._fh.close()
            self._fh = None
        if discard and not self.rows:
            for name in (JOURNAL, MANIFEST):
                (self.folder / name).unlink(missing_ok=True)
            if self.made:
                shutil.rmtree(self.folder, ignore_errors=True)


def publish(folder: Path, write: Callable[[Path], None], last: str) -> None:
    """Write the final outputs: ``write`` fills a staging folder inside ``folder``, whose
    entries are then moved into ``folder``, ``last`` at the end; a failure leaves none of
    them."""
    folder = Path(folder)
    stage = Path(tempfile.mkdtemp(prefix=".final-", dir=folder))
    try:
        write(stage)
        with signals_deferred():
            entries = sorted(stage.iterdir(), key=lambda p: p.name == last)
            for entry in entries:
                target = folder / entry.name
                if target.is_dir():  # left by a publication that stopped half-way
                    shutil.rmtree(target)
                entry.replace(target)
    finally:
        shutil.rmtree(stage, ignore_errors=True)
