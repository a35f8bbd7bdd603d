"""The optimal control problem of one vehicle, declared once: eq. (16) s.t. (7)-(9), (2)/(11), (14).

Both transcriptions read it from here: IPOPT over states, inputs, slacks and OBCA duals
(:mod:`muacp.planning.mpc`) and the sequential QP in the inputs alone
(:mod:`muacp.planning.sqp`).

* :class:`MPCSpec`: what is fixed when a solver is built (horizon ``N``, slots ``M``, step,
  geometry, limits, weights, model, solver knobs); equal specs share one compiled solver.
* :class:`MPCProblem`: what changes every step (initial state, previous input, reference,
  neighbour predictions and margins, road rows, speed cap, regularizer).
* :class:`MPCSolution`: what either solver returns.
* The cost of eq. (16), per step ``s``: :func:`tracking_cost`
  ``||z_s - z_ref,s||^2_Qz`` and :func:`input_cost` ``||u_s||^2_Qu + ||u_s - u_{s-1}||^2_Qdu``;
  the exact penalty :func:`soft_penalty` ``w (e + e^2)`` of the slacks ``e >= 0`` of the road
  rows and of the margins of eq. (14a) (:func:`soft_penalty_qp` its halved QP form); the
  motion regularizer of eq. (17), :func:`motion_cost` ``alpha_t ||z_hat_s - z_s||^2_W``, ``W``
  from :func:`regularizer_weights` (``planner.regularizer_norm``: the paper's unweighted
  norm ``W = I`` by default, ``Q_z``, or the lateral position alone).
* The bounds of eq. (7)-(9), from :class:`~muacp.models.limits.Limits`: :func:`input_bounds`
  (eq. 8), :func:`rate_bounds` (eq. 9, per step), :func:`state_bounds` (heading and speed,
  eq. 7) and :func:`speed_caps`; the road rows :func:`corner_row`.

The cost functions are written for CasADi symbols (per step) and for NumPy arrays; the SQP
evaluates the same sums over the whole horizon at once (:func:`horizon_cost`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from muacp.config import REGULARIZER_NORMS, Weights
from muacp.models.limits import Limits
from muacp.models.vehicle import VehicleGeometry

NO_REGULARIZER = (0.0, 1.0, 1.0)
"""``(alpha_t, g_a, g_delta)`` of a problem without the motion regularizer of eq. (17)."""


@dataclass(frozen=True)
class MPCSpec:
    """Everything fixed when an MPC is built; equal specs share one compiled solver.

    :param horizon: ``N`` [steps]
    :param slots: neighbour slots ``M`` [-]
    :param dt: step [s]
    :param geometry: the ego's geometry
    :param limits: actuator and state limits
    :param weights: cost weights
    :param model: ``exact`` or ``small_angle`` dynamics
    :param max_iter: IPOPT iteration limit [-]
    :param tol: IPOPT tolerance [-]
    :param deadline: IPOPT's wall-time limit per solve (``max_wall_time``) [s], None: none
    :param regularizer: include the motion regularizer ``alpha ||z_hat - z||^2_W`` (eq. 17)
    :param regularizer_weights: the diagonal ``W`` of its norm
        (:func:`regularizer_weights`) [-]
    :param curved: the road is curved: the dynamics are the curvilinear bicycle
        (:data:`muacp.models.vehicle.CURVED_MODELS`) with a curvature per step
        (:attr:`MPCProblem.curvature`)
    :param solver: ``fast`` or ``ipopt`` (IPOPT warm-started in primal and dual variables; for
        ``fast`` the fallback of :mod:`muacp.planning.sqp`) or
        ``reference`` (plain IPOPT, primal warm start only), the benchmark's baseline
    """

    horizon: int
    slots: int
    dt: float
    geometry: VehicleGeometry
    limits: Limits
    weights: Weights
    model: str = "exact"
    max_iter: int = 150
    tol: float = 1e-6
    deadline: float | None = None
    regularizer: bool = False
    solver: str = "fast"
    regularizer_weights: tuple[float, float, float, float] = (1.0, 1.0, 1.0, 1.0)
    curved: bool = False

    @property
    def block_x(self) -> int:
        """Decision variables per step block: ``u (2), z (4), e (1), sigma, gamma, mu``."""
        return 7 + 9 * self.slots

    @property
    def sigma_slice(self) -> slice:
        """Margin slacks of the ``M`` slots inside a step block."""
        return slice(7, 7 + self.slots)

    @property
    def gamma_slice(self) -> slice:
        """Ego duals ``gamma`` (4 per slot) inside a step block."""
        return slice(7 + self.slots, 7 + 5 * self.slots)

    @property
    def mu_slice(self) -> slice:
        """Neighbour duals ``mu`` (4 per slot) inside a step block."""
        return slice(7 + 5 * self.slots, 7 + 9 * self.slots)

    @property
    def block_g(self) -> int:
        """Constraints per step block."""
        return 10 + 4 * self.slots


@dataclass(frozen=True)
class MPCProblem:
    """What one solve is given, in the driving frame; the same for both solvers.

    :param z0: current state ``[x, y, phi, v]`` [m, m, rad, m/s]
    :param u_prev: previous input ``u_{t-1} = [a, delta]`` [m/s^2, rad]
    :param zref: ``(N+1, 4)`` reference
    :param nb_poses: ``(M, N, 3)`` neighbour poses ``[x, y, phi]`` for steps ``1..N``
    :param nb_half: ``(M, 2)`` neighbour half sizes [m]
    :param margins: ``(M, N)`` safety margins ``d_kj,t`` (eq. 21) [m]
    :param active: ``(M,)`` which slots hold a neighbour
    :param y_bounds: bounds on the centre's lateral position at heading 0 (the road edges
        less half the width); with a heading, on the corners (:func:`corner_row`) [m]
    :param v_cap: ``(N+1,)`` upper bounds on the speed over the horizon [m/s] (step 0
        unused), tighter than ``v_max`` behind uncooperative traffic; None for none
    :param regularizer: ``(alpha_t, g_a, g_delta)``: the motion regularizer's weight and the
        estimated response ratios of acceleration and steering (eq. 17) [-]
    :param curvature: ``(N,)`` curvature of the road's reference line under step ``s``'s
        start, in the driving frame [1/m]; read only by a ``curved`` spec (None: zeros)
    """

    z0: np.ndarray
    u_prev: np.ndarray
    zref: np.ndarray
    nb_poses: np.ndarray
    nb_half: np.ndarray
    margins: np.ndarray
    active: np.ndarray
    y_bounds: tuple[float, float]
    v_cap: np.ndarray | None = None
    regularizer: tuple[float, float, float] = NO_REGULARIZER
    curvature: np.ndarray | None = None

    def curvatures(self, horizon: int) -> np.ndarray:
        """:attr:`curvature` as ``(N,)`` floats (zeros when None)."""
        if self.curvature is None:
            return np.zeros(horizon)
        return np.asarray(self.curvature, dtype=float).reshape(horizon)


def model_step(spec: MPCSpec) -> Callable[..., Any]:
    """The dynamics of ``spec`` as ``step(z, u, k, kappa)``: the model of eq. (2)/(11), or on
    a curved road its curvilinear form with the curvature ``kappa[k]`` of step ``k``."""
    from muacp.models.vehicle import CURVED_MODELS, MODELS

    if spec.curved:
        curved = CURVED_MODELS[spec.model]
        return lambda z, u, k, kappa: curved(z, u, spec.geometry, spec.dt, kappa[k])
    plain = MODELS[spec.model]
    return lambda z, u, k, kappa: plain(z, u, spec.geometry, spec.dt)


TIMEOUT_STATUSES = (
    "Maximum_Iterations_Exceeded",
    "Maximum_WallTime_Exceeded",
    "Maximum_CpuTime_Exceeded",
    "User_Requested_Stop",
    "deadline",
)
"""Statuses of a solve stopped by its iteration or time limit: IPOPT's (``User_Requested_Stop``:
by the planning call's deadline, :class:`muacp.planning.mpc.WallClockStop`) and the fast
path's stop at that deadline (:data:`muacp.planning.sqp.DEADLINE`)."""


@dataclass(frozen=True)
class MPCSolution:
    """One solve, by either solver.

    :param states: ``(N+1, 4)`` planned states (driving frame)
    :param inputs: ``(N, 2)`` planned inputs
    :param success: the solver accepted its plan
    :param status: the solver's return status (IPOPT's, or the SQP's, ``:soft`` appended
        when a margin is relaxed)
    :param iterations: solver iterations
    :param cost: objective value
    :param x: IPOPT's full decision vector, for the next warm start (None from the SQP)
    :param lam_x: IPOPT's bound multipliers (None from the SQP)
    :param lam_g: IPOPT's constraint multipliers (None from the SQP)
    """

    states: np.ndarray
    inputs: np.ndarray
    success: bool
    status: str
    iterations: int
    cost: float
    x: np.ndarray | None = None
    lam_x: np.ndarray | None = None
    lam_g: np.ndarray | None = None

    @property
    def soft(self) -> bool:
        """The plan relaxes a margin (the SQP's ``:soft`` flag)."""
        return self.status.endswith(":soft")

    @property
    def timed_out(self) -> bool:
        """The solve stopped at a limit without a plan: IPOPT at its iteration cap
        (``solver.max_iter``) or its wall time, either solver at the planning call's
        deadline (``solver.deadline``)."""
        return self.status in TIMEOUT_STATUSES


# -- eq. (16): cost --------------------------------------------------------------------------
def tracking_cost(z: Any, zref: Any, q_z: Any) -> Any:
    """``||z - z_ref||^2_Qz`` of one step, ``Q_z`` the diagonal ``q_z`` (CasADi)."""
    return ca.dot(q_z, (z - zref) ** 2)


def input_cost(u: Any, u_last: Any, q_u: Any, q_du: Any) -> Any:
    """``||u||^2_Qu + ||u - u_last||^2_Qdu`` of one step (CasADi)."""
    return ca.dot(q_u, u**2) + ca.dot(q_du, (u - u_last) ** 2)


def horizon_cost(
    err: np.ndarray, u: np.ndarray, du: np.ndarray, weights: tuple[np.ndarray, ...]
) -> float:
    """Eq. (16) summed over the horizon on stacked vectors (NumPy): ``err`` the ``4N``
    tracking errors, ``u`` the ``2N`` inputs, ``du`` their ``2N`` differences, ``weights``
    the diagonals ``(Q_z, Q_u, Q_du)`` tiled to those lengths."""
    w_z, w_u, w_du = weights
    return float(err @ (w_z * err) + u @ (w_u * u) + du @ (w_du * du))


def regularizer_weights(norm: str, q_z: tuple[float, ...]) -> tuple[float, float, float, float]:
    """The diagonal ``W`` of the motion regularizer's norm ``||z_hat - z||^2_W`` (eq. 17):
    ``unweighted`` ``W = I`` (the paper's ``||z_hat - z||^2``, metres, radians and m/s
    alike), ``q_weighted`` ``W = Q_z`` (the tracking weights of eq. 16), ``lateral``
    ``W = diag(0, 1, 0, 0)`` (only the lateral position the grip loss costs, not the
    longitudinal one).

    :raises ValueError: an unknown ``norm``
    """
    if norm == "unweighted":
        return (1.0, 1.0, 1.0, 1.0)
    if norm == "q_weighted":
        w = tuple(float(q) for q in q_z)
        return (w[0], w[1], w[2], w[3])
    if norm == "lateral":
        return (0.0, 1.0, 0.0, 0.0)
    raise ValueError(f"regularizer_norm: must be one of {', '.join(REGULARIZER_NORMS)}")


def motion_cost(z_hat: Any, z: Any, w: Any) -> Any:
    """``||z_hat - z||^2_W`` of one step, ``W`` the diagonal ``w`` (CasADi; the SQP sums
    the same over the horizon with ``w`` tiled, :meth:`muacp.planning.sqp.FastMPC._objective`)."""
    return ca.dot(w, (z_hat - z) ** 2)


def soft_penalty(weight: float, slack: Any, total: Callable[[Any], Any] | None = None) -> Any:
    """The exact penalty ``w (e + e^2)`` of slacks ``e >= 0``, summed by ``total`` (e.g.
    ``np.sum``) when given. With ``w`` above the constraint's multiplier the soft constraint
    holds whenever it can (road rows, eq. 14a's margins)."""
    terms = slack + slack**2
    return weight * (terms if total is None else total(terms))


def soft_penalty_qp(weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`soft_penalty` as the diagonal Hessian and gradient of a QP in the slacks,
    halved as a Gauss-Newton QP is: ``1/2 e' diag(w) e + (w/2)' e``."""
    return weights, 0.5 * weights


# -- eq. (7)-(9): bounds ----------------------------------------------------------------------
def input_bounds(limits: Limits) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (8): ``[a_min, -delta_max] <= u <= [a_max, delta_max]`` [m/s^2, rad]."""
    return (
        np.array([limits.a_min, -limits.delta_max]),
        np.array([limits.a_max, limits.delta_max]),
    )


def rate_bounds(limits: Limits, dt: float) -> np.ndarray:
    """Eq. (9) per step: ``|u_s - u_{s-1}| <= [da_max, ddelta_max dt]`` [m/s^2, rad]."""
    return np.array([limits.da_max, limits.ddelta_max * dt])


def state_bounds(limits: Limits) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (7) on heading and speed: ``[-phi_max, 0] <= [phi, v] <= [phi_max, v_max]``."""
    return np.array([-limits.phi_max, 0.0]), np.array([limits.phi_max, limits.v_max])


def speed_caps(limits: Limits, v_cap: np.ndarray | None, horizon: int) -> np.ndarray:
    """Upper bounds ``(N,)`` on the speed of steps ``1..N`` [m/s]: ``v_max``, or the cap
    behind traffic where it is tighter."""
    if v_cap is None:
        return np.full(horizon, limits.v_max)
    return np.minimum(limits.v_max, np.asarray(v_cap, float)[1:])


def corner_row(y, phi, side, geometry: VehicleGeometry):
    """A road-edge row, linear in the state: ``y + side (L/2) phi`` (``side`` +-1), bounded
    by the centre's bounds at heading 0 (``y_lo <= . <= y_hi``, the edges less half the
    width). The two rows per edge hold the footprint's corners, not only its centre, on the
    road: the outermost corner reaches ``(L/2)|sin(phi)| - (W/2)(1 - cos(phi))`` beyond
    ``y -+ W/2``, no more than ``(L/2)|phi|``, for any ``|phi| < pi/2`` (conservative by
    ``(L/2)(|phi| - |sin phi|) + (W/2)(1 - cos phi)``: 3 cm at 0.25 rad, 24 cm at the 0.6 rad
    heading limit, for a 4.5 m x 1.8 m car); linear rows cost IPOPT no curvature."""
    return y + side * (geometry.length / 2) * phi
