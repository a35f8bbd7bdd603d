"""Widths of CommonRoad lanelets and of the muacp lanes made of them (for
:mod:`muacp.adapters.commonroad_roads`): a lanelet's width at vertex ``j`` is
``|left_j - right_j|``; a lane of a curved road is as wide as the mean over its lanelets'
vertices and must keep that width along the road (within ``2 * tolerance``); a lane beside
it the median of its lanelets' (it tapers at its ends); lanes that agree within
:data:`SAME_WIDTH` make a road of one lane width (``Road.lane_width``, no ``lane_widths``)."""

from __future__ import annotations

from typing import Any

import numpy as np

MIN_WIDTH = 0.5
"""A lanelet narrower than this is refused [m] (a zero width is a broken file)."""
SAME_WIDTH = 1e-3
"""Lanes whose widths all lie within this of each other are read as lanes of one width
(``Road.lane_width``, no ``lane_widths``) [m]."""


def _vertex_widths(lanelet: Any) -> np.ndarray:
    """The width of ``lanelet`` at each of its vertices [m].

    :raises ValueError: a width that is not finite or not above :data:`MIN_WIDTH`
    """
    left = np.asarray(lanelet.left_vertices, float)
    w = np.hypot(*(left - np.asarray(lanelet.right_vertices, float)).T)
    if not np.all(np.isfinite(w)) or w.min() <= MIN_WIDTH:
        raise ValueError(f"lanelet {lanelet.lanelet_id}: a lane is wider than {MIN_WIDTH} m")
    return w


def carriageway_widths(
    sections: list[list[Any]], tolerance: float
) -> tuple[list[float], np.ndarray]:
    """Each lane's width [m] (the mean of its lanelets' vertex widths, rounded to 0.1 mm)
    of a carriageway ``sections`` (per section its lanelets, right to left), and every
    vertex width read.

    :raises ValueError: a lane whose width varies along the road by more than
        ``2 * tolerance`` [m], naming its lanelets
    """
    per_lane = [
        np.concatenate([_vertex_widths(lanes[k]) for lanes in sections])
        for k in range(len(sections[0]))
    ]
    for k, w in enumerate(per_lane):
        if np.ptp(w) > 2 * tolerance:
            ids = [lanes[k].lanelet_id for lanes in sections]
            raise ValueError(
                f"lanelets {ids[:4]}{'...' if len(ids) > 4 else ''}: one lane {w.min():.2f} "
                f"to {w.max():.2f} m wide along the road; a muacp lane keeps its width (within "
                f"+-{tolerance} m)"
            )
    return [round(float(np.mean(w)), 4) for w in per_lane], np.concatenate(per_lane)


def side_width(network: Any, ids: set[int]) -> float:
    """The width [m] of a lane beside the road made of lanelets ``ids``: the median of their
    widths at their vertices (such a lane tapers in and out at its ends; the median is its
    width where it runs beside the road)."""
    widths = []
    for i in sorted(ids):
        lanelet = network.find_lanelet_by_id(i)
        left = np.asarray(lanelet.left_vertices, float)
        widths.append(np.hypot(*(left - np.asarray(lanelet.right_vertices, float)).T))
    every = np.concatenate(widths)
    every = every[np.isfinite(every) & (every > MIN_WIDTH)]
    if not every.size:
        raise ValueError(f"lanelets {sorted(ids)}: a lane is wider than {MIN_WIDTH} m")
    return round(float(np.median(every)), 4)


def own_widths(widths: list[float]) -> tuple[float, ...] | None:
    """``Road.lane_widths`` of lanes ``widths`` [m] wide: None when they all lie within
    :data:`SAME_WIDTH` of each other (the road of one lane width)."""
    if max(widths) - min(widths) <= SAME_WIDTH:
        return None
    return tuple(widths)


def lane_groups(
    rows: list[tuple[float, int, float]], tolerance: float
) -> list[list[tuple[float, int, float]]]:
    """``(centre offset, direction, width)`` of lanelets grouped into lanes, right to left:
    lanelets one after another in a lane have centres within ``tolerance`` [m] of each
    other."""
    groups: list[list[tuple[float, int, float]]] = []
    for row in sorted(rows):
        if groups and row[0] - groups[-1][0][0] <= tolerance:
            groups[-1].append(row)
        else:
            groups.append([row])
    return groups
