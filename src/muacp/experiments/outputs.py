"""Writing a run's outputs: ``result.json``, ``trajectory.csv``, ``scenario.yaml`` (the
complete scenario that ran), ``versions.json``, ``episode.npz`` (frames for ``muacp
animate``) and the figures.

Everything is written into a temporary folder beside the destination and moved into place
only when complete, so a failed run leaves nothing half-written.
"""

from __future__ import annotations

import csv
import json
import platform
import shutil
import tempfile
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from importlib import metadata
from pathlib import Path
from typing import Any

from muacp.planning.interface import actuator_command
from muacp.records import episode_frames, save_frames
from muacp.scenario import dump_scenario
from muacp.simulation.simulator import Episode
from muacp.visualization.plots import (
    plot_comparison,
    plot_detections,
    plot_profiles,
    plot_trajectories,
)

CSV_COLUMNS = (
    "t",
    "id",
    "x",
    "y",
    "phi",
    "v",
    "a",
    "delta",
    "steer",
    "throttle",
    "brake",
    "solve_ms",
    "status",
)


def trajectory_rows(episode: Episode) -> list[dict[str, Any]]:
    """One row per vehicle per step; a last row per vehicle holds the final state."""
    lim = episode.scenario.limits
    dt = episode.scenario.dt
    rows = []
    for record in episode.records:
        for v in record.vehicles:
            a, delta = (float(c) for c in v.output.control)
            steer, throttle, brake = actuator_command(a, delta, lim.a_min, lim.a_max, lim.delta_max)
            rows.append(
                {
                    "t": round(record.step * dt, 6),
                    "id": v.id,
                    "x": v.state[0],
                    "y": v.state[1],
                    "phi": v.state[2],
                    "v": v.state[3],
                    "a": a,
                    "delta": delta,
                    "steer": steer,
                    "throttle": throttle,
                    "brake": brake,
                    "solve_ms": v.output.compute_time_s * 1e3,
                    "status": str(v.output.status),
                }
            )
    t_end = round(len(episode.records) * dt, 6)
    for vid in episode.ids:
        z = episode.final[vid]
        rows.append(
            {
                "t": t_end,
                "id": vid,
                "x": z[0],
                "y": z[1],
                "phi": z[2],
                "v": z[3],
                "a": "",
                "delta": "",
                "steer": "",
                "throttle": "",
                "brake": "",
                "solve_ms": "",
                "status": "final",
            }
        )
    return rows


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


@contextmanager
def staged_dir(out_dir: Path) -> Iterator[Path]:
    """A temporary folder beside ``out_dir`` that becomes ``out_dir`` when the block ends
    without error, and is removed otherwise: outputs are never left half-written.

    :raises FileExistsError: ``out_dir`` exists and is not an empty folder
    """
    out_dir = Path(out_dir)
    if out_dir.exists() and (not out_dir.is_dir() or any(out_dir.iterdir())):
        raise FileExistsError(f"--out: {out_dir} exists and is not an empty folder")
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}-", dir=out_dir.parent))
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
    metrics: dict[str, Any],
    out_dir: Path,
    figures: bool = True,
    compare: Sequence[tuple[Episode, dict[str, Any]]] = (),
    extra: Sequence[Callable[[Path], object]] = (),
) -> Path:
    """Write a run into ``out_dir`` (created; must not exist or be empty) and return it.

    :param compare: other runs of the same scenario (e.g. another method): their metrics go
        to ``compare.json`` and an overlay figure to ``comparison.png``
    :param extra: writers of further files, each called with the (staging) folder
    """
    with staged_dir(out_dir) as tmp:
        (tmp / "result.json").write_text(json.dumps(metrics, indent=2) + "\n")
        (tmp / "scenario.yaml").write_text(dump_scenario(episode.scenario))
        (tmp / "versions.json").write_text(json.dumps(versions(), indent=2) + "\n")
        save_frames(episode_frames(episode), tmp / "episode.npz")
        if compare:
            others = [m for _, m in compare]
            (tmp / "compare.json").write_text(json.dumps(others, indent=2) + "\n")
        with open(tmp / "trajectory.csv", "w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=CSV_COLUMNS)
            writer.writeheader()
            writer.writerows(trajectory_rows(episode))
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
