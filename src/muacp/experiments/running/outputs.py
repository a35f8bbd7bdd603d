"""Writing a run's outputs: ``result.json``, ``trajectory.csv``, ``scenario.yaml`` (the
complete scenario that ran), ``versions.json``, ``episode.npz`` (frames for ``muacp
animate``) and the figures; :mod:`muacp.records` owns the names and formats.

Everything is written into a temporary folder beside the destination and moved into place
only when complete, so a failed run leaves nothing half-written.

One rule for every path a user names for output (``--out``, ``--json``): a symbolic link is
followed, and what it points to is written (the link itself is never replaced); an existing
character device (``/dev/null``) is written into, never replaced; any other path that
exists and is neither a regular file nor a folder (a FIFO, a socket, a block device) is
refused. The file system of a run's or an experiment's folder must have
:data:`MIN_FREE_BYTES` free when it starts.
"""

from __future__ import annotations

import os
import platform
import shutil
import stat
import tempfile
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from importlib import metadata
from pathlib import Path

from muacp import records
from muacp.experiments.measures.metrics import EpisodeMetrics
from muacp.experiments.running.jobs import signals_deferred, stop_on_sigterm
from muacp.scenario import dump_scenario
from muacp.simulation.simulator import Episode
from muacp.visualization.plots import (
    plot_comparison,
    plot_detections,
    plot_profiles,
    plot_trajectories,
)

MIN_FREE_BYTES = 64 * 2**20
"""Free space a run's or experiment's folder must have before it starts [bytes]."""
VERSIONED = ("muacp", "casadi", "numpy", "scipy", "shapely", "matplotlib", "highway-env", "carla")


def versions() -> dict[str, str]:
    """Python and the versions of muacp and the packages it ran with (installed ones)."""
    out = {"python": platform.python_version()}
    for name in VERSIONED:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            continue
    return out


def output_target(path: Path, what: str) -> Path:
    """Where output named ``path`` lands: ``path`` with every symbolic link followed (see
    the module docstring's rule), absolute.

    :raises ValueError: a link that loops, naming ``what``
    """
    try:
        return Path(os.path.realpath(path, strict=False))
    except (OSError, RuntimeError) as exc:
        raise ValueError(f"{what}: cannot follow {path} ({exc})") from None


def _kind(path: Path) -> str:
    """``missing``, ``file``, ``folder``, ``device`` (a character device) or ``other``."""
    try:
        mode = os.stat(path).st_mode
    except (FileNotFoundError, NotADirectoryError):
        return "missing"
    if stat.S_ISREG(mode):
        return "file"
    if stat.S_ISDIR(mode):
        return "folder"
    return "device" if stat.S_ISCHR(mode) else "other"


def check_writable(
    path: Path, what: str, folder: bool = False, free: int = 0, moved: bool = False
) -> None:
    """Refuse, before any work, a file or folder ``path`` that could not be written: a
    folder where a file is meant (or the reverse), a FIFO, socket or block device, a file
    that cannot be opened for writing, a folder a file cannot be made in, the current
    folder or one above it as a folder to be moved into place (``moved``, as
    :func:`staged_dir` does), a file system with less than ``free``
    bytes free, or (for a path that does not exist yet) a nearest existing ancestor that is
    not a writable folder. Symbolic links are followed (module docstring).

    :param what: the option that named it, e.g. ``--json``
    :param folder: ``path`` is to be a folder
    :param free: bytes the file system must have free
    :param moved: the folder is made beside and moved into place (``muacp run``)
    :raises ValueError: naming ``what`` and the path
    """
    path = Path(path)
    target = output_target(path, what)
    kind = _kind(target)
    try:
        if kind == "folder" and not folder:
            raise ValueError(f"{what}: {path} is a folder")
        if kind not in ("missing", "folder") and folder:
            raise ValueError(f"{what}: {path} is a file, not a folder")
        if kind == "other":
            raise ValueError(f"{what}: {path} is not a regular file (a FIFO, socket or disk)")
        if moved and Path.cwd().resolve().is_relative_to(target):
            raise ValueError(f"{what}: {path} is the current folder or above it; name a new one")
        if kind == "device":
            with open(target, "a"):
                return
        ancestor = target if kind == "folder" else target.parent
        while not ancestor.exists() and ancestor != ancestor.parent:
            ancestor = ancestor.parent
        if not ancestor.is_dir():
            raise ValueError(f"{what}: cannot write {path} ({ancestor} is not a folder)")
        if kind == "file":
            with open(target, "a"):
                pass
        with tempfile.TemporaryFile(dir=ancestor):
            pass
        left = shutil.disk_usage(ancestor).free
        if left < free:
            raise ValueError(
                f"{what}: {ancestor} has {left / 2**20:.0f} MiB free, "
                f"a run needs at least {free / 2**20:.0f} MiB"
            )
    except OSError as exc:
        raise ValueError(f"{what}: cannot write {path} ({exc.strerror or exc})") from None


def write_output(path: Path, text: str, what: str) -> Path:
    """Write ``text`` to the user's ``path`` by the module docstring's rule: a regular file
    (or a new one) is replaced whole, atomically, through a staged file beside the file a
    link points to; a character device is written into; anything else is refused. Return
    the path written.

    :raises ValueError: naming ``what`` and the path, e.g. a full disk or device
    """
    target = output_target(path, what)
    kind = _kind(target)
    try:
        if kind == "folder":
            raise ValueError(f"{what}: {path} is a folder")
        if kind == "other":
            raise ValueError(f"{what}: {path} is not a regular file (a FIFO, socket or disk)")
        if kind == "device":
            with open(target, "w", encoding="utf-8") as fh:
                fh.write(text)
            return target
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, staged = tempfile.mkstemp(prefix=f".{target.name}-", dir=target.parent)
        try:
            with os.fdopen(fd, "w", encoding="utf-8") as fh:
                fh.write(text)
            os.chmod(staged, target.stat().st_mode & 0o777 if kind == "file" else 0o644)
            os.replace(staged, target)
        except BaseException:
            Path(staged).unlink(missing_ok=True)
            raise
    except OSError as exc:
        raise ValueError(f"{what}: cannot write {path} ({exc.strerror or exc})") from None
    return target


@contextmanager
def staged_dir(out_dir: Path) -> Iterator[Path]:
    """A temporary folder beside ``out_dir`` that becomes ``out_dir`` when the block ends
    without error, and is removed otherwise (SIGTERM included, raised as
    :class:`~muacp.experiments.running.jobs.Terminated`): outputs are never left half-written.
    A link ``out_dir`` is followed (the folder it points to is made; the link stays).

    :raises FileExistsError: ``out_dir`` exists and is not an empty folder
    :raises ValueError: ``out_dir`` cannot be made or written (a full disk, say), naming it
    """
    shown = Path(out_dir)
    out_dir = output_target(shown, "--out")
    if out_dir.exists() and (not out_dir.is_dir() or any(out_dir.iterdir())):
        raise FileExistsError(f"--out: {shown} exists and is not an empty folder")
    try:
        out_dir.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}-", dir=out_dir.parent))
    except OSError as exc:
        raise ValueError(f"--out: cannot write to {shown} ({exc.strerror or exc})") from None
    try:
        with stop_on_sigterm():  # SIGTERM while writing: the staging folder is removed
            yield tmp
        with signals_deferred():  # and never cut while it is moved into place
            if out_dir.exists():
                out_dir.rmdir()
            tmp.chmod(0o755)  # mkdtemp makes it private; a results folder is not
            tmp.rename(out_dir)
    except OSError as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        raise ValueError(f"--out: cannot write {shown} ({exc.strerror or exc})") from None
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def write_run(
    episode: Episode,
    metrics: EpisodeMetrics,
    out_dir: Path,
    figures: bool = True,
    compare: Sequence[tuple[Episode, EpisodeMetrics]] = (),
    extra: Sequence[Callable[[Path], object]] = (),
) -> Path:
    """Write a run into ``out_dir`` (created; must not exist or be empty) and return it.

    :param compare: other runs of the same scenario (e.g. another method): their metrics go
        to ``compare.json`` and an overlay figure to ``comparison.png``
    :param extra: writers of further files, each called with the (staging) folder
    """
    with staged_dir(out_dir) as tmp:
        (tmp / records.RESULT).write_text(metrics.to_json())
        (tmp / records.SCENARIO).write_text(dump_scenario(episode.scenario))
        (tmp / records.VERSIONS).write_text(records.json_text(versions()))
        records.save_frames(records.episode_frames(episode), tmp / records.EPISODE)
        if compare:
            others = [m.as_dict() for _, m in compare]
            (tmp / records.COMPARE).write_text(records.json_text(others))
        records.write_trajectory(episode, tmp / records.TRAJECTORY)
        if figures:
            plot_trajectories(episode, tmp / "trajectories.png")
            plot_profiles(episode, tmp / "profiles.png")
            if episode.scenario.perception.model != "perfect":
                plot_detections(episode, tmp / "detections.png")
            if compare:
                plot_comparison([episode, *(e for e, _ in compare)], tmp / "comparison.png")
        for write in extra:
            write(tmp)
    return Path(out_dir)
