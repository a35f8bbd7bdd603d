"""Predictions of other vehicles that every layer uses: constant velocity and the IDM.

* constant velocity, constant heading: ``x_s = x + v cos(phi) s dt``, ``y_s = y + v sin(phi) s dt``
  (a neighbour with no broadcast plan, SPEC section 3);
* the Intelligent Driver Model (Treiber et al. 2000, :func:`muacp.models.driver.idm`):
  ``a = a_max (1 - (v / v_des)^4 - (s* / s)^2)`` with
  ``s* = s_0 + v T + v (v - v_lead) / (2 sqrt(a_max b))``, the car following of the backup plan
  (SPEC section 5) and of the speed cap behind uncooperative traffic, with the fleet's own
  limits as ``a_max`` and ``b`` (:func:`idm_acceleration`).
"""

from __future__ import annotations

import numpy as np

from muacp.models.driver import DriverParams, idm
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
    """Intelligent Driver Model acceleration [m/s^2] of a fleet vehicle: ``gap`` the bumper
    gap [m], :data:`IDM_TIME_GAP` and :data:`IDM_MIN_GAP`, the limits' ``a_max`` and
    ``-a_min`` as acceleration and comfortable deceleration."""
    driver = DriverParams(
        desired_speed=v_des,
        time_gap=IDM_TIME_GAP,
        min_gap=IDM_MIN_GAP,
        accel=limits.a_max,
        decel=-limits.a_min,
        delta=4.0,
    )
    return idm(v, gap, v_lead, driver)
