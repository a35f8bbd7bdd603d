"""A run folder on disk: the one module that knows its file names, formats and loading.

A folder written by ``muacp run`` holds

* ``result.json``: the episode's metrics (written from
  :class:`muacp.experiments.metrics.EpisodeMetrics`);
* ``scenario.yaml``: the complete scenario that ran;
* ``trajectory.csv``: one row per vehicle (fleet and traffic) and step, with the step,
  the time and units as :data:`TRAJECTORY_COLUMNS` says, the planner's outcome as text
  (``ok``, ``ok:margin``, ``backup:collision``, ``backup:solver``, ``backup:corridor``,
  ``backup:deadline``) and, at the last step, the final states (status ``final``);
* ``episode.npz``: the frames, as plain arrays (no pickles): ground truth of the fleet and of
  the plant's traffic, applied inputs, every planned horizon, every detection with its
  confidence, which V2V broadcasts arrived, the safety margin ``d_kj,t`` each planner used
  against each neighbour (eq. 21 / newmargin, as the planner computed it) and the status
  flags (``fallback``, ``soft``) of every planning call;
* ``versions.json``, optionally ``compare.json`` (metrics of the compared methods) and the
  figures.

Loading raises ``ValueError`` naming the file: a missing file, a truncated or corrupted one,
or an ``episode.npz`` written before the margins and flags were recorded (refused: run the
scenario again). Nothing read is trusted: an ``episode.npz`` is checked array header by
array header before any array is allocated (its arrays together at most
:data:`MAX_EPISODE_BYTES`, each no larger than its archive member, numbers only, no
pickled objects), its ground truth must be finite, and a JSON file may be at most
:data:`MAX_JSON_BYTES` long and nested at most :data:`MAX_JSON_DEPTH` deep.
"""

from __future__ import annotations

import csv
import json
import math
import re
import zipfile
import zlib
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from muacp.config import Scenario
from muacp.planning.interface import Outcome, PlanStatus, actuator_command
from muacp.scenario import load_scenario
from muacp.simulation.simulator import Episode

RESULT = "result.json"
SCENARIO = "scenario.yaml"
EPISODE = "episode.npz"
TRAJECTORY = "trajectory.csv"
VERSIONS = "versions.json"
COMPARE = "compare.json"

DETECTION_COLUMNS = ("step", "observer", "x", "y", "phi", "v", "length", "width", "confidence")
"""Columns of ``detections``; ``observer`` indexes ``ids``, the target is ``detection_ids``."""
MARGIN_COLUMNS = ("step", "observer", "margin")
"""Columns of ``margins`` (``margin`` in [m]); ``observer`` indexes ``ids``, the neighbour is
``margin_ids``."""
MAX_EPISODE_BYTES = 4 * 2**30
"""Most bytes the arrays of one ``episode.npz`` may hold together, read from their headers."""
MAX_JSON_BYTES = 256 * 2**20
"""Largest JSON file of a run or experiment folder [bytes]."""
MAX_JSON_DEPTH = 64
"""Deepest nesting of JSON arrays and objects read back [-]."""
RECORDED_SINCE = ("margins", "margin_ids", "fallback", "soft")
"""Arrays that older episode files lack."""

TRAJECTORY_COLUMNS = (
    "step",
    "t",
    "id",
    "kind",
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
"""Columns of ``trajectory.csv``, one row per vehicle and step ``k = 0 .. T``:

* ``step`` ``k``, ``t = k dt`` [s];
* ``id``, ``kind``: ``fleet`` (a planned vehicle) or ``traffic`` (the plant's own cars,
  human drivers included);
* the ground-truth state at ``t``: ``x``, ``y`` [m] (``y = 0`` at the road's bottom edge),
  ``phi`` [rad] (from ``+x``, counter-clockwise), ``v`` [m/s];
* for a fleet vehicle at ``k < T``, the input it applied from ``t`` to ``t + dt``: ``a``
  [m/s^2], ``delta`` [rad], the normalized actuator command ``steer`` in [-1, 1] and
  ``throttle``, ``brake`` in [0, 1], the planning call's time ``solve_ms`` [ms] and its
  ``status`` (:class:`muacp.planning.interface.PlanStatus` as text);
* empty input cells where there is none: traffic rows (status empty) and the last step
  ``k = T`` (the final state, status ``final``).
"""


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


def trajectory_rows(episode: Episode) -> list[dict[str, Any]]:
    """The rows of ``trajectory.csv`` (:data:`TRAJECTORY_COLUMNS`), step by step: the fleet
    in scenario order, then the traffic; the last step ``T`` holds the final states."""
    lim = episode.scenario.limits
    dt = episode.scenario.dt
    no_input = dict.fromkeys(TRAJECTORY_COLUMNS[8:], "")

    def state_row(step: int, vid: str, kind: str, z: np.ndarray) -> dict[str, Any]:
        x, y, phi, v = (float(c) for c in z)
        head = {"step": step, "t": round(step * dt, 6), "id": vid, "kind": kind}
        return {**head, "x": x, "y": y, "phi": phi, "v": v, **no_input}

    rows = []
    for record in episode.records:
        for v in record.vehicles:
            a, delta = (float(c) for c in v.output.control)
            steer, throttle, brake = actuator_command(a, delta, lim.a_min, lim.a_max, lim.delta_max)
            rows.append(
                state_row(record.step, v.id, "fleet", v.state)
                | {
                    "a": a,
                    "delta": delta,
                    "steer": steer,
                    "throttle": throttle,
                    "brake": brake,
                    "solve_ms": v.output.compute_time_s * 1e3,
                    "status": str(v.output.status),
                }
            )
        rows += [state_row(record.step, vid, "traffic", z) for vid, z in record.traffic]
    end = len(episode.records)
    rows += [
        state_row(end, vid, "fleet", episode.final[vid]) | {"status": "final"}
        for vid in episode.ids
    ]
    rows += [
        state_row(end, vid, "traffic", episode.final_traffic[vid]) for vid in episode.traffic_ids
    ]
    return rows


def write_trajectory(episode: Episode, path: Path) -> None:
    """Write ``trajectory.csv``."""
    with open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=TRAJECTORY_COLUMNS)
        writer.writeheader()
        writer.writerows(trajectory_rows(episode))


def finite_or_none(value: Any) -> Any:
    """A copy of ``value`` that strict JSON can hold: NaN and infinities become None,
    NumPy scalars and arrays plain Python values, tuples lists (mappings and lists are
    copied recursively)."""
    if isinstance(value, np.generic | np.ndarray):
        value = value.tolist()
    if isinstance(value, float):
        return value if np.isfinite(value) else None
    if isinstance(value, dict):
        return {k: finite_or_none(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [finite_or_none(v) for v in value]
    return value


def json_text(value: Any, indent: int | None = 2) -> str:
    """Strict JSON text of ``value`` (no ``NaN`` / ``Infinity``: written as null, see
    :func:`finite_or_none`), ending in a newline when indented."""
    text = json.dumps(finite_or_none(value), indent=indent, allow_nan=False)
    return text + "\n" if indent is not None else text


def read_csv_rows(path: Path) -> list[dict[str, str]]:
    """The rows of a CSV file with a header, as text.

    :raises ValueError: missing, unreadable, empty (no header) or ragged (a row with more
        or fewer cells than the header), naming the file and line
    """
    try:
        with open(path, newline="") as fh:
            reader = csv.reader(fh)
            header = next(reader, None)
            if not header:
                raise ValueError(f"{path}: empty (no header row)")
            rows = []
            for row in reader:
                if len(row) != len(header):
                    raise ValueError(
                        f"{path}: line {reader.line_num} has {len(row)} cells, the header "
                        f"{len(header)} (a truncated or corrupted file)"
                    )
                rows.append(dict(zip(header, row, strict=True)))
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise ValueError(f"{path}: not a readable CSV file ({exc})") from None
    return rows


class JSONRefused(ValueError):
    """JSON refused before parsing: too long or nested too deep."""


_JSON_STRING = re.compile(rb'"(?:[^"\\]|\\.)*"')


def parse_json(data: bytes | str, where: str) -> Any:
    """JSON text, refused before parsing when longer than :data:`MAX_JSON_BYTES` or nested
    deeper than :data:`MAX_JSON_DEPTH`.

    :param where: the file (and line) the message names
    :raises JSONRefused: too long or too deep
    :raises ValueError: not valid JSON
    """
    raw = data.encode() if isinstance(data, str) else data
    if len(raw) > MAX_JSON_BYTES:
        raise JSONRefused(f"{where}: larger than {MAX_JSON_BYTES} bytes, the most muacp reads")
    codes = np.frombuffer(_JSON_STRING.sub(b'""', raw), dtype=np.uint8)
    depth = np.cumsum(np.isin(codes, (91, 123)).astype(np.int64) - np.isin(codes, (93, 125)))
    if depth.size and depth.max() > MAX_JSON_DEPTH:
        raise JSONRefused(f"{where}: JSON nested deeper than {MAX_JSON_DEPTH} levels")
    try:
        return json.loads(raw)
    except (UnicodeDecodeError, json.JSONDecodeError, RecursionError) as exc:
        raise ValueError(f"{where}: not a readable JSON file ({exc})") from None


def read_json(path: Path) -> Any:
    """A JSON file of a run folder (:func:`parse_json`'s limits).

    :raises ValueError: missing, too large, too deep or not valid JSON, naming the file
    """
    try:
        with open(path, "rb") as fh:
            data = fh.read(MAX_JSON_BYTES + 1)
    except OSError as exc:
        raise ValueError(f"{path}: not a readable JSON file ({exc})") from None
    return parse_json(data, str(path))


@dataclass(frozen=True)
class RunFolder:
    """A folder written by ``muacp run``.

    :param path: the folder
    """

    path: Path

    @classmethod
    def open(cls, path: Path | str, require: tuple[str, ...] = (RESULT,)) -> RunFolder:
        """The run folder at ``path``.

        :param require: files it must hold
        :raises ValueError: a required file is missing (not a muacp run folder)
        """
        folder = cls(Path(path))
        for name in require:
            if not folder.has(name):
                raise ValueError(f"RUN_DIR: {folder.path} has no {name} (not a muacp run folder)")
        return folder

    def has(self, name: str) -> bool:
        """The folder holds file ``name``."""
        return (self.path / name).is_file()

    def result(self) -> dict[str, Any]:
        """``result.json`` as a mapping."""
        data = read_json(self.path / RESULT)
        if not isinstance(data, dict):
            raise ValueError(f"{self.path / RESULT}: not a muacp result (not a mapping)")
        return data

    def compare(self) -> list[dict[str, Any]]:
        """``compare.json``: the compared methods' results (empty when there is none)."""
        if not self.has(COMPARE):
            return []
        data = read_json(self.path / COMPARE)
        if not isinstance(data, list):
            raise ValueError(f"{self.path / COMPARE}: not a list of results")
        return data

    def versions(self) -> dict[str, str] | None:
        """``versions.json``, or None when the folder records none."""
        return read_json(self.path / VERSIONS) if self.has(VERSIONS) else None

    def scenario(self) -> Scenario:
        """The scenario that ran (``scenario.yaml``).

        :raises ValueError: missing, or invalid (naming the file and the field)
        """
        if not self.has(SCENARIO):
            raise ValueError(f"RUN_DIR: {self.path} has no {SCENARIO} (not a muacp run folder)")
        try:
            return load_scenario(self.path / SCENARIO)
        except ValueError as exc:  # ScenarioError: the field, and here the file
            raise ValueError(f"{self.path / SCENARIO}: {exc}") from None

    def frames(self) -> EpisodeFrames:
        """The frames (``episode.npz``)."""
        return load_frames(self.path / EPISODE)

    def episode(self) -> tuple[Scenario, EpisodeFrames]:
        """The scenario and the frames, checked to be of one run (the same vehicles).

        :raises ValueError: either unreadable, or they name different vehicles
        """
        scenario, frames = self.scenario(), self.frames()
        if sorted(str(i) for i in frames.ids) != sorted(v.id for v in scenario.vehicles):
            raise ValueError(
                f"RUN_DIR: {self.path / EPISODE} and {SCENARIO} name different vehicles "
                "(not written by the same run)"
            )
        return scenario, frames

    def trajectory(self) -> list[dict[str, str]]:
        """``trajectory.csv`` as text rows.

        :raises ValueError: missing, or its header is not :data:`TRAJECTORY_COLUMNS`
        """
        path = self.path / TRAJECTORY
        try:
            with open(path, newline="") as fh:
                reader = csv.DictReader(fh)
                rows = list(reader)
                header = tuple(reader.fieldnames or ())
        except (OSError, UnicodeDecodeError, csv.Error) as exc:
            raise ValueError(f"{path}: not a readable trajectory file ({exc})") from None
        if header != TRAJECTORY_COLUMNS:
            raise ValueError(f"{path}: not a muacp trajectory file (columns {header})")
        return rows
