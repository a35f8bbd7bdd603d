"""``trajectory.csv``: one row per vehicle (fleet and traffic) and step, in the columns of
:data:`TRAJECTORY_COLUMNS`."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

import numpy as np

from muacp.planning.interface import actuator_command
from muacp.simulation.simulator import Episode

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
