"""Vehicle footprints as polytopes, eq. (3)-(5), and their exact geometry.

The rectangle of a vehicle at pose ``(x, y, phi)`` is ``{p : A(z) p <= b(z)}`` with

* ``RO(phi) = [[cos, -sin], [sin, cos]]`` (eq. 3),
* ``A(z) = [RO^T; -RO^T]`` (eq. 4),
* ``b(z) = [l/2, w/2, l/2, w/2]^T + A(z) [x, y]^T`` (eq. 5).

:func:`polytope` works on NumPy and CasADi values; :func:`corners` and :func:`polygon`
give the same rectangle to Shapely for exact distance and intersection checks.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from shapely.geometry import Polygon

from muacp.models.backend import ops


def half_extents(length: float, width: float) -> np.ndarray:
    """The constant part of ``b`` in eq. (5): ``[l/2, w/2, l/2, w/2]`` [m]."""
    return np.array([length / 2, width / 2, length / 2, width / 2])


def polytope(x: Any, y: Any, phi: Any, length: Any, width: Any) -> tuple[Any, Any]:
    """``A(z)`` (4x2) and ``b(z)`` (4,) of the footprint, eq. (4)-(5)."""
    m = ops(x, y, phi, length, width)
    c, s = m.cos(phi), m.sin(phi)
    a_mat = m.matrix([[c, s], [-s, c], [-c, -s], [s, -c]])
    h = m.stack([length / 2, width / 2, length / 2, width / 2])
    b = h + a_mat @ m.stack([x, y])
    return a_mat, b


def corners(x: float, y: float, phi: float, length: float, width: float) -> np.ndarray:
    """The four corners (4x2) [m] of the footprint, counter-clockwise from front-left."""
    c, s = np.cos(phi), np.sin(phi)
    local = np.array(
        [
            [length / 2, width / 2],
            [-length / 2, width / 2],
            [-length / 2, -width / 2],
            [length / 2, -width / 2],
        ]
    )
    rot = np.array([[c, -s], [s, c]])
    return local @ rot.T + np.array([x, y])


def corners_of(
    states: np.ndarray, length: float | np.ndarray, width: float | np.ndarray
) -> np.ndarray:
    """Corners ``(K, 4, 2)`` of the footprints of ``states (K, >=3)``, as :func:`corners`;
    ``length`` and ``width`` are numbers or one per state ``(K,)``."""
    states = np.asarray(states, dtype=float)
    c, s = np.cos(states[:, 2]), np.sin(states[:, 2])
    a = np.array([1, -1, -1, 1]) * (np.asarray(length, float)[..., None] / 2)
    b = np.array([1, 1, -1, -1]) * (np.asarray(width, float)[..., None] / 2)
    x = states[:, 0, None] + c[:, None] * a - s[:, None] * b
    y = states[:, 1, None] + s[:, None] * a + c[:, None] * b
    return np.stack([x, y], -1)


def polygon(x: float, y: float, phi: float, length: float, width: float) -> Polygon:
    """The footprint as a Shapely polygon."""
    return Polygon(corners(x, y, phi, length, width))
