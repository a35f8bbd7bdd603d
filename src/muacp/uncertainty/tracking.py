"""A constant-velocity Kalman filter per target, between perception and planning (method ``cov``).

Each vehicle keeps one track per other vehicle it has seen or heard of. The state is
``s = [x, y, vx, vy]`` (global frame, [m, m, m/s, m/s]) with the white-acceleration model

    s_{t+1} = F s_t + w_t,   F = [[I, dt I], [0, I]],   w_t ~ N(0, Q),
    Q = q^2 [[dt^4/4 I, dt^3/2 I], [dt^3/2 I, dt^2 I]]   (filterpy's Q_discrete_white_noise),

``q`` the acceleration standard deviation ``TrackingSettings.accel_std``. A box
``[x, y, phi, v]`` of confidence ``rho`` (a detection, a received detection or a sender's
report of itself, after max-score fusion) is the measurement ``z = [x, y, v cos phi,
v sin phi]`` with ``H = I`` and

    R = diag(sp^2, sp^2, J diag(sv^2, sphi^2) J^T),   J = [[cos phi, -v sin phi],
                                                           [sin phi,  v cos phi]],

the standard deviations ``(sp, sphi, sv)`` growing with ``1 - rho``
(:meth:`muacp.uncertainty.settings.TrackingSettings.stds`). Every step each track is
predicted (its covariance grows); a track that got a box is updated with it (its covariance
shrinks); one that got none coasts on its prediction for up to ``max_coast`` steps and is then
dropped. :func:`predict` and :func:`update` are pure (filterpy's ``predict`` and ``update``);
:class:`Tracker` is the small per-vehicle bookkeeping around them.

The filtered box has the filtered position, the speed ``|v|``, and the heading of the
filtered velocity (the last one while slower than ``HEADING_SPEED``, where a velocity's
direction says nothing); its size is the last box's. The ``cov`` margin uses the position
covariance along the line between the two vehicles
(:func:`muacp.planning.neighbours.line_std`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace

import numpy as np
from filterpy.common import Q_discrete_white_noise
from filterpy.kalman import predict as kf_predict
from filterpy.kalman import update as kf_update

from muacp.sensing import Detection
from muacp.uncertainty.settings import TrackingSettings

HEADING_SPEED = 1.0
"""Below this filtered speed a track keeps its last heading [m/s]."""


@dataclass(frozen=True)
class Track:
    """One target's estimate.

    :param x: ``[x, y, vx, vy]`` [m, m, m/s, m/s]
    :param cov: ``(4, 4)`` covariance
    :param box: the last box it was updated with (size, confidence, source)
    :param heading: heading of the estimate [rad]
    :param missed: steps since its last measurement [steps]
    """

    x: np.ndarray
    cov: np.ndarray
    box: Detection
    heading: float
    missed: int = 0

    def detection(self) -> Detection:
        """The filtered box: filtered position and speed, the heading of :attr:`heading`."""
        speed = float(np.hypot(self.x[2], self.x[3]))
        state = np.array([self.x[0], self.x[1], self.heading, speed])
        return replace(self.box, state=state)

    @property
    def position_cov(self) -> np.ndarray:
        """``(2, 2)`` covariance of the position [m^2]."""
        return self.cov[:2, :2]


def transition(dt: float) -> np.ndarray:
    """``F`` of the constant-velocity model over ``dt`` [s]."""
    f = np.eye(4)
    f[0, 2] = f[1, 3] = dt
    return f


def process_noise(dt: float, accel_std: float) -> np.ndarray:
    """``Q`` of white acceleration ``accel_std`` [m/s^2] on each axis over ``dt`` [s], in
    the state order ``[x, y, vx, vy]``."""
    q = Q_discrete_white_noise(dim=2, dt=dt, var=accel_std**2, block_size=2, order_by_dim=False)
    return np.asarray(q, dtype=float)


def measurement(box: Detection, settings: TrackingSettings) -> tuple[np.ndarray, np.ndarray]:
    """``z = [x, y, v cos phi, v sin phi]`` of a box and its covariance ``R``."""
    x, y, phi, v = (float(c) for c in box.state)
    sp, sphi, sv = settings.stds(box.confidence)
    c, s = np.cos(phi), np.sin(phi)
    jac = np.array([[c, -v * s], [s, v * c]])
    r = np.zeros((4, 4))
    r[0, 0] = r[1, 1] = sp**2
    r[2:, 2:] = jac @ np.diag([sv**2, sphi**2]) @ jac.T
    return np.array([x, y, v * c, v * s]), r


def predict(track: Track, f: np.ndarray, q: np.ndarray) -> Track:
    """The track one step on: ``x = F x``, ``P = F P F^T + Q``."""
    x, cov = kf_predict(track.x, track.cov, f, q)
    return replace(track, x=x, cov=cov, missed=track.missed + 1)


def update(track: Track, box: Detection, settings: TrackingSettings) -> Track:
    """The track corrected by ``box`` (Joseph form, filterpy)."""
    z, r = measurement(box, settings)
    x, cov = kf_update(track.x, track.cov, z, r, np.eye(4))
    return replace(track, x=x, cov=cov, box=box, heading=_heading(x, track.heading), missed=0)


def start(box: Detection, settings: TrackingSettings) -> Track:
    """A new track from its first box: the measurement and its covariance."""
    z, r = measurement(box, settings)
    return Track(z, r, box, float(box.state[2]))


def _heading(x: np.ndarray, last: float) -> float:
    if np.hypot(x[2], x[3]) < HEADING_SPEED:
        return last
    return float(np.arctan2(x[3], x[2]))


class Tracker:
    """One vehicle's tracks, stepped once per planning step."""

    def __init__(self, settings: TrackingSettings, dt: float) -> None:
        self.settings = settings
        self._f = transition(dt)
        self._q = process_noise(dt, settings.accel_std)
        self.tracks: dict[str, Track] = {}
        self._step: int | None = None

    def step(self, step: int, boxes: Mapping[str, Detection]) -> dict[str, Track]:
        """Predict every track to ``step`` and update those with a box this step; start
        tracks for new targets, drop those without a box for more than ``max_coast`` steps.

        :return: the tracks now, by target id
        """
        ticks = 1 if self._step is None else max(step - self._step, 0)
        self._step = step
        out: dict[str, Track] = {}
        for vid, track in self.tracks.items():
            for _ in range(ticks):
                track = predict(track, self._f, self._q)
            if vid in boxes:
                out[vid] = update(track, boxes[vid], self.settings)
            elif track.missed <= self.settings.max_coast:
                out[vid] = track
        for vid, box in boxes.items():
            if vid not in out:
                out[vid] = start(box, self.settings)
        self.tracks = out
        return dict(out)
