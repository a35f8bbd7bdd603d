"""How a vehicle's planner is set up: its task, and one frozen object with all it is told once.

As nuplan-devkit's planner initialization: :class:`PlannerSetup` holds the task, the road,
the limits of eq. (7)-(9), the weights of eq. (16), the planner and solver settings, the
step, the number of OBCA slots ``M`` of eq. (14) and the method's profile (Table I);
:func:`muacp.planning.factory.make_planners` builds one per vehicle from the scenario.
"""

from __future__ import annotations

from dataclasses import dataclass

from muacp.config import FormationSettings, PlannerSettings, SolverSettings, Weights
from muacp.models.limits import Limits
from muacp.models.road import Road
from muacp.models.vehicle import VehicleGeometry
from muacp.planning.problem import MPCSpec, regularizer_weights
from muacp.planning.profiles import PROFILES, MethodProfile
from muacp.uncertainty.settings import TrackingSettings


@dataclass(frozen=True)
class VehicleTask:
    """What a vehicle's planner is told once: who it is and what it must do.

    :param id: the ego vehicle
    :param role: ``LV`` or ``FV``
    :param leader: id of the fleet's LV (itself for an LV)
    :param slot: formation slot behind the LV (0 for the LV)
    :param target_y: centre of the target lane, global frame [m]
    :param direction: ``+1`` or ``-1``, driving direction of the fleet
    :param cruise_speed: the LV's cruise speed [m/s]
    :param geometry: the ego's geometry
    :param cooperative: ids of every vehicle of the scenario's fleets (the rest is traffic)
    :param lane_width: width of the target lane [m]
    :param fleet: the FVs of its fleet in their nominal slot order (front first)
    """

    id: str
    role: str
    leader: str
    slot: int
    target_y: float
    direction: int
    cruise_speed: float
    geometry: VehicleGeometry
    cooperative: frozenset[str] = frozenset()
    lane_width: float = 3.7
    fleet: tuple[str, ...] = ()


@dataclass(frozen=True)
class PlannerSetup:
    """Everything a vehicle's RC-MPC planner is set up from.

    :param task: the vehicle's task
    :param road: the road
    :param limits: actuator and state limits, eq. (7)-(9)
    :param weights: cost weights, eq. (16)
    :param planner: planner behaviour
    :param solver: how the MPC is solved
    :param dt: step [s]
    :param slots: OBCA neighbour slots ``M`` (at least 1 is built) [-]
    :param profile: the method (Table I): MUACP, TCM or SEM
    :param regularizer: the scenario has rain, so the motion regularizer of eq. (17) is
        built (used when the profile asks for it)
    :param formation: slot spacing and gap acceptance of the formation manager
    :param tracking: the per-target Kalman filter and margin of a method that tracks
        (``cov``)
    :param rain_ref: the scenario's reference heavy rain ``weather.rain_ref`` [mm/h], where
        ``alpha_t = alpha`` unless ``planner.alpha_rain`` says otherwise
    :param anonymous: the sensor reports no ids: the planner associates its boxes to its
        own tracks (:mod:`muacp.uncertainty.association`)
    """

    task: VehicleTask
    road: Road
    limits: Limits
    weights: Weights
    planner: PlannerSettings
    solver: SolverSettings
    dt: float
    slots: int
    profile: MethodProfile = PROFILES["muacp"]
    regularizer: bool = False
    formation: FormationSettings = FormationSettings()
    tracking: TrackingSettings = TrackingSettings()
    rain_ref: float = 50.0
    anonymous: bool = False

    @property
    def alpha_rain(self) -> float:
        """Rain rate at which the regularizer's ``alpha_t = alpha`` [mm/h]:
        ``planner.alpha_rain``, else the reference heavy rain ``rain_ref``."""
        given = self.planner.alpha_rain
        return self.rain_ref if given is None else given

    def mpc_spec(self) -> MPCSpec:
        """The spec the vehicle's MPC solvers are built (or shared) from."""
        return MPCSpec(
            horizon=self.planner.horizon,
            slots=max(self.slots, 1),
            dt=self.dt,
            geometry=self.task.geometry,
            limits=self.limits,
            weights=self.weights,
            model=self.planner.model,
            max_iter=self.solver.max_iter,
            tol=self.solver.tol,
            deadline=self.solver.deadline,
            regularizer=self.regularizer and self.profile.motion_regularizer,
            solver=self.solver.name,
            regularizer_weights=regularizer_weights(
                self.planner.regularizer_norm, self.weights.q_z
            ),
            curved=self.road.curved,
        )
