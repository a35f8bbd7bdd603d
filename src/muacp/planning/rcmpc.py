"""The regularized cooperative MPC planner of one vehicle (paper Fig. 2, eq. 16-17, SPEC 3-5).

Each step the vehicle runs the pipeline of Fig. 2, one part per job:

1. its neighbour set (:mod:`muacp.planning.neighbours`): the method's world view
   (:mod:`muacp.planning.world`), the tracks that can matter, their predictions over the
   horizon (broadcast plans when the V2V link delivered them or, after a loss, the last
   plan heard, else constant velocity), margins ``d_kj = d_min + (1 - rho_kj) d_max``
   (eq. 21) plus, towards the vehicle ahead in the lane, a time headway and the distance to
   brake down to its speed, and the ``M`` OBCA slots; a method that tracks (``cov``) owns a
   Kalman filter per target (:class:`muacp.uncertainty.tracking.Tracker`) and takes its
   margins from its covariances instead of eq. (21);
2. its reference from the LV's broadcast (:mod:`muacp.planning.reference`); behind a vehicle
   that is not in the scenario's fleets (uncontrolled traffic, whose plan nobody knows) in
   its lane or its target lane, the reference speed and the MPC's speed bound are capped by
   the Intelligent Driver Model, so the short horizon does not meet a slower car too late (no
   such cap exists without traffic, as in all of the paper's scenarios);
3. its MPC problem (:mod:`muacp.planning.problem`), with the motion regularizer's weight
   ``alpha_t = alpha r_t / alpha_rain`` of eq. (17) (``alpha_rain`` the scenario's
   reference heavy rain ``weather.rain_ref`` unless ``planner.alpha_rain`` is set), solved by
   the solver chain
   (:mod:`muacp.planning.chain`: fast path, IPOPT fallback and hold, warm starts), an
   IPOPT fallback stopped at the call's deadline;
4. the safety layer (:mod:`muacp.planning.safety`): the pre-collision check, and the backup
   plan when it predicts a collision or the solver failed; when the ego's body already
   overlaps a neighbour's ahead or level with it (a start that is a collision), the call
   goes from its neighbour set straight to the backup (``backup:collision``, detail
   ``overlap``): no formation step, reference or solve, and the slot order kept.

The whole call, the optimizer's part included, ends within ``solver.deadline``
(:mod:`muacp.planning.chain`): time is read on the solver chain's clock from the call's
start, so the pipeline before the solve spends the optimizer's budget.

A method without V2V (SEM, :attr:`muacp.planning.profiles.MethodProfile.cooperative` false)
drops every message it is delivered before step 1, so no part of it hears one: not its
world view, not its formation layer (the LV's slot order, the senders' states).

It never raises for a well-formed input: failures are statuses in the output.
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from muacp.models.frames import to_global, to_local
from muacp.planning.chain import ChainResult, SolverChain
from muacp.planning.curved import anchors, horizon_curvature, stage_poses
from muacp.planning.interface import Planner, PlannerInput, PlannerOutput, PlanStatus
from muacp.planning.lane_ends import closure_neighbours, end_speed_cap
from muacp.planning.neighbours import (
    Neighbours,
    SlotAssigner,
    observe,
    predict_tracks,
    reach,
    safety_margin,
    traffic_ahead,
    with_headway,
)
from muacp.planning.platoon import PlatoonRole
from muacp.planning.problem import MPCProblem, MPCSolution
from muacp.planning.reference import (
    ReferenceSettings,
    cruise_slot,
    following_speed,
    following_time_constant,
    in_lane_ahead,
    lateral_start,
    nearer_slot,
    reference,
)
from muacp.planning.safety import OVERLAP, BackupSettings, SafetyLayer
from muacp.planning.setup import PlannerSetup, VehicleTask
from muacp.planning.world import MessageScreen, PlanMemory
from muacp.uncertainty.association import Associator
from muacp.uncertainty.motion import MismatchEstimator

if TYPE_CHECKING:  # filterpy is an extra: the tracker is imported where it is built
    from muacp.uncertainty.tracking import Tracker

__all__ = ["RCMPCPlanner", "VehicleTask", "PlannerSetup", "predict_tracks", "safety_margin"]

REST_SPEED = 0.05
"""Speed below which a vehicle is at rest [m/s]."""
CAP_TOLERANCE = 0.05
"""Slack of the MPC's speed bound above the IDM cap behind traffic [m/s]."""
DEADLINE_RESERVE = 0.005
"""What of the planning call's deadline is kept for the safety check after the solve [s]."""
_FAILED = MPCSolution(np.zeros((0, 4)), np.zeros((0, 2)), False, "fault:planner", 0, np.nan)
"""The solution of an optimizer forced to fail (:meth:`RCMPCPlanner.plan_failed`)."""
_OVERLAPPING = MPCSolution(np.zeros((0, 4)), np.zeros((0, 2)), False, OVERLAP, 0, np.nan)
"""The solution of a call whose ego body overlaps a neighbour's: no solver ran."""


def at_rest(u_prev: np.ndarray, z0: np.ndarray) -> np.ndarray:
    """The previous input the rate limits of eq. (9) start from: at rest a braking command
    decelerates nothing (the brake holds the car), so it counts as ``a = 0``; otherwise a
    backup's braking at rest would leave no plan that starts within the rate limit and
    keeps ``v >= 0``, and the vehicle would stay stopped for good."""
    if z0[3] <= REST_SPEED and u_prev[0] < 0.0:
        return np.array([0.0, u_prev[1]])
    return u_prev


class RCMPCPlanner(Planner):
    """The per-vehicle RC-MPC planner; ``setup.profile`` makes it MUACP, TCM or SEM
    (Table I)."""

    method = "muacp"

    def __init__(self, setup: PlannerSetup) -> None:
        task, st = setup.task, setup.planner
        self.setup = setup
        self.profile = setup.profile
        self.method = setup.profile.name
        self.task = task
        self.road = setup.road
        self.limits = setup.limits
        self.settings = st
        self.dt = setup.dt
        self.spec = setup.mpc_spec()
        self.chain = SolverChain(self.spec, setup.solver)
        self.slots = SlotAssigner(self.spec.slots, st.neighbour_range, st.slot_rank)
        self.safety = SafetyLayer(
            BackupSettings(task.geometry, setup.limits, setup.dt, st.horizon, st.backup_decel),
            setup.road,
            task.direction,
            st.check_steps,
            st.check_tolerance,
        )
        self.reference = ReferenceSettings.of(st, task.geometry, setup.limits, setup.dt)
        self._reach = reach(st, setup.limits.v_max, setup.dt)
        self.platoon = PlatoonRole(
            task,
            setup.road,
            setup.formation,
            st.formation_gap,
            (st.gap_time_constant, st.slot_catch_up),
            -setup.limits.a_min if setup.formation.closing else None,
        )
        self.y_target = to_local(np.array([0.0, task.target_y, 0.0, 0.0]), task.direction)[1]
        self._lateral: tuple[float, float, float] | None = None
        self._last_plan: np.ndarray | None = None  # driving frame, anchors a curved road's stages
        self.estimator = MismatchEstimator(task.geometry, setup.dt, st.feedback_window)
        self.memory = PlanMemory(st.plan_memory)
        self.screen = MessageScreen(task.id, setup.limits, setup.dt)
        self.associator = Associator(task.id, setup.dt) if setup.anonymous else None
        self.tracker: Tracker | None = None
        if setup.profile.tracking:  # filterpy is an extra: imported only when it is used
            from muacp.uncertainty.tracking import Tracker

            self.tracker = Tracker(setup.tracking, setup.dt)

    def _plan(self, inp: PlannerInput) -> PlannerOutput:
        return self._step(inp, solve=True)

    def _plan_failed(self, inp: PlannerInput) -> PlannerOutput:
        """The whole pipeline but the optimizer, which is taken to have failed: the safety
        layer takes the backup plan (``backup:solver``, detail ``fault:planner``)."""
        return self._step(inp, solve=False)

    def _step(self, inp: PlannerInput, solve: bool) -> PlannerOutput:
        started = self.chain.clock()
        task, st = self.task, self.settings
        if not self.profile.cooperative:  # SEM has no V2V at all (SPEC 6): nor its formation
            inp = replace(inp, messages=())
        inp, rejected = self.screen.screen(inp)
        if self.associator is not None:  # boxes without ids: own tracks, bound by V2V
            dets, msgs = self.associator.step(inp.step, inp.ego, inp.detections, inp.messages)
            inp = replace(inp, detections=dets, messages=msgs)
        z0 = to_local(np.asarray(inp.ego, dtype=float), task.direction)
        u_prev = np.asarray(inp.last_input, dtype=float)
        ratios = self.estimator.update(inp.ego, u_prev)
        u_prev = at_rest(u_prev, z0)
        nbrs = observe(inp, task, self.profile, st, self._reach, self.dt, self.memory, self.tracker)
        if solve and self.safety.overlaps(z0, nbrs):  # a collision already: the backup at once
            order, bounds = self.platoon.order, None
            result = ChainResult(_OVERLAPPING, "", False, 0.0)
        else:
            order, bounds, nbrs, result = self._solve(
                inp, (z0, u_prev, ratios), nbrs, solve, started
            )
        sol = result.solution
        outcome, states, inputs = self.safety.check(sol, z0, u_prev, nbrs, bounds)
        status = PlanStatus(
            outcome=outcome,
            solver=result.solver,
            fallback=result.fallback,
            soft=sol.soft,
            detail=sol.status,
        )
        self.chain.remember(sol, status.backup)
        self._last_plan = states
        return PlannerOutput(
            control=inputs[0].copy(),
            trajectory=to_global(states, task.direction),
            inputs=inputs,
            status=status,
            iterations=sol.iterations,
            margins={d.id: float(nbrs.margins[i, 0]) for i, d in enumerate(nbrs.detections)},
            formation=order,
            solve_time_s=result.solve_time_s,
            rejected=rejected,
        )

    def _solve(
        self,
        inp: PlannerInput,
        ego_state: tuple[np.ndarray, np.ndarray, np.ndarray],
        nbrs: Neighbours,
        solve: bool,
        started: float,
    ) -> tuple[tuple[str, ...], tuple[float, float], Neighbours, ChainResult]:
        """Steps 1-3 after the neighbour set: the slot order, the lane corridor's bounds,
        the neighbours with their headway margins and the solver chain's result (``solve``
        false: an optimizer forced to fail); ``ego_state`` is ``(z0, u_prev, ratios)``."""
        task, st = self.task, self.settings
        z0, u_prev, ratios = ego_state
        order = self.platoon.update_order(inp, nbrs)
        goal = self.platoon.lateral_goal(z0, nbrs, st.horizon, self.dt)
        corridor = self.platoon.corridor(z0, goal)
        zref, v_cap = self._reference(z0, u_prev, nbrs, goal)
        form = self.setup.formation
        brake = -self.limits.a_min if form.closing else None
        ego = (task.geometry.width, float(z0[3]))
        nbrs = with_headway(nbrs, zref, ego, form.headway, brake)
        if self.road.lane_ends:  # the map: past a lane's end, a static box; stop before it
            nbrs, v_cap = self._lane_ends(inp, z0, nbrs, v_cap)
        slots = self.slots.fill(inp.ego, z0, nbrs, st.horizon, zref)
        poses, curvature = slots.poses, None
        if self.road.curved:  # curvature under the horizon, neighbours in stage frames
            arcs = anchors(z0, self._last_plan, st.horizon, self.dt)
            poses = stage_poses(self.road, task.direction, slots.poses, arcs, slots.active)
            curvature = horizon_curvature(self.road, task.direction, arcs)
        rain = inp.rain_rate / self.setup.alpha_rain
        alpha = st.alpha * rain if self.spec.regularizer else 0.0
        problem = MPCProblem(
            z0=z0,
            u_prev=u_prev,
            zref=zref,
            nb_poses=poses,
            nb_half=slots.half,
            margins=slots.margins,
            active=slots.active,
            y_bounds=corridor.bounds,
            v_cap=None if v_cap is None else v_cap + CAP_TOLERANCE,
            regularizer=(alpha, float(ratios[0]), float(ratios[1])),
            curvature=curvature,
        )
        if solve:
            result = self.chain.solve(problem, slots.changed, self._until(started))
        else:
            result = ChainResult(_FAILED, "", False, 0.0)
        return order, corridor.bounds, nbrs, result

    def _lane_ends(
        self, inp: PlannerInput, z0: np.ndarray, nbrs: Neighbours, v_cap: np.ndarray | None
    ) -> tuple[Neighbours, np.ndarray | None]:
        """The neighbours with the boxes of the lane ends in reach, and the speed cap with the
        stopping cap before the end of the ego's lane (:mod:`muacp.planning.lane_ends`)."""
        task, st = self.task, self.settings
        ego = np.asarray(inp.ego, float)
        nbrs = closure_neighbours(self.road, task.direction, ego, nbrs, self._reach, st.d_min)
        cap = end_speed_cap(
            self.road, task.direction, z0, st.horizon, self.dt, task.geometry, st.d_min,
            -self.limits.a_min,
        )  # fmt: skip
        if cap is None:
            return nbrs, v_cap
        return nbrs, cap if v_cap is None else np.minimum(v_cap, cap)

    def _until(self, started: float) -> float | None:
        """The instant (on the chain's clock) every solver must stop at: the deadline after
        the call ``started``, less what the safety check after the solve needs."""
        deadline = self.setup.solver.deadline
        return None if deadline is None else started + max(deadline - DEADLINE_RESERVE, 0.0)

    def _reference(
        self, z0: np.ndarray, u_prev: np.ndarray, nbrs: Neighbours, goal: int
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """The ``(N+1, 4)`` reference (driving frame) towards the centre of lane ``goal``
        and the IDM speed cap ``(N+1,)`` behind traffic [m/s] (None without traffic
        ahead)."""
        slot_x, slot_v, following = self._slot_trajectory(z0, nbrs)
        tau = None
        if following and self.setup.formation.closing:
            tau = following_time_constant(
                self.settings.gap_time_constant,
                float(z0[3]),
                -self.limits.a_min,
                self.settings.horizon * self.dt,
            )
        y_goal = to_local(
            np.array([0.0, self.road.lane_centre(goal), 0.0, 0.0]), self.task.direction
        )[1]
        v_cap = None
        ahead = traffic_ahead(self.task, z0, self.y_target, nbrs)
        if ahead is not None:
            v_des = float(max(slot_v.max(), z0[3]))
            v_cap = following_speed(
                float(z0[3]), float(u_prev[0]), v_des, *ahead, len(slot_v), self.dt, self.limits
            )
        start = lateral_start(
            z0, u_prev[1], self._lateral, self.task.geometry, self.settings.reference_reset
        )
        zref, self._lateral = reference(
            z0, start, y_goal, slot_x, slot_v, self.reference, v_cap, tau
        )
        return zref, v_cap

    def _slot_trajectory(
        self, z_loc: np.ndarray, nbrs: Neighbours
    ) -> tuple[np.ndarray, np.ndarray, bool]:
        """The slot's ``x`` and ``v`` over the horizon (driving frame), from the leader's
        predicted states, but never ahead of the slot behind the predecessor (the fleet
        member in view with the nearest earlier slot) when that one is ahead, in whatever
        lane (:func:`nearer_slot`: an FV beside its slot waits behind a predecessor that is
        short of its own instead of beside it); when the leader is unknown this step (out
        of sight, its messages lost), behind the predecessor wherever it is (a CACC
        following its predecessor); with neither, at the ego's own speed. The flag says
        whether the predecessor is ahead in the ego's lane. Along the stretch schedule the
        slot moves at :meth:`PlatoonRole.slot_rate` relative to the LV over the horizon, and
        the slot behind the predecessor at the difference of the two rates."""
        n, tau = self.settings.horizon, self.settings.gap_time_constant
        if self.task.role == "LV":
            x, v = cruise_slot(z_loc[0], z_loc[3], self.task.cruise_speed, n + 1, self.dt, tau)
            return x, v, False
        behind, before, in_lane = None, False, False
        times = np.arange(n + 1) * self.dt
        rate = self.platoon.slot_rate()  # along the stretch schedule, held over the horizon
        ahead = self.platoon.predecessor(nbrs)
        if ahead is not None:
            rank, states, width = ahead
            v = states[:, 3]
            spacing = self.platoon.slot_offset(v) - self.platoon.slot_offset(v, rank)
            drift = rate - self.platoon.slot_rate(rank)
            behind = states[:, 0] - spacing + drift * times, v + drift
            before = bool(states[0, 0] > z_loc[0])
            in_lane = in_lane_ahead(z_loc, self.task.geometry.width, states[0], width)
        leader = nbrs.leader
        if leader is not None:
            lead_x, lead_v = leader[:, 0], leader[:, 3]
            slot = lead_x - self.platoon.slot_offset(lead_v) + rate * times, lead_v + rate
            return (*(nearer_slot(slot, behind) if before else slot), in_lane)
        if behind is not None:
            return (*behind, in_lane)
        return (*cruise_slot(z_loc[0], z_loc[3], z_loc[3], n + 1, self.dt, tau), False)
