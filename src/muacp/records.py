"""An episode's frames on disk: ``episode.npz`` beside ``result.json``.

Everything an animation needs, as plain arrays (no pickles): ground truth of the fleet
and of the plant's traffic, applied inputs, every planned horizon, every detection with
its confidence, and which V2V broadcasts arrived. ``muacp animate`` reads it back with the
run's ``scenario.yaml``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from muacp.simulation.simulator import Episode

DETECTION_COLUMNS = ("step", "observer", "x", "y", "phi", "v", "length", "width", "confidence")
"""Columns of ``detections``; ``observer`` indexes ``ids``, the target is ``detection_ids``."""


@dataclass(frozen=True)
class EpisodeFrames:
    """The arrays of ``episode.npz``.

    :param ids: fleet vehicle ids ``(V,)``
    :param states: ground truth ``(T+1, V, 4)``
    :param controls: applied inputs ``(T, V, 2)``
    :param plans: planned horizons ``(T, V, N+1, 4)`` (NaN-padded)
    :param status: planner statuses ``(T, V)``
    :param sizes: fleet bodies ``(V, 2)`` length, width [m]
    :param detections: ``(K, 9)`` rows of :data:`DETECTION_COLUMNS`
    :param detection_ids: the detected vehicle of each row ``(K,)``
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
    sizes: np.ndarray
    detections: np.ndarray
    detection_ids: np.ndarray
    received: np.ndarray
    traffic_ids: np.ndarray
    traffic_states: np.ndarray
    traffic_sizes: np.ndarray
    method: str
    plant: str

    @property
    def steps(self) -> int:
        return int(self.controls.shape[0])


def episode_frames(episode: Episode) -> EpisodeFrames:
    """The frames of a finished episode."""
    ids = list(episode.ids)
    n_plan = max((len(v.output.trajectory) for r in episode.records for v in r.vehicles), default=1)
    plans = np.full((len(episode.records), len(ids), n_plan, 4), np.nan)
    received = np.zeros((len(episode.records), len(ids), len(ids)), dtype=bool)
    rows, targets = [], []
    for t, record in enumerate(episode.records):
        for k, v in enumerate(record.vehicles):
            traj = np.asarray(v.output.trajectory, dtype=float)
            plans[t, k, : len(traj)] = traj
            for sender in v.received:
                if sender in ids:
                    received[t, k, ids.index(sender)] = True
            for d in v.detections:
                rows.append([t, k, *np.asarray(d.state, float), d.length, d.width, d.confidence])
                targets.append(d.id)
    sc = episode.scenario
    traffic_ids = list(episode.traffic_ids)
    return EpisodeFrames(
        ids=np.array(ids),
        states=episode.states(),
        controls=episode.controls(),
        plans=plans,
        status=np.array([[str(v.output.status) for v in r.vehicles] for r in episode.records]),
        sizes=np.array([[v.geometry.length, v.geometry.width] for v in sc.vehicles]),
        detections=np.array(rows, dtype=float).reshape(-1, len(DETECTION_COLUMNS)),
        detection_ids=np.array(targets, dtype=str),
        received=received,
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


def load_frames(path: Path) -> EpisodeFrames:
    """Read ``episode.npz``.

    :raises ValueError: not a muacp episode file
    """
    try:
        with np.load(path, allow_pickle=False) as data:
            fields = {k: data[k] for k in data.files}
    except (OSError, ValueError) as exc:
        raise ValueError(f"{path}: not a readable episode file ({exc})") from None
    names = set(EpisodeFrames.__dataclass_fields__)
    missing = names - set(fields)
    if missing:
        raise ValueError(f"{path}: not a muacp episode file (missing {', '.join(sorted(missing))})")
    fields["method"], fields["plant"] = str(fields["method"]), str(fields["plant"])
    return EpisodeFrames(**{k: fields[k] for k in names})
