"""Writing a run's outputs: ``result.json``, ``trajectory.csv``, ``scenario.yaml`` (the
complete scenario that ran), ``versions.json``, ``episode.npz`` (frames for ``muacp
animate``) and the figures; :mod:`muacp.records` owns the names and formats.

Everything is written into a temporary folder beside the destination and moved into place
only when complete, so a failed run leaves nothing half-written.
"""

from __future__ import annotations

import platform
import shutil
import tempfile
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from importlib import metadata
from pathlib import Path

from muacp import records
from muacp.experiments.metrics import EpisodeMetrics
from muacp.scenario import dump_scenario
from muacp.simulation.simulator import Episode
from muacp.visualization.plots import (
    plot_comparison,
    plot_detections,
    plot_profiles,
    plot_trajectories,
)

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


def check_writable(path: Path, what: str, folder: bool = False) -> None:
    """Refuse, before any work, a file or folder ``path`` that could not be written: a
    folder where a file is meant (or the reverse), a file that cannot be opened for
    writing, a folder a file cannot be made in, or (for a path that does not exist yet) a
    nearest existing ancestor that is not a writable folder.

    :param what: the option that named it, e.g. ``--json``
    :param folder: ``path`` is to be a folder
    :raises ValueError: naming ``what`` and the path
    """
    path = Path(path)
    try:
        if path.is_dir() and not folder:
            raise ValueError(f"{what}: {path} is a folder")
        if path.exists() and folder and not path.is_dir():
            raise ValueError(f"{what}: {path} is a file, not a folder")
        if path.is_dir():
            with tempfile.TemporaryFile(dir=path):
                return
        if path.exists():
            with open(path, "a"):
                return
        ancestor = path.parent
        while not ancestor.exists() and ancestor != ancestor.parent:
            ancestor = ancestor.parent
        if not ancestor.is_dir():
            raise ValueError(f"{what}: cannot write {path} ({ancestor} is not a folder)")
        with tempfile.TemporaryFile(dir=ancestor):
            return
    except OSError as exc:
        raise ValueError(f"{what}: cannot write {path} ({exc.strerror or exc})") from None


@contextmanager
def staged_dir(out_dir: Path) -> Iterator[Path]:
    """A temporary folder beside ``out_dir`` that becomes ``out_dir`` when the block ends
    without error, and is removed otherwise: outputs are never left half-written.

    :raises FileExistsError: ``out_dir`` exists and is not an empty folder
    :raises ValueError: ``out_dir`` cannot be made
    """
    out_dir = Path(out_dir)
    if out_dir.exists() and (not out_dir.is_dir() or any(out_dir.iterdir())):
        raise FileExistsError(f"--out: {out_dir} exists and is not an empty folder")
    try:
        out_dir.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}-", dir=out_dir.parent))
    except OSError as exc:
        raise ValueError(f"--out: cannot write to {out_dir} ({exc.strerror or exc})") from None
    try:
        yield tmp
        if out_dir.exists():
            out_dir.rmdir()
        tmp.chmod(0o755)  # mkdtemp makes it private; a results folder is not
        tmp.rename(out_dir)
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
