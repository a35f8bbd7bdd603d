"""A run folder on disk: the one module that knows its file names, formats and loading.

A folder written by ``muacp run`` holds

* ``result.json``: the episode's metrics (written from
  :class:`muacp.experiments.measures.metrics.EpisodeMetrics`);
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
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from muacp.config import Scenario
from muacp.records.frames import DETECTION_COLUMNS as DETECTION_COLUMNS
from muacp.records.frames import MARGIN_COLUMNS as MARGIN_COLUMNS
from muacp.records.frames import MAX_EPISODE_BYTES as MAX_EPISODE_BYTES
from muacp.records.frames import RECORDED_SINCE as RECORDED_SINCE
from muacp.records.frames import (
    EpisodeFrames,
    load_frames,
)
from muacp.records.frames import check_npz as check_npz
from muacp.records.frames import episode_frames as episode_frames
from muacp.records.frames import save_frames as save_frames
from muacp.records.text_files import MAX_JSON_BYTES as MAX_JSON_BYTES
from muacp.records.text_files import MAX_JSON_DEPTH as MAX_JSON_DEPTH
from muacp.records.text_files import JSONRefused as JSONRefused
from muacp.records.text_files import finite_or_none as finite_or_none
from muacp.records.text_files import json_text as json_text
from muacp.records.text_files import parse_json as parse_json
from muacp.records.text_files import read_csv_rows as read_csv_rows
from muacp.records.text_files import read_json
from muacp.records.trajectory import TRAJECTORY_COLUMNS
from muacp.records.trajectory import trajectory_rows as trajectory_rows
from muacp.records.trajectory import write_trajectory as write_trajectory
from muacp.scenario import load_scenario

RESULT = "result.json"
SCENARIO = "scenario.yaml"
EPISODE = "episode.npz"
TRAJECTORY = "trajectory.csv"
VERSIONS = "versions.json"
COMPARE = "compare.json"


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
