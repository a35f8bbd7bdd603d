"""Criticality measures of a run by CommonRoad-CriMe (optional extra ``muacp[commonroad]``).

The episode becomes a CommonRoad scenario with every vehicle as a dynamic obstacle
(:func:`muacp.adapters.commonroad.commonroad_scenario`); for each tested vehicle as CriMe's
ego, every measure is evaluated against every other vehicle at every time step (CriMe's own
``compute_criticality``: the most critical other vehicle of the step), and the minimum over
the episode is kept:

* ``ttc``: time to collision [s] with a constant-acceleration model of both vehicles along
  the lane (CriMe ``TTC``); ``inf`` when no vehicle ahead in its lane closes in;
* ``thw``: time headway [s], the time until the ego's front reaches where the rear of the
  vehicle ahead in its lanelet is now, on the ego's recorded trajectory, in whole steps
  (CriMe ``THW``); ``inf`` when none; not measured in the last seconds of an episode, where
  the recording ends before the ego gets there;
* ``dce``: distance of closest encounter [m], the least distance between the ego's and any
  other vehicle's rectangle over the rest of the episode (CriMe ``DCE``; its value at the
  first step is the episode's minimum, except that CriMe 0.4.5's loop stops one step
  before the last: it counts the ego's predicted states from step 0, not from 1).

They cost several times the run itself (they grow with steps x tested vehicles x other
vehicles), so ``muacp run`` computes them only when asked (``--criticality``, which needs
commonroad-crime). ``result.json`` then gets them as ``criticality`` ``{vehicle: {ttc, thw,
dce}}`` (``inf`` written as null: no such encounter); ``criticality_computed`` says whether
they were computed (:func:`criticality_writer`). Should CriMe raise for a vehicle (it is
third-party code on an optional path), that vehicle's measures are null and a warning is
logged: the run keeps its outputs.
"""

from __future__ import annotations

import json
import logging
import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from muacp.config import Scenario
from muacp.records import RESULT, EpisodeFrames, RunFolder, json_text

MEASURES = ("ttc", "thw", "dce")
"""The measures in ``result.json``, each the minimum over the episode."""

log = logging.getLogger(__name__)


def available() -> bool:
    """commonroad-crime (and with it commonroad-io) can be imported."""
    try:
        import commonroad_crime  # noqa: F401
    except ImportError:
        return False
    return True


def _minimum(values: list[Any]) -> float | None:
    """The least finite value, ``inf`` when every value is infinite, None when none is a
    number (CriMe's NaN: not evaluable)."""
    numbers = [float(v) for v in values if v is not None and not math.isnan(float(v))]
    return min(numbers) if numbers else None


def _episode_minimum(measure: Any, others: list[int], steps: range) -> float | None:
    """The least value of a CriMe ``measure`` against any of ``others`` (obstacle ids) at
    any of ``steps``; other vehicle by other vehicle (CriMe copies the other vehicle each
    time it changes, so its own ``compute_criticality``, all others step by step, copies at
    every call)."""
    values = [
        measure.compute(other, t, verbose=False)
        for other in others
        for t in steps
        if measure.ego_vehicle.state_at_time(t) is not None
    ]
    return _minimum(values)


def criticality_of(scenario: Scenario, frames: EpisodeFrames) -> dict[str, dict[str, Any]]:
    """The criticality measures (module docstring) of each tested vehicle of an episode.

    :raises ValueError: commonroad-crime is not installed
    """
    if not available():
        raise ValueError(
            "criticality: needs commonroad-crime; install it with: pip install 'muacp[commonroad]'"
        )
    from commonroad_crime.data_structure.configuration import CriMeConfiguration
    from commonroad_crime.measure import DCE, THW, TTC

    from muacp.adapters.commonroad import commonroad_scenario, episode_tracks

    started = time.perf_counter()
    sc = scenario
    cr, ids = commonroad_scenario(sc, episode_tracks(sc, frames), fv_as_obstacles=True)
    cr.assign_obstacles_to_lanelets()  # CriMe's curvilinear frame starts from the ego's lanelet
    quiet = logging.getLogger("commonroad_crime")
    level, quiet.level = quiet.level, logging.ERROR  # CriMe logs a warning per projection
    try:
        out = {}
        steps = range(int(frames.states.shape[0]))
        for vid in sc.tested_ids():
            config = CriMeConfiguration()
            config.update(ego_id=ids[vid], sce=cr)
            others = [i for other, i in ids.items() if other != vid]
            try:
                out[vid] = {
                    "ttc": _episode_minimum(TTC(config), others, steps),
                    "thw": _episode_minimum(THW(config), others, steps),
                    "dce": _episode_minimum(DCE(config), others, range(1)),
                }
            except Exception as exc:  # an optional measure never costs the run its outputs
                log.warning("criticality of %s: CommonRoad-CriMe failed (%r)", vid, exc)
                out[vid] = dict.fromkeys(MEASURES)
            log.debug("criticality of %s: %s", vid, out[vid])
    finally:
        quiet.level = level
    log.info(
        "CommonRoad-CriMe criticality of %d tested vehicles in %.1f s",
        len(out),
        time.perf_counter() - started,
    )
    return out


def run_criticality(run_dir: Path | str) -> dict[str, dict[str, Any]]:
    """:func:`criticality_of` the episode of a run folder.

    :raises ValueError: commonroad-crime missing, or not a run folder
    """
    folder = RunFolder.open(run_dir)
    return criticality_of(folder.scenario(), folder.frames())


def _update_result(run_dir: Path | str, fields: dict[str, Any]) -> None:
    """Add ``fields`` to the folder's ``result.json``."""
    path = Path(run_dir) / RESULT
    result = json.loads(path.read_text())
    result.update(fields)
    path.write_text(json_text(result))


def add_criticality(run_dir: Path | str) -> dict[str, dict[str, Any]]:
    """Compute :func:`run_criticality` and write it into the folder's ``result.json`` as
    ``criticality`` (and ``criticality_computed`` true); return it."""
    values = run_criticality(run_dir)
    _update_result(run_dir, {"criticality": values, "criticality_computed": True})
    return values


def criticality_writer(compute: bool) -> Callable[[Path], object]:
    """A writer for :func:`muacp.experiments.running.outputs.write_run`'s ``extra``: with
    ``compute``, :func:`add_criticality`; without, ``criticality_computed`` false in
    ``result.json`` (and no ``criticality``).

    :raises ValueError: ``compute`` without commonroad-crime (said before the run, not after)
    """
    if compute and not available():
        raise ValueError(
            "--criticality: needs commonroad-crime; install it with: "
            "pip install 'muacp[commonroad]'"
        )
    if compute:
        return add_criticality
    return lambda run_dir: _update_result(run_dir, {"criticality_computed": False})
