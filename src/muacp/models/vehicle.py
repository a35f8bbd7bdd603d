"""Kinematic bicycle models of the paper, eq. (1), (2) and (11).

State ``z = [x, y, phi, v]`` ([m], [m], [rad], [m/s]); input ``u = [a, delta]``
([m/s^2], [rad]). Both models are explicit Euler steps of length ``dt``:

* exact, eq. (1)-(2): ``beta = atan(tan(delta) * lr / (lf + lr))`` and
  ``x+ = x + v cos(phi + beta) dt``, ``y+ = y + v sin(phi + beta) dt``,
  ``phi+ = phi + v cos(beta) tan(delta) / (lf + lr) dt``, ``v+ = v + a dt``;
* small angle, eq. (11) as corrected in SPEC section 1: ``beta ~ delta lr / (lf + lr)``,
  ``x+ = x + v dt``, ``y+ = y + v (phi + beta) dt``, ``phi+ = phi + v delta / (lf + lr) dt``.

Every function accepts NumPy arrays or CasADi symbols (see :mod:`muacp.models.backend`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from muacp.models.backend import ops
from muacp.models.checks import in_range


@dataclass(frozen=True)
class VehicleGeometry:
    """Body and axle geometry of one vehicle.

    :param length: body length, in [0.5, 30] [m]
    :param width: body width, in [0.5, 30] [m]
    :param lf: distance from the centre of gravity to the front axle, in [0.1, 15] [m]
    :param lr: distance from the centre of gravity to the rear axle, in [0.1, 15] [m]
    """

    length: float = 4.5
    width: float = 1.8
    lf: float = 1.156
    lr: float = 1.423

    def __post_init__(self) -> None:
        for name in ("length", "width"):
            in_range(name, getattr(self, name), 0.5, 30.0, "[m]")
        for name in ("lf", "lr"):
            in_range(name, getattr(self, name), 0.1, 15.0, "[m]")

    @property
    def wheelbase(self) -> float:
        """``lf + lr`` [m]."""
        return self.lf + self.lr


def scaled_geometry(length: float, width: float) -> VehicleGeometry:
    """A body of ``length`` and ``width`` [m] with the default car's axles scaled by its
    length (for vehicles whose axles are not known: recorded and imported ones)."""
    base = VehicleGeometry()
    k = length / base.length
    return VehicleGeometry(length=length, width=width, lf=base.lf * k, lr=base.lr * k)


def slip_angle(delta: Any, geometry: VehicleGeometry) -> Any:
    """Side-slip angle ``beta`` [rad] of eq. (1) for steering angle ``delta`` [rad]."""
    m = ops(delta)
    return m.atan(m.tan(delta) * geometry.lr / geometry.wheelbase)


def exact_step(z: Any, u: Any, geometry: VehicleGeometry, dt: float) -> Any:
    """One Euler step of the exact kinematic bicycle, eq. (2).

    :param z: state ``[x, y, phi, v]``
    :param u: input ``[a, delta]``
    :param dt: step length [s]
    :return: the next state, same backend as the inputs
    """
    m = ops(z, u)
    x, y, phi, v = z[0], z[1], z[2], z[3]
    a, delta = u[0], u[1]
    beta = slip_angle(delta, geometry)
    return m.stack(
        [
            x + v * m.cos(phi + beta) * dt,
            y + v * m.sin(phi + beta) * dt,
            phi + v * m.cos(beta) * m.tan(delta) / geometry.wheelbase * dt,
            v + a * dt,
        ]
    )


def small_angle_step(z: Any, u: Any, geometry: VehicleGeometry, dt: float) -> Any:
    """One Euler step of the small-angle model, eq. (11) with SPEC's correction of (11c)."""
    m = ops(z, u)
    x, y, phi, v = z[0], z[1], z[2], z[3]
    a, delta = u[0], u[1]
    beta = delta * geometry.lr / geometry.wheelbase
    return m.stack(
        [
            x + v * dt,
            y + v * (phi + beta) * dt,
            phi + v * delta / geometry.wheelbase * dt,
            v + a * dt,
        ]
    )


def frenet_step(z: Any, u: Any, geometry: VehicleGeometry, dt: float, kappa: Any) -> Any:
    """One Euler step of the exact bicycle, eq. (2), in a road's curvilinear frame
    (:mod:`muacp.models.curvilinear`): ``z = [s, d, phi, v]`` with ``phi`` relative to the
    reference line, whose curvature at ``s`` is ``kappa`` [1/m]:
    ``s+ = s + v cos(phi + beta) / (1 - kappa d) dt``, ``d+ = d + v sin(phi + beta) dt``,
    ``phi+ = phi + (v cos(beta) tan(delta) / L - kappa (s+ - s) / dt) dt``. With ``kappa = 0``
    it is :func:`exact_step`."""
    m = ops(z, u, kappa)
    s, d, phi, v = z[0], z[1], z[2], z[3]
    a, delta = u[0], u[1]
    beta = slip_angle(delta, geometry)
    s_dot = v * m.cos(phi + beta) / (1 - kappa * d)
    return m.stack(
        [
            s + s_dot * dt,
            d + v * m.sin(phi + beta) * dt,
            phi + (v * m.cos(beta) * m.tan(delta) / geometry.wheelbase - kappa * s_dot) * dt,
            v + a * dt,
        ]
    )


def frenet_small_angle_step(
    z: Any, u: Any, geometry: VehicleGeometry, dt: float, kappa: Any
) -> Any:
    """The small-angle model, eq. (11), in the curvilinear frame: ``s+ = s + v / (1 - kappa
    d) dt``, ``d+ = d + v (phi + beta) dt``, ``phi+ = phi + (v delta / L - kappa v / (1 -
    kappa d)) dt``; with ``kappa = 0`` it is :func:`small_angle_step`."""
    m = ops(z, u, kappa)
    s, d, phi, v = z[0], z[1], z[2], z[3]
    a, delta = u[0], u[1]
    beta = delta * geometry.lr / geometry.wheelbase
    s_dot = v / (1 - kappa * d)
    return m.stack(
        [
            s + s_dot * dt,
            d + v * (phi + beta) * dt,
            phi + (v * delta / geometry.wheelbase - kappa * s_dot) * dt,
            v + a * dt,
        ]
    )


MODELS = {"exact": exact_step, "small_angle": small_angle_step}
"""Dynamics by name, as chosen by the planner's ``model`` setting."""
CURVED_MODELS = {"exact": frenet_step, "small_angle": frenet_small_angle_step}
"""The same in a road's curvilinear frame, with the curvature as a fifth argument."""
