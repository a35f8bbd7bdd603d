"""Recorded traffic, replayed: vehicles that follow their recorded trajectories (SPEC 8).

A :class:`~muacp.config.RecordedVehicle` holds states ``(x, y, phi, v)`` in the road's frame
at ``start + k step``. At time ``t`` the replay gives the state interpolated linearly
between the two recorded states around ``t`` (the heading unwrapped first), so recorded
steps of 0.1 s or 0.2 s play at any ``dt`` and equal the record at the recorded times.
Outside its record a vehicle is extrapolated along the lane at its first (before) or last
(after) speed, heading and offset, so the set of vehicles never changes during an episode.
A replayed vehicle does not react to anyone: when it runs into a fleet vehicle from behind,
that is the record's doing (:mod:`muacp.experiments.measures.metrics` names the striker).

With ``replay.mode: reactive`` a recorded vehicle keeps to its recorded *path* but not to its
recorded *timing*: its arc length ``s`` advances at its own speed ``v``, its offset and
heading are the record's at that ``s`` (``d_rec(s)``, ``phi_rec(s)``, the record's arc lengths
made non-decreasing), and ``v`` follows the IDM (:func:`muacp.models.driver.idm`) with the
recorded speed at the current time as its desired speed, behind the nearest vehicle ahead
whose body overlaps its own laterally (fleet, human or recorded, on the states at the
start of the step). Before its record starts it is replayed.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from muacp.config import RecordedVehicle, ReplaySettings
from muacp.models.driver import idm
from muacp.models.vehicle import VehicleGeometry


def record_array(record: RecordedVehicle) -> np.ndarray:
    """``record``'s states as a ``(K, 4)`` array, headings unwrapped."""
    states = np.asarray(record.states, dtype=float).reshape(-1, 4)
    states[:, 2] = np.unwrap(states[:, 2])
    return states


def recorded_state(
    record: RecordedVehicle, time: float, states: np.ndarray | None = None
) -> np.ndarray:
    """The state ``[x, y, phi, v]`` of ``record`` at ``time`` [s] (module docstring);
    ``states``: its :func:`record_array`, when already made."""
    if states is None:
        states = record_array(record)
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


def leader_gap(
    z: np.ndarray, size: tuple[float, float], others: Sequence[tuple[np.ndarray, float, float]]
) -> tuple[float | None, float]:
    """The bumper gap [m] to the nearest vehicle ahead of ``z`` (larger ``x``) that overlaps it
    laterally, and that vehicle's speed [m/s]; ``(None, 0)`` when none. ``others`` holds
    ``(state, length, width)``; ``size`` is ``(length, width)`` of ``z``'s body."""
    best, v_lead = None, 0.0
    for other, length, width in others:
        ahead = float(other[0] - z[0])
        if ahead <= 0.0 or abs(float(other[1] - z[1])) >= 0.5 * (size[1] + width):
            continue
        gap = ahead - 0.5 * (size[0] + length)
        if best is None or gap < best:
            best, v_lead = gap, float(other[3])
    return best, v_lead


class _Path:
    """A record's path (its :func:`record_array`): offset and heading as functions of its
    arc length."""

    def __init__(self, states: np.ndarray) -> None:
        self.s = np.maximum.accumulate(states[:, 0])
        self.d = states[:, 1]
        self.phi = states[:, 2]  # unwrapped by record_array

    def pose(self, s: float) -> tuple[float, float]:
        if len(self.s) == 1:
            return float(self.d[0]), float(self.phi[0])
        return float(np.interp(s, self.s, self.d)), float(np.interp(s, self.s, self.phi))


class Replay:
    """The recorded vehicles of a scenario, at any time (replayed) or step by step
    (reactive)."""

    def __init__(
        self, records: Sequence[RecordedVehicle], settings: ReplaySettings | None = None
    ) -> None:
        self.records = tuple(records)
        self.settings = settings or ReplaySettings()
        self.reactive = self.settings.mode == "reactive"
        self.geometry: dict[str, VehicleGeometry] = {r.id: r.geometry for r in self.records}
        self._arrays = {r.id: record_array(r) for r in self.records}  # made once
        self._paths = (
            {r.id: _Path(self._arrays[r.id]) for r in self.records} if self.reactive else {}
        )
        self._now = {r.id: self._at(r, 0.0) for r in self.records}

    def _at(self, record: RecordedVehicle, time: float) -> np.ndarray:
        return recorded_state(record, time, self._arrays[record.id])

    def states(self, time: float) -> dict[str, np.ndarray]:
        """Every recorded vehicle's state at ``time`` [s] (reactive: the state it has reached
        by its last :meth:`step`)."""
        if not self.reactive:
            return {r.id: self._at(r, time) for r in self.records}
        return {i: z.copy() for i, z in self._now.items()}

    def step(
        self,
        time: float,
        dt: float,
        others: dict[str, tuple[np.ndarray, float, float]],
    ) -> None:
        """Reactive mode: move every recorded vehicle from ``time`` by ``dt`` [s] behind what is
        ahead of it at ``time`` (``others``: fleet and human ``(state, length, width)``); a
        replay has nothing to do."""
        if not self.reactive:
            return
        everyone = [
            *others.values(),
            *((z, self.geometry[i].length, self.geometry[i].width) for i, z in self._now.items()),
        ]
        new = {}
        for rec in self.records:
            if time + dt <= rec.start:  # not started: replayed
                new[rec.id] = self._at(rec, time + dt)
                continue
            z = self._now[rec.id]
            g = self.geometry[rec.id]
            params = self.settings.driver.params(float(self._at(rec, time)[3]))
            mine = [o for o in everyone if o[0] is not z]
            gap, v_lead = leader_gap(z, (g.length, g.width), mine)
            a = max(idm(float(z[3]), gap, v_lead, params), -params.max_brake)
            v = max(float(z[3]) + a * dt, 0.0)
            s = float(z[0]) + 0.5 * (float(z[3]) + v) * dt
            d, phi = self._paths[rec.id].pose(s)
            new[rec.id] = np.array([s, d, phi, v])
        self._now = new
