"""The driving frame: every planner works in the frame of its lane's direction.

On a two-way road the vehicles of the oncoming carriageway drive towards ``-x``. Their MPC
runs in a frame turned by ``pi`` (``x' = -x``, ``y' = -y``, ``phi' = phi - pi``), so the
small-angle model (eq. 11-12) and heading bounds always hold about ``phi' = 0``.
Rectangles are symmetric, so footprints map one-to-one.
"""

from __future__ import annotations

import math

import numpy as np


def wrap_angle(phi: np.ndarray | float) -> np.ndarray | float:
    """Wrap an angle to ``[-pi, pi)`` [rad]."""
    if isinstance(phi, float):  # the same operations on one float, without an array
        return np.float64((phi + math.pi) % (2 * math.pi) - math.pi)
    return (np.asarray(phi) + np.pi) % (2 * np.pi) - np.pi


def to_local(states: np.ndarray, direction: int) -> np.ndarray:
    """Global states ``(..., 4)`` (or poses ``(..., 3)``) into the driving frame."""
    out = np.array(states, dtype=float, copy=True)
    if direction < 0:
        out[..., 0] = -out[..., 0]
        out[..., 1] = -out[..., 1]
        out[..., 2] = out[..., 2] - np.pi
    if out.ndim == 1:  # one state
        out[2] = wrap_angle(float(out[2]))
    else:
        out[..., 2] = wrap_angle(out[..., 2])
    return out


def to_global(states: np.ndarray, direction: int) -> np.ndarray:
    """Driving-frame states ``(..., 4)`` back into the global frame."""
    out = np.array(states, dtype=float, copy=True)
    if direction < 0:
        out[..., 0] = -out[..., 0]
        out[..., 1] = -out[..., 1]
        out[..., 2] = out[..., 2] + np.pi  # about pi, continuous with the ground truth
    return out


def local_bounds(bounds: tuple[float, float], direction: int) -> tuple[float, float]:
    """A global ``(y_low, y_high)`` interval in the driving frame."""
    lo, hi = bounds
    return (lo, hi) if direction > 0 else (-hi, -lo)
