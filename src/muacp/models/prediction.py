"""Predictions of other vehicles that every layer uses: constant velocity and the IDM.

* constant velocity, constant heading: ``x_s = x + v cos(phi) s dt``, ``y_s = y + v sin(phi) s dt``
  (a neighbour with no broadcast plan, SPEC section 3);
* the Intelligent Driver Model (Treiber et al. 2000):
  ``a = a_max (1 - (v / v_des)^4 - (s* / s)^2)`` with
  ``s* = s_0 + v T + v (v - v_lead) / (2 sqrt(a_max b))``, the car following of the backup plan
  (SPEC section 5) and of the speed cap behind uncooperative traffic.
"""

from __future__ import annotations

import numpy as np

from muacp.models.limits import Limits

IDM_TIME_GAP = 1.0
"""Desired time gap ``T`` of the IDM's car following [s]."""
IDM_MIN_GAP = 2.0
"""Standstill bumper gap ``s_0`` of the IDM's car following [m]."""


def constant_velocity(state: np.ndarray, steps: int, dt: float) -> np.ndarray:
    """``(..., steps+1, 4)`` constant-velocity, constant-heading predictions from states
    ``(..., 4)``."""
    state = np.asarray(state, dtype=float)
    t = np.arange(steps + 1) * dt
    out = np.repeat(state[..., None, :], steps + 1, axis=-2)
    out[..., 0] += (state[..., 3] * np.cos(state[..., 2]))[..., None] * t
    out[..., 1] += (state[..., 3] * np.sin(state[..., 2]))[..., None] * t
    return out


def idm_acceleration(
    v: float, v_des: float, gap: float | None, v_lead: float, limits: Limits
) -> float:
    """Intelligent Driver Model acceleration [m/s^2]; ``gap`` is the bumper gap [m]."""
    a, b = limits.a_max, -limits.a_min
    free = 1.0 - (v / max(v_des, 0.1)) ** 4
    if gap is None:
        return a * free
    s_star = IDM_MIN_GAP + v * IDM_TIME_GAP + v * (v - v_lead) / (2.0 * np.sqrt(a * b))
    return a * (free - (max(s_star, 0.0) / max(gap, 0.1)) ** 2)
