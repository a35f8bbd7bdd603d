"""Recorded traffic, replayed: vehicles that follow their recorded trajectories (SPEC 8).

A :class:`~muacp.config.RecordedVehicle` holds states ``(x, y, phi, v)`` in the road's frame
at ``start + k step``. At time ``t`` the replay gives the state interpolated linearly
between the two recorded states around ``t`` (the heading unwrapped first), so recorded
steps of 0.1 s or 0.2 s play at any ``dt`` and equal the record at the recorded times.
Outside its record a vehicle is extrapolated along the lane at its first (before) or last
(after) speed, heading and offset, so the set of vehicles never changes during an episode.
A replayed vehicle does not react to anyone: when it runs into a fleet vehicle from behind,
that is the record's doing (:mod:`muacp.experiments.metrics` names the striker).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from muacp.config import RecordedVehicle
from muacp.models.vehicle import VehicleGeometry


def recorded_state(record: RecordedVehicle, time: float) -> np.ndarray:
    """The state ``[x, y, phi, v]`` of ``record`` at ``time`` [s] (module docstring)."""
    states = np.asarray(record.states, dtype=float).reshape(-1, 4)
    states[:, 2] = np.unwrap(states[:, 2])
    u = (float(time) - record.start) / record.step
    last = len(states) - 1
    if u <= 0.0 or last == 0:
        z = states[0].copy()
        z[0] += min(u, 0.0) * record.step * z[3] * np.cos(z[2])
        return z
    if u >= last:
        z = states[-1].copy()
        z[0] += (u - last) * record.step * z[3] * np.cos(z[2])
        return z
    k = int(np.floor(u))
    w = u - k
    return (1.0 - w) * states[k] + w * states[min(k + 1, last)]


class Replay:
    """The recorded vehicles of a scenario, at any time."""

    def __init__(self, records: Sequence[RecordedVehicle]) -> None:
        self.records = tuple(records)
        self.geometry: dict[str, VehicleGeometry] = {r.id: r.geometry for r in self.records}

    def states(self, time: float) -> dict[str, np.ndarray]:
        """Every recorded vehicle's state at ``time`` [s]."""
        return {r.id: recorded_state(r, time) for r in self.records}
