"""``episode.npz``: an episode's frames as plain arrays (no pickles), written from the
simulator's records and read back checked, array header by array header, before any array
is allocated (:mod:`muacp.records` describes the run folder it belongs to)."""

from __future__ import annotations

import math
import zipfile
import zlib
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from muacp.planning.interface import Outcome, PlanStatus
from muacp.simulation.simulator import Episode

DETECTION_COLUMNS = ("step", "observer", "x", "y", "phi", "v", "length", "width", "confidence")
"""Columns of ``detections``; ``observer`` indexes ``ids``, the target is ``detection_ids``."""


MARGIN_COLUMNS = ("step", "observer", "margin")
"""Columns of ``margins`` (``margin`` in [m]); ``observer`` indexes ``ids``, the neighbour is
``margin_ids``."""


MAX_EPISODE_BYTES = 4 * 2**30
"""Most bytes the arrays of one ``episode.npz`` may hold together, read from their headers."""


RECORDED_SINCE = ("margins", "margin_ids", "fallback", "soft")
"""Arrays that older episode files lack."""


@dataclass(frozen=True)
class EpisodeFrames:
    """The arrays of ``episode.npz``.

    :param ids: fleet vehicle ids ``(V,)``
    :param states: ground truth ``(T+1, V, 4)``
    :param controls: applied inputs ``(T, V, 2)``
    :param plans: planned horizons ``(T, V, N+1, 4)`` (NaN-padded)
    :param status: planner outcomes ``(T, V)``, :class:`muacp.planning.interface.Outcome`
        values
    :param fallback: ``(T, V)``: IPOPT answered for the fast path
    :param soft: ``(T, V)``: the plan relaxes a margin
    :param sizes: fleet bodies ``(V, 2)`` length, width [m]
    :param detections: ``(K, 9)`` rows of :data:`DETECTION_COLUMNS`
    :param detection_ids: the detected vehicle of each row ``(K,)``
    :param margins: ``(L, 3)`` rows of :data:`MARGIN_COLUMNS`: the margin each planner used
        against each neighbour at each step [m]
    :param margin_ids: the neighbour of each margin row ``(L,)``
    :param received: ``(T, V, V)``; ``[t, k, l]``: ``k`` got ``l``'s broadcast at step ``t``
    :param traffic_ids: the plant's traffic ``(M,)``
    :param traffic_states: ``(T+1, M, 4)``
    :param traffic_sizes: ``(M, 2)``
    :param method: the planning method
    :param plant: the simulator that ran
    """

    ids: np.ndarray
    states: np.ndarray
    controls: np.ndarray
    plans: np.ndarray
    status: np.ndarray
    fallback: np.ndarray
    soft: np.ndarray
    sizes: np.ndarray
    detections: np.ndarray
    detection_ids: np.ndarray
    margins: np.ndarray
    margin_ids: np.ndarray
    received: np.ndarray
    traffic_ids: np.ndarray
    traffic_states: np.ndarray
    traffic_sizes: np.ndarray
    method: str
    plant: str

    @property
    def steps(self) -> int:
        return int(self.controls.shape[0])

    @cached_property
    def backup(self) -> np.ndarray:
        """``(T, V)``: the backup plan was taken."""
        flags = [PlanStatus(Outcome(str(s))).backup for s in self.status.ravel()]
        return np.array(flags, dtype=bool).reshape(self.status.shape)

    def margins_at(self, step: int, observer: int) -> dict[str, float]:
        """The margins vehicle ``observer`` (an index of ``ids``) used at ``step``, by
        neighbour id [m]."""
        rows = np.flatnonzero((self.margins[:, 0] == step) & (self.margins[:, 1] == observer))
        return {str(self.margin_ids[r]): float(self.margins[r, 2]) for r in rows}


def _plans(episode: Episode) -> np.ndarray:
    """Every planned horizon ``(T, V, N+1, 4)``, NaN-padded to the longest."""
    records = episode.records
    n_plan = max((len(v.output.trajectory) for r in records for v in r.vehicles), default=1)
    plans = np.full((len(records), len(episode.ids), n_plan, 4), np.nan)
    for t, record in enumerate(records):
        for k, v in enumerate(record.vehicles):
            traj = np.asarray(v.output.trajectory, dtype=float)
            plans[t, k, : len(traj)] = traj
    return plans


def _received(episode: Episode) -> np.ndarray:
    """``(T, V, V)`` delivered broadcasts."""
    ids = list(episode.ids)
    received = np.zeros((len(episode.records), len(ids), len(ids)), dtype=bool)
    for t, record in enumerate(episode.records):
        for k, v in enumerate(record.vehicles):
            for sender in v.received:
                if sender in ids:
                    received[t, k, ids.index(sender)] = True
    return received


def _detections(episode: Episode) -> tuple[np.ndarray, np.ndarray]:
    """Rows of :data:`DETECTION_COLUMNS` and the detected ids."""
    rows, targets = [], []
    for t, record in enumerate(episode.records):
        for k, v in enumerate(record.vehicles):
            for d in v.detections:
                rows.append([t, k, *np.asarray(d.state, float), d.length, d.width, d.confidence])
                targets.append(d.id)
    table = np.array(rows, dtype=float).reshape(-1, len(DETECTION_COLUMNS))
    return table, np.array(targets, dtype=str)


def _margins(episode: Episode) -> tuple[np.ndarray, np.ndarray]:
    """Rows of :data:`MARGIN_COLUMNS` and the neighbour ids."""
    rows, targets = [], []
    for t, record in enumerate(episode.records):
        for k, v in enumerate(record.vehicles):
            for neighbour, margin in v.output.margins.items():
                rows.append([t, k, float(margin)])
                targets.append(neighbour)
    table = np.array(rows, dtype=float).reshape(-1, len(MARGIN_COLUMNS))
    return table, np.array(targets, dtype=str)


def _flags(episode: Episode, name: str) -> np.ndarray:
    """``(T, V)`` booleans: the status flag ``name`` of every planning call."""
    flags = [[bool(getattr(v.output.status, name)) for v in r.vehicles] for r in episode.records]
    return np.array(flags, dtype=bool).reshape(len(episode.records), len(episode.ids))


def episode_frames(episode: Episode) -> EpisodeFrames:
    """The frames of a finished episode."""
    sc = episode.scenario
    traffic_ids = list(episode.traffic_ids)
    detections, detection_ids = _detections(episode)
    margins, margin_ids = _margins(episode)
    status = [[str(v.output.status) for v in r.vehicles] for r in episode.records]
    return EpisodeFrames(
        ids=np.array(list(episode.ids)),
        states=episode.states(),
        controls=episode.controls(),
        plans=_plans(episode),
        status=np.array(status, dtype=str).reshape(len(episode.records), len(episode.ids)),
        fallback=_flags(episode, "fallback"),
        soft=_flags(episode, "soft"),
        sizes=np.array([[v.geometry.length, v.geometry.width] for v in sc.vehicles]),
        detections=detections,
        detection_ids=detection_ids,
        margins=margins,
        margin_ids=margin_ids,
        received=_received(episode),
        traffic_ids=np.array(traffic_ids, dtype=str),
        traffic_states=episode.traffic_states(),
        traffic_sizes=np.array(
            [
                [episode.traffic_geometry[i].length, episode.traffic_geometry[i].width]
                for i in traffic_ids
            ],
            dtype=float,
        ).reshape(-1, 2),
        method=episode.method,
        plant=episode.plant,
    )


def save_frames(frames: EpisodeFrames, path: Path) -> None:
    """Write ``episode.npz`` (compressed, no pickled objects)."""
    arrays = {k: v for k, v in frames.__dict__.items() if isinstance(v, np.ndarray)}
    np.savez_compressed(
        path, method=np.array(frames.method), plant=np.array(frames.plant), **arrays
    )


_UNREADABLE = (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile, zlib.error)
"""What reading a truncated or corrupted ``.npz`` can raise."""


def _array_header(fh: Any) -> tuple[tuple[int, ...], np.dtype]:
    """Shape and dtype from the header of a ``.npy`` stream (nothing else is read)."""
    version = np.lib.format.read_magic(fh)
    read = {
        (1, 0): np.lib.format.read_array_header_1_0,
        (2, 0): np.lib.format.read_array_header_2_0,
    }.get(version)
    if read is None:
        raise ValueError(f"array format version {version} is not one numpy writes")
    shape, _, dtype = read(fh)
    return shape, dtype


def check_npz(path: Path) -> None:
    """Refuse an ``.npz`` that is not a zip archive of plain numeric arrays whose headers
    are honest, before anything is allocated: a member that is not an ``.npy`` array, an
    array of Python objects, one whose header claims more bytes than its member holds, or
    arrays of more than :data:`MAX_EPISODE_BYTES` together.

    :raises ValueError: naming the file and what is wrong with it
    """
    try:
        if not zipfile.is_zipfile(path):
            raise ValueError(f"{path}: not an episode file (not a zip archive of arrays)")
        total = 0
        with zipfile.ZipFile(path) as archive:
            for info in archive.infolist():
                name = info.filename
                if not name.endswith(".npy"):
                    raise ValueError(f"{path}: not an episode file ({name!r} is not an array)")
                with archive.open(info) as fh:
                    shape, dtype = _array_header(fh)
                    header = fh.tell()
                if dtype.hasobject:
                    raise ValueError(
                        f"{path}: {name[:-4]} holds Python objects, not numbers "
                        "(not a muacp episode file)"
                    )
                size = math.prod(shape) * dtype.itemsize
                if size > info.file_size - header:
                    raise ValueError(
                        f"{path}: {name[:-4]} claims {size} bytes in a member of "
                        f"{info.file_size} (a corrupted episode file)"
                    )
                total += size
                if total > MAX_EPISODE_BYTES:
                    raise ValueError(
                        f"{path}: its arrays hold more than {MAX_EPISODE_BYTES} bytes, the "
                        "most muacp reads (a corrupted episode file?)"
                    )
    except ValueError:
        raise
    except _UNREADABLE as exc:
        raise ValueError(f"{path}: not a readable episode file ({exc})") from None


def load_frames(path: Path) -> EpisodeFrames:
    """Read ``episode.npz``.

    :raises ValueError: unreadable (missing, truncated, corrupted, see :func:`check_npz`),
        not a muacp episode file, or one written before margins and status flags were
        recorded; the message names the file
    """
    check_npz(path)
    try:
        with np.load(path, allow_pickle=False) as data:
            fields = {k: data[k] for k in data.files}
    except _UNREADABLE as exc:
        raise ValueError(f"{path}: not a readable episode file ({exc})") from None
    names = set(EpisodeFrames.__dataclass_fields__)
    missing = names - set(fields)
    if missing and missing <= set(RECORDED_SINCE):
        raise ValueError(
            f"{path}: an episode file from an older muacp (no {', '.join(sorted(missing))}); "
            "run the scenario again"
        )
    if missing:
        raise ValueError(f"{path}: not a muacp episode file (missing {', '.join(sorted(missing))})")
    fields["method"], fields["plant"] = str(fields["method"]), str(fields["plant"])
    frames = EpisodeFrames(**{k: fields[k] for k in names})
    _check_shapes(frames, path)
    return frames


def _check_shapes(frames: EpisodeFrames, path: Path) -> None:
    """Refuse arrays whose shapes do not fit together (a corrupted file).

    :raises ValueError: naming the file and the first array that does not fit
    """
    vehicles, steps = len(frames.ids), frames.controls.shape[0] if frames.controls.ndim else 0
    traffic = len(frames.traffic_ids)
    expected = {
        "ids": (vehicles,),
        "states": (steps + 1, vehicles, 4),
        "controls": (steps, vehicles, 2),
        "status": (steps, vehicles),
        "fallback": (steps, vehicles),
        "soft": (steps, vehicles),
        "sizes": (vehicles, 2),
        "received": (steps, vehicles, vehicles),
        "traffic_states": (steps + 1, traffic, 4),
        "traffic_sizes": (traffic, 2),
    }
    for name, shape in expected.items():
        if getattr(frames, name).shape != shape:
            raise ValueError(
                f"{path}: {name} has shape {getattr(frames, name).shape}, expected {shape} "
                "(a corrupted episode file)"
            )
    for name in ("states", "sizes", "traffic_states", "traffic_sizes"):
        values = getattr(frames, name)
        if not np.issubdtype(values.dtype, np.number) or not np.isfinite(values).all():
            raise ValueError(
                f"{path}: {name} holds values that are not finite numbers (a corrupted "
                "episode file)"
            )
    plans = frames.plans
    if plans.ndim != 4 or plans.shape[:2] != (steps, vehicles) or plans.shape[3] != 4:
        raise ValueError(f"{path}: plans has shape {plans.shape} (a corrupted episode file)")
    for table, ids, columns in (
        (frames.detections, frames.detection_ids, DETECTION_COLUMNS),
        (frames.margins, frames.margin_ids, MARGIN_COLUMNS),
    ):
        if table.ndim != 2 or table.shape[1] != len(columns) or ids.shape != (len(table),):
            raise ValueError(f"{path}: detections or margins do not fit (a corrupted episode file)")
