"""Lanes that end, as the planners see them: a static box over the lane past its end.

A lane of ``road.lane_ends`` is no road past its end. Each planner adds, for every lane end
within its reach, a neighbour that never moves (:func:`closure_neighbours`): a box over the
lane from the end on (:data:`CLOSURE_LENGTH` long, so that its centre is near enough to
win one of the MPC's slots and no plan crosses it in one step; the lane's width less
:data:`CLOSURE_INSET` on each side, so a vehicle beside it in the next lane keeps its own
lane free), known exactly (the
map: confidence 1, margin ``d_min``, no headway). The full-shape avoidance of eq. (14) and
the pre-collision check keep every plan out of it.

A lane end is not a car to follow: the IDM cap behind traffic would start braking some 150 m
before it (its desired gap at 20 m/s) and leave a merging vehicle no speed to merge at.
Instead, a vehicle in the ending lane gets the cap :func:`end_speed_cap`: the speed from
which it still stops before the box at ``b`` (half the braking limit),
``v_k <= sqrt(2 b max(gap_k, 0))``, ``gap_k`` from where it is at step ``k`` when it drives at
that cap from now (a roll-out), and never below what full braking leaves
(``v_0 - |a_min| k dt``), so the cap is one the MPC can meet.
The vehicle must still get out of the lane: a fleet's target lane never ends
(:class:`muacp.config.Scenario` refuses it), so its formation plans the merge, with the
usual gap acceptance.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from muacp.models.frames import to_global, to_local
from muacp.models.road import LaneEnd, Road
from muacp.models.vehicle import VehicleGeometry
from muacp.planning.neighbours import Neighbours
from muacp.sensing import Detection

CLOSURE_LENGTH = 20.0
"""Length of the box over an ended lane [m]."""
END_BRAKING = 0.5
"""Share of the braking limit the stopping cap before a lane's end plans with [-]."""
CLOSURE_INSET = 0.15
"""How much narrower than its lane the box is, each side [m]."""


def closure_name(road: Road, end: LaneEnd) -> str:
    """The box's name: ``lane_end:<lane>``, with ``@<at>`` where the lane ends more than
    once."""
    again = sum(e.lane == end.lane for e in road.lane_ends) > 1
    return f"lane_end:{end.lane}" + (f"@{end.at:g}" if again else "")


def closure_states(road: Road) -> list[tuple[LaneEnd, np.ndarray]]:
    """``(end, [x, y, phi, v])`` of the box of every lane end (global road frame)."""
    out = []
    for end in road.lane_ends:
        direction = road.direction(end.lane)
        centre = end.at + direction * CLOSURE_LENGTH / 2
        phi = 0.0 if direction > 0 else np.pi
        out.append((end, np.array([centre, road.lane_centre(end.lane), phi, 0.0])))
    return out


def closure_neighbours(
    road: Road,
    direction: int,
    ego: np.ndarray,
    nbrs: Neighbours,
    reach: float,
    d_min: float,
) -> Neighbours:
    """``nbrs`` with the box of every lane end of the ego's direction whose near end lies
    within ``reach`` [m] ahead of ``ego`` (global state), as static neighbours."""
    if not road.lane_ends:
        return nbrs
    horizon = nbrs.predictions.shape[1] if nbrs.predictions.ndim == 3 else 1
    dets, preds = [], []
    for end, state in closure_states(road):
        if road.direction(end.lane) != direction:
            continue
        width = road.width_of(end.lane) - 2 * CLOSURE_INSET
        ahead = direction * (end.at - float(ego[0]))
        if not -CLOSURE_LENGTH < ahead <= reach:
            continue
        name = closure_name(road, end)
        dets.append(Detection(name, state, CLOSURE_LENGTH, width, 1.0, "map"))
        preds.append(np.repeat(to_local(state, direction)[None], horizon, axis=0))
    if not dets:
        return nbrs
    n = max(horizon - 1, 0)
    predictions = np.asarray(preds)
    margins = np.full((len(dets), n), d_min)
    if nbrs.detections:
        predictions = np.concatenate([nbrs.predictions, predictions])
        margins = np.concatenate([nbrs.margins, margins])
    known = len(nbrs.planned) == len(nbrs.detections)
    planned = tuple(nbrs.planned) + (False,) * len(dets) if known else ()
    return replace(
        nbrs,
        detections=nbrs.detections + tuple(dets),
        predictions=predictions,
        margins=margins,
        planned=planned,
    )


def end_speed_cap(
    road: Road,
    direction: int,
    z0: np.ndarray,
    steps: int,
    dt: float,
    geometry: VehicleGeometry,
    d_min: float,
    brake: float,
) -> np.ndarray | None:
    """Upper bounds ``(steps+1,)`` on the speed [m/s] of a vehicle whose centre is in a lane
    that ends ahead (driving-frame ``z0``; module docstring): it stops ``d_min`` before the
    end at :data:`END_BRAKING` times ``brake`` [m/s^2], never asked to brake harder than
    ``brake``; None when its lane goes on."""
    here = to_global(z0, direction)
    lane = road.lane_of(float(here[1]))
    end = road.end_of(lane, float(here[0]))  # the next end ahead
    decel = END_BRAKING * brake
    if end is None or decel <= 0.0:
        return None
    front = float(to_local(np.array([end, 0.0, 0.0, 0.0]), direction)[0])
    if front <= float(z0[0]):
        return None
    out = np.empty(steps + 1)
    x, v0 = float(z0[0]), float(z0[3])
    for k in range(steps + 1):
        gap = front - x - geometry.length / 2 - d_min
        reach = np.sqrt(2.0 * decel * max(gap, 0.0))
        out[k] = max(reach, v0 - brake * k * dt, 0.0)
        x += out[k] * dt
    return out
