"""The MPC on a curved road: curvature under the horizon, neighbours in exact stage frames.

On a curved road (:mod:`muacp.models.curvilinear`) the planner works in the road's frame
``(s, d)``, where lanes are straight, so the formation manager, corridors, slots, references
and headway rules hold along ``s`` unchanged. Two things differ:

* the dynamics: the MPC steps the curvilinear bicycle
  (:data:`muacp.models.vehicle.CURVED_MODELS`) with the curvature ``kappa_k`` of the
  reference line under the ego's predicted arc length ``a_k`` at step ``k``
  (:func:`horizon_curvature`);
* the collision avoidance of eq. (14): the road frame bends boxes, so the neighbours' predicted
  poses go to the world and, at each step ``k``, into the *stage frame* of ``a_k``: the
  Cartesian frame tangent to the line at ``c(a_k)``, shifted to ``x = a_k``
  (:func:`stage_poses`): ``x = a_k + t_k . (P - c_k)``, ``y = n_k . (P - c_k)``,
  ``phi = psi - theta_k``. A stage frame is a rigid motion of the world, so the neighbours'
  boxes and their OBCA distances to the ego's box are the world's, exactly, where the ego is
  at ``a_k``; the ego's own pose ``(s_k, d_k, phi_k)`` equals its stage-frame pose up to
  ``kappa |s_k - a_k| (|d_k| + |s_k - a_k| / 2)`` [m]. The anchors ``a_k`` are the ego's last
  plan, shifted one step (or a constant-speed roll-out when there is none), so the difference
  is what one planning step changes in the plan.

In the driving frame of an oncoming lane (``x' = -s``, ``y' = -d``, :mod:`muacp.models.frames`)
the curvature is ``-kappa``.
"""

from __future__ import annotations

import numpy as np

from muacp.models.frames import to_global, to_local
from muacp.models.road import Road

PLAN_MATCH = 2.0
"""Largest distance between the last plan's next state and the ego's state for the last
plan to anchor the stage frames [m]."""


def anchors(z0: np.ndarray, last_plan: np.ndarray | None, horizon: int, dt: float) -> np.ndarray:
    """The ego's predicted arc lengths ``(N+1,)`` for steps ``0..N`` (driving frame): its last
    plan ``(N+1, 4)``, shifted one step and extended at its last speed, when that plan's next
    state lies within :data:`PLAN_MATCH` of ``z0``; else a roll-out at the current speed."""
    out = z0[0] + z0[3] * dt * np.arange(horizon + 1)
    if last_plan is not None and len(last_plan) == horizon + 1:
        nxt = last_plan[1]
        if float(np.hypot(nxt[0] - z0[0], nxt[1] - z0[1])) <= PLAN_MATCH:
            shifted = np.append(last_plan[1:, 0], last_plan[-1, 0] + last_plan[-1, 3] * dt)
            out = shifted - shifted[0] + z0[0]
    return out


def horizon_curvature(road: Road, direction: int, arcs: np.ndarray) -> np.ndarray:
    """Curvatures ``(N,)`` under steps ``0..N-1`` at the driving-frame arc lengths ``arcs``
    ``(N+1,)``, in the driving frame (``-kappa`` on an oncoming lane)."""
    s = direction * np.asarray(arcs[:-1], dtype=float)
    return direction * road.curvature(s)


def stage_poses(
    road: Road, direction: int, poses: np.ndarray, arcs: np.ndarray, active: np.ndarray
) -> np.ndarray:
    """Neighbour poses ``(M, N, 3)`` of steps ``1..N`` (driving frame, road coordinates) in the
    stage frames of the ego's arc lengths ``arcs[1:]`` (module docstring); slots not
    ``active`` are left as they are."""
    line = road.line
    out = np.array(poses, dtype=float, copy=True)
    if line is None or not np.any(active):
        return out
    world = line.to_world(to_global(out[active], direction))  # (A, N, 3)
    a = direction * np.asarray(arcs[1:], dtype=float)  # global arc lengths (N,)
    c, t = line.point(a), line.tangent(a)
    rel = world[..., :2] - c[None]
    stage = np.empty_like(world)
    stage[..., 0] = a[None] + np.sum(rel * t[None], axis=-1)
    stage[..., 1] = rel[..., 1] * t[None, :, 0] - rel[..., 0] * t[None, :, 1]
    stage[..., 2] = world[..., 2] - np.arctan2(t[:, 1], t[:, 0])[None]
    out[active] = to_local(stage, direction)
    return out
