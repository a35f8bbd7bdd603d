"""Motion uncertainty: grip lost in rain (simulator) and its estimate (planner), Sec. IV-C-3.

Simulator side, :func:`actuate`: at severity ``s = min(r_t / rain_ref, 1)`` the vehicle
responds to ``g = 1 - grip_loss * s`` of its commands plus zero-mean Gaussian noise,
``a_act = g a + N(0, (s accel_noise)^2)``, ``delta_act = g delta + N(0, (s steer_noise)^2)``.

Planner side, :class:`MismatchEstimator`: from wheel feedback (the last ``window`` steps of
commanded inputs and measured states) the response ratios are estimated by least squares
regularized towards ``g = 1``: ``g_a = (sum(dv_meas * a dt) + lam) / (sum((a dt)^2) + lam)``,
with ``lam`` worth ``PRIOR_SAMPLES`` samples of typical excitation, so that noise without
excitation cannot move the estimate; likewise ``g_delta`` from the measured against the
commanded yaw change. The MPC then predicts the actual motion ``z_hat`` by rolling
the model with the scaled inputs and adds the regularizer ``R = alpha_t ||z_hat - z||^2``
(eq. 17) with ``alpha_t`` proportional to the rain rate.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from muacp.models.frames import wrap_angle
from muacp.models.limits import Limits, clip_command
from muacp.models.vehicle import VehicleGeometry, slip_angle
from muacp.uncertainty.settings import WeatherSettings

PRIOR_SAMPLES = 20.0
"""Weight of the prior ``g = 1``, in samples of typical excitation [-]."""
TYPICAL_ACCEL = 0.5
"""Typical commanded acceleration of the prior [m/s^2]."""
TYPICAL_STEER = 0.02
"""Typical commanded steering angle of the prior [rad]."""
RATIO_BOUNDS = (0.2, 1.5)
"""Range the estimated response ratios are clipped to [-]."""


def actuate(
    u: np.ndarray, time: float, weather: WeatherSettings, limits: Limits, rng: np.random.Generator
) -> np.ndarray:
    """The input the road actually transmits for command ``u = [a, delta]`` at ``time``."""
    s = weather.severity(time)
    g = 1.0 - weather.grip_loss * s
    noise = rng.normal(0.0, 1.0, 2) * np.array([weather.accel_noise, weather.steer_noise]) * s
    a = g * u[0] + noise[0]
    delta = g * u[1] + noise[1]
    return clip_command(np.array([a, delta]), limits)


class MismatchEstimator:
    """Estimates how much of its commands the vehicle really gets, from wheel feedback."""

    def __init__(self, geometry: VehicleGeometry, dt: float, window: int = 20) -> None:
        self.geometry = geometry
        self.dt = dt
        self._samples: deque[tuple[float, float, float, float]] = deque(maxlen=window)
        self._last: np.ndarray | None = None
        self.ratios = np.ones(2)
        self._typical = (TYPICAL_ACCEL * dt, 15.0 * TYPICAL_STEER / geometry.wheelbase * dt)

    def update(self, state: np.ndarray, last_input: np.ndarray) -> np.ndarray:
        """Feed the measured state and the input commanded one step before; return ratios."""
        state = np.asarray(state, dtype=float)
        if self._last is not None:
            prev = self._last
            a, delta = float(last_input[0]), float(last_input[1])
            beta = slip_angle(delta, self.geometry)
            yaw_cmd = prev[3] * np.cos(beta) * np.tan(delta) / self.geometry.wheelbase * self.dt
            dphi = float(wrap_angle(state[2] - prev[2]))
            self._samples.append((a * self.dt, state[3] - prev[3], yaw_cmd, dphi))
            data = np.array(self._samples)
            for k, (cmd, meas) in enumerate(((0, 1), (2, 3))):
                lam = PRIOR_SAMPLES * self._typical[k] ** 2
                ratio = (float(data[:, cmd] @ data[:, meas]) + lam) / (
                    float(data[:, cmd] @ data[:, cmd]) + lam
                )
                self.ratios[k] = min(max(ratio, RATIO_BOUNDS[0]), RATIO_BOUNDS[1])  # np.clip
        self._last = state
        return self.ratios.copy()
