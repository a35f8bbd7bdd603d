"""The shortest lane change the limits allow: a bound on the paper's navigation times.

Minimum-time optimal control of the exact kinematic bicycle of eq. (2) at constant speed
``v``, from rest in lane (``y = 0``, ``phi = 0``, ``delta = 0``) to rest one lane over
(``y = w``, ``phi = 0``, ``delta = 0``), under the steering limits of eq. (8)-(9) (``|delta|
<= delta_max``, ``|d delta / dt| <= ddelta_max``) and the heading bound of eq. (7), solved by
direct multiple shooting (RK4) with IPOPT. At 15 m/s, a 3.7 m lane and the default limits
(0.3 rad, 0.2 rad/s) it is 1.90 s: a navigation time of 1.25 s (Table I) cannot be a
rest-to-rest lane change under those limits.

``python -m muacp.experiments.measures.lane_change_bound [SPEED] [LANE_WIDTH]`` prints it.
"""

from __future__ import annotations

import sys

import casadi as ca

from muacp.models.limits import Limits
from muacp.models.vehicle import VehicleGeometry


def min_lane_change_time(
    speed: float,
    lane_width: float,
    geometry: VehicleGeometry | None = None,
    limits: Limits | None = None,
    intervals: int = 200,
) -> float:
    """Shortest rest-to-rest lane change [s] at ``speed`` [m/s] over ``lane_width`` [m]."""
    geometry, limits = geometry or VehicleGeometry(), limits or Limits()
    lf, lr = geometry.lf, geometry.lr
    opti = ca.Opti()
    duration = opti.variable()
    x = opti.variable(3, intervals + 1)  # y [m], phi [rad], delta [rad]
    rate = opti.variable(1, intervals)  # d delta / dt [rad/s]
    h = duration / intervals

    def f(s, u):
        beta = ca.atan(lr / (lf + lr) * ca.tan(s[2]))
        return ca.vertcat(speed * ca.sin(s[1] + beta), speed / lr * ca.sin(beta), u)

    for k in range(intervals):
        s, u = x[:, k], rate[:, k]
        k1 = f(s, u)
        k2 = f(s + h / 2 * k1, u)
        k3 = f(s + h / 2 * k2, u)
        k4 = f(s + h * k3, u)
        opti.subject_to(x[:, k + 1] == s + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4))
    opti.subject_to(x[:, 0] == ca.DM([0.0, 0.0, 0.0]))
    opti.subject_to(x[:, intervals] == ca.DM([lane_width, 0.0, 0.0]))
    opti.subject_to(opti.bounded(-limits.ddelta_max, rate, limits.ddelta_max))
    opti.subject_to(opti.bounded(-limits.delta_max, x[2, :], limits.delta_max))
    opti.subject_to(opti.bounded(-limits.phi_max, x[1, :], limits.phi_max))
    opti.subject_to(duration >= 0.05)
    opti.minimize(duration)
    guess = 4.0 * (lane_width / (limits.ddelta_max * speed**2 / (lf + lr))) ** (1 / 3)
    opti.set_initial(duration, guess)
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes"})
    return float(opti.solve().value(duration))


def main(argv: list[str] | None = None) -> None:
    args = [float(a) for a in (sys.argv[1:] if argv is None else argv)]
    speed, width = (args + [15.0, 3.7][len(args) :])[:2]
    t = min_lane_change_time(speed, width)
    print(f"shortest rest-to-rest lane change at {speed:g} m/s over {width:g} m: {t:.2f} s")


if __name__ == "__main__":  # pragma: no cover
    main()
