"""The regularized cooperative MPC planner of one vehicle (paper eq. 16-17, SPEC 3-5).

Each step the vehicle

1. predicts every known neighbour over the horizon: with the neighbour's broadcast plan when
   the V2V link delivered it (shifted one step), else at constant velocity from its box;
2. gives the ``M`` nearest neighbours within range an OBCA slot (a neighbour keeps its slot
   while it stays selected; vehicles beyond the range, and beyond what the pre-collision
   check could meet, are not predicted at all), with margin
   ``d_kj = d_min + (1 - rho_kj) d_max`` (eq. 21);
3. builds its reference from the LV's broadcast (:mod:`muacp.planning.reference`); behind
   a vehicle that is not in the scenario's fleets (uncontrolled traffic, whose plan nobody
   knows) in its lane or its target lane, the reference speed and the MPC's speed bound are
   capped by the Intelligent Driver Model, so the short horizon does not meet a slower car
   too late (no such cap exists without traffic, as in all of the paper's scenarios);
4. solves its MPC (:mod:`muacp.planning.mpc`), warm-started from the shifted last solution;
   with ``solver: fast`` the sequential QP of :mod:`muacp.planning.sqp` first; when it
   fails, IPOPT answers and keeps answering for ``fallback_hold`` steps;
5. runs the pre-collision check and falls back to the backup plan when it predicts a collision
   or when the solver failed (:mod:`muacp.planning.safety`).

It never raises for a well-formed input: failures are statuses in the output.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np

from muacp.config import PlannerSettings, Weights
from muacp.models.frames import local_bounds, to_global, to_local
from muacp.models.limits import Limits
from muacp.models.prediction import constant_velocity
from muacp.models.road import Road
from muacp.models.vehicle import VehicleGeometry, exact_step
from muacp.planning.interface import Outcome, Planner, PlannerInput, PlannerOutput, PlanStatus
from muacp.planning.mpc import OBCAMPC, MPCSolution, MPCSpec
from muacp.planning.obca import dual_guess
from muacp.planning.reference import cruise_slot, following_speed, lateral_start, reference
from muacp.planning.safety import backup_plan, margin_shortfall
from muacp.planning.sqp import FastMPC
from muacp.planning.world import PROFILES, MethodProfile, world_view
from muacp.sensing import Detection
from muacp.uncertainty.communication import FusedTrack
from muacp.uncertainty.motion import MismatchEstimator

CAP_TOLERANCE = 0.05
"""Slack of the MPC's speed bound above the IDM cap behind traffic [m/s]."""
FAR_AWAY = 1.0e3
"""Distance behind the ego at which unused slots park their (ignored) neighbour [m]."""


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
    :param lane_width: width of a lane [m]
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


def safety_margin(confidence: float | np.ndarray, d_min: float, d_max: float) -> float | np.ndarray:
    """Eq. (21) / (newmargin): ``d = d_min + (1 - rho) d_max`` [m]."""
    return d_min + (1.0 - np.clip(confidence, 0.0, 1.0)) * d_max


def predict_tracks(tracks: list[FusedTrack], steps: int, dt: float) -> np.ndarray:
    """``(J, steps+1, 4)`` global predictions of the tracks for ``0..steps`` from now: a
    plan broadcast one step ago, shifted one step (its first row is the past) and continued
    at constant velocity past its end; constant velocity from the box when there is none."""
    out = np.zeros((len(tracks), steps + 1, 4))
    if not tracks:
        return out
    known = [
        t.plan[1 : steps + 2] if t.plan is not None and len(t.plan) > 1 else None for t in tracks
    ]
    last = np.array(
        [t.detection.state if k is None else k[-1] for t, k in zip(tracks, known, strict=True)],
        dtype=float,
    )
    ahead = constant_velocity(last, steps, dt)  # from each track's last known state
    for j, k in enumerate(known):
        start = 0 if k is None else len(k) - 1
        out[j, start:] = ahead[j, : steps + 1 - start]
        if k is not None:
            out[j, : len(k)] = k
    return out


class RCMPCPlanner(Planner):
    """The per-vehicle RC-MPC planner; ``profile`` makes it MUACP, TCM or SEM (Table I)."""

    method = "muacp"

    def __init__(
        self,
        task: VehicleTask,
        road: Road,
        limits: Limits,
        weights: Weights,
        settings: PlannerSettings,
        dt: float,
        slots: int,
        profile: MethodProfile = PROFILES["muacp"],
        regularizer: bool = False,
    ) -> None:
        self.profile = profile
        self.method = profile.name
        self.task = task
        self.road = road
        self.limits = limits
        self.settings = settings
        self.dt = dt
        self.spec = MPCSpec(
            horizon=settings.horizon,
            slots=max(slots, 1),
            dt=dt,
            geometry=task.geometry,
            limits=limits,
            weights=weights,
            model=settings.model,
            max_iter=settings.max_iter,
            tol=settings.tol,
            regularizer=regularizer and profile.motion_regularizer,
            solver=settings.solver,
        )
        self.mpc = OBCAMPC(self.spec)
        self.fast = FastMPC(self.spec) if settings.solver == "fast" else None
        # a fallback with no IPOPT multipliers to start from is solved cold (plain IPOPT):
        # warm-start options without multipliers made IPOPT fail, and the backup follow
        self.cold = OBCAMPC(replace(self.spec, solver="reference")) if self.fast else None
        self._last_inputs: np.ndarray | None = None
        self._hold = 0  # steps left on IPOPT after the fast path failed
        half_w = task.geometry.width / 2
        lo, hi = local_bounds(road.carriageway(task.direction), task.direction)
        self.y_bounds = (lo + half_w, hi - half_w)
        self._last: MPCSolution | None = None
        self._slot_ids: list[str | None] = [None] * self.spec.slots
        self._slot_changed = [True] * self.spec.slots
        self._lateral: tuple[float, float, float] | None = None
        self.estimator = MismatchEstimator(task.geometry, dt, settings.feedback_window)

    # -- prediction and slots ------------------------------------------------------------
    def _relevant(self, view: dict[str, FusedTrack], ego: np.ndarray) -> dict[str, FusedTrack]:
        """The tracks that can matter this step: within the neighbour range, or within what
        two vehicles at ``v_max`` close in the pre-collision check's steps (whichever is
        larger), and the fleet's leader (its plan makes the reference)."""
        st = self.settings
        reach = max(st.neighbour_range, 2.0 * self.limits.v_max * st.check_steps * self.dt + 20.0)
        if not view:
            return view
        where = np.array([track.detection.state[:2] for track in view.values()])
        near = np.hypot(*(where - ego[:2]).T) <= reach
        return {
            vid: track
            for (vid, track), ok in zip(view.items(), near, strict=True)
            if ok or vid == self.task.leader
        }

    def _assign_slots(self, ego: np.ndarray, dets: tuple[Detection, ...]) -> list[int | None]:
        """Indices into ``dets`` per slot: nearest within range, stable over steps."""
        where = np.array([d.state[:2] for d in dets]).reshape(-1, 2)
        dist = np.hypot(*(where - ego[:2]).T)
        order = np.argsort(dist, kind="stable")  # nearest first, ties in detection order
        chosen = [int(i) for i in order if dist[i] <= self.settings.neighbour_range]
        chosen = chosen[: self.spec.slots]
        ids = {dets[i].id: i for i in chosen}
        slots: list[int | None] = [None] * self.spec.slots
        for j, vid in enumerate(self._slot_ids):
            if vid in ids:
                slots[j] = ids.pop(vid)
        free = [j for j in range(self.spec.slots) if slots[j] is None]
        for j, i in zip(free, ids.values(), strict=False):
            slots[j] = i
        new_ids = [dets[i].id if i is not None else None for i in slots]
        self._slot_changed = [a != b for a, b in zip(new_ids, self._slot_ids, strict=True)]
        self._slot_ids = new_ids
        return slots

    # -- reference -------------------------------------------------------------------------
    def _slot_trajectory(
        self, z_loc: np.ndarray, leader: np.ndarray | None
    ) -> tuple[np.ndarray, ...]:
        """The slot's ``x`` and ``v`` over the horizon, from the leader's predicted states
        ``leader`` (driving frame; None when the leader is unknown this step)."""
        n, tau = self.settings.horizon, self.settings.gap_time_constant
        cruise = self.task.cruise_speed
        if self.task.role == "LV":
            return cruise_slot(z_loc[0], z_loc[3], cruise, n + 1, self.dt, tau)
        if leader is None:  # the leader is unknown this step: keep the speed
            return cruise_slot(z_loc[0], z_loc[3], z_loc[3], n + 1, self.dt, tau)
        x = leader[:, 0] - self.task.slot * self.settings.formation_gap
        return x, leader[:, 3]

    def _traffic_cap(
        self,
        z0: np.ndarray,
        a0: float,
        y_target: float,
        dets: tuple[Detection, ...],
        preds: list[np.ndarray],
        slot_v: np.ndarray,
    ) -> np.ndarray | None:
        """IDM speed cap behind the nearest traffic vehicle ahead in the ego's lane or its
        target lane (driving frame), or None when there is none."""
        task = self.task
        best: tuple[float, float] | None = None
        for det, pred in zip(dets, preds, strict=True):
            if det.id in task.cooperative:
                continue
            x, y, _, v = pred[0]
            same = abs(y - z0[1]) < 0.5 * (task.geometry.width + det.width) + 0.3
            target = abs(y - y_target) < 0.5 * task.lane_width
            gap = x - z0[0] - 0.5 * (task.geometry.length + det.length)
            if (same or target) and x > z0[0] and (best is None or gap < best[0]):
                best = (gap, float(v))
        if best is None:
            return None
        v_des = float(max(slot_v.max(), z0[3]))
        return following_speed(
            float(z0[3]), a0, v_des, best[0], best[1], len(slot_v), self.dt, self.limits
        )

    # -- planning ---------------------------------------------------------------------------
    def _plan(self, inp: PlannerInput) -> PlannerOutput:
        task, st, n = self.task, self.settings, self.settings.horizon
        direction = task.direction
        z0 = to_local(np.asarray(inp.ego, dtype=float), direction)
        u_prev = np.asarray(inp.last_input, dtype=float)
        ratios = self.estimator.update(inp.ego, u_prev)
        view = self._relevant(world_view(self.profile, task.id, inp, self.dt), inp.ego)
        dets = tuple(track.detection for track in view.values())
        preds = to_local(predict_tracks(list(view.values()), n, self.dt), direction)
        d_max = st.d_max if self.profile.confidence_margin else 0.0
        confidence = np.array([d.confidence for d in dets], dtype=float)
        margins = np.repeat(safety_margin(confidence, st.d_min, d_max)[:, None], n, axis=1)
        slots = self._assign_slots(inp.ego, dets)

        m = self.spec.slots
        nb_poses = np.zeros((m, n, 3))
        nb_half = np.full((m, 2), 0.5)
        nb_margin = np.zeros((m, n))
        active = np.zeros(m, dtype=bool)
        for j, i in enumerate(slots):
            if i is None:
                nb_poses[j, :, 0] = z0[0] - FAR_AWAY
                continue
            nb_poses[j] = preds[i][1:, :3]
            nb_half[j] = (dets[i].length / 2, dets[i].width / 2)
            nb_margin[j] = margins[i]
            active[j] = True

        order = list(view)
        leader = preds[order.index(task.leader)] if task.leader in view else None
        slot_x, slot_v = self._slot_trajectory(z0, leader)
        y_target = to_local(np.array([0.0, task.target_y, 0.0, 0.0]), direction)[1]
        v_cap = self._traffic_cap(z0, float(u_prev[0]), y_target, dets, preds, slot_v)
        start = lateral_start(z0, u_prev[1], self._lateral, task.geometry, st.reference_reset)
        zref, self._lateral = reference(
            z0,
            start,
            y_target,
            slot_x,
            slot_v,
            self.dt,
            task.geometry,
            self.limits,
            st.lane_change_factor,
            st.gap_time_constant,
            st.lane_change_heading,
            st.lane_change_accel,
            v_cap,
        )
        cap = None if v_cap is None else v_cap + CAP_TOLERANCE
        alpha = st.alpha * inp.rain_rate / st.alpha_rain if self.spec.regularizer else 0.0
        motion = (alpha, float(ratios[0]), float(ratios[1]))
        # what both solvers are given: the state, the reference, the neighbours, the road
        problem = (z0, u_prev, zref, nb_poses, nb_half, nb_margin, active, self.y_bounds)
        solve_start = time.perf_counter()
        sol, solver, fallback = None, st.solver, False
        if self.fast is not None and self._hold == 0:
            guess = self._input_guess(u_prev)
            fast = self.fast.solve(*problem, guess, cap, regularizer=motion)
            if fast.success:
                sol = fast
            else:  # stay with IPOPT a while: alternating solvers made plans flip
                self._hold = st.fallback_hold
        if sol is None:
            x0, lam_x, lam_g = self._initial_guess(z0, u_prev, zref, nb_poses, nb_half, active)
            cold = self.cold is not None and lam_x is None
            sol = (self.cold if cold else self.mpc).solve(
                *problem, x0, lam_x, lam_g, regularizer=motion, v_cap=cap
            )
            if self.fast is not None:
                solver, fallback = "reference" if cold else "ipopt", True
                self._hold = max(self._hold - 1, 0)
        solve_time = time.perf_counter() - solve_start

        sizes = [(d.length, d.width) for d in dets]
        check = (task.geometry, preds, sizes, margins, st.check_steps, st.check_tolerance)
        outcome = Outcome.OK
        if not sol.success:
            outcome = Outcome.BACKUP_SOLVER
            states, inputs = self._backup(z0, u_prev, dets, preds)
        else:
            states, inputs = sol.states, sol.inputs
            shortfall = margin_shortfall(sol.states, *check)
            if shortfall > 0.0:
                b_states, b_inputs = self._backup(z0, u_prev, dets, preds)
                if margin_shortfall(b_states, *check) < shortfall:
                    outcome, states, inputs = Outcome.BACKUP_COLLISION, b_states, b_inputs
                else:
                    outcome = Outcome.MARGIN  # the backup would be no safer: keep the plan
        status = PlanStatus(
            outcome=outcome,
            solver=solver,
            fallback=fallback,
            soft=sol.status.endswith(":soft"),
            detail=sol.status,
        )
        ipopt = isinstance(sol, MPCSolution)
        self._last = sol if ipopt and not status.backup else None
        self._last_inputs = None if status.backup else inputs
        return PlannerOutput(
            control=inputs[0].copy(),
            trajectory=to_global(states, direction),
            inputs=inputs,
            status=status,
            iterations=sol.iterations,
            margins={d.id: float(margins[i, 0]) for i, d in enumerate(dets)},
            solve_time_s=solve_time,
        )

    def _initial_guess(
        self,
        z0: np.ndarray,
        u_prev: np.ndarray,
        zref: np.ndarray,
        nb_poses: np.ndarray,
        nb_half: np.ndarray,
        active: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
        """Shifted last solution, or a rollout with closed-form duals when there is none.

        Slots whose neighbour changed get closed-form duals in either case.
        """
        n = self.spec.horizon
        ego_half = np.array([self.task.geometry.length / 2, self.task.geometry.width / 2])
        if self._last is not None:
            x0, lam_x, lam_g = self.mpc.shift(self._last, z0)
            if self.spec.solver == "reference":
                lam_x = lam_g = None
            states = np.vstack([z0, x0[4:].reshape(n, -1)[:, 2:6]])
            changed = [j for j in range(self.spec.slots) if self._slot_changed[j]]
            if changed:
                gam, mu = self.mpc.unpack_duals(x0)
                g_new, m_new = dual_guess(states[1:, :3], ego_half, nb_poses, nb_half)
                gam[:, changed], mu[:, changed] = g_new[:, changed], m_new[:, changed]
                x0 = self.mpc.with_duals(x0, gam, mu)
            return x0, lam_x, lam_g
        inputs = self._input_guess(u_prev)
        states = [z0]
        for s in range(n):
            states.append(exact_step(states[-1], inputs[s], self.task.geometry, self.dt))
        states = np.array(states)
        gam, mu = dual_guess(states[1:, :3], ego_half, nb_poses, nb_half)
        gam[:, ~active], mu[:, ~active] = 0.0, 0.0
        return self.mpc.pack(states, inputs, gam, mu), None, None

    def _input_guess(self, u_prev: np.ndarray) -> np.ndarray:
        """``(N, 2)``: the last plan's inputs shifted one step, else ``u_prev`` held."""
        n = self.spec.horizon
        if self._last_inputs is not None and len(self._last_inputs) == n:
            return np.vstack([self._last_inputs[1:], self._last_inputs[-1:]])
        return np.repeat(np.asarray(u_prev, float)[None], n, axis=0)

    def _backup(
        self,
        z0: np.ndarray,
        u_prev: np.ndarray,
        dets: tuple[Detection, ...],
        preds: list[np.ndarray],
    ) -> tuple[np.ndarray, np.ndarray]:
        lane_w = self.road.lane_width
        global_y = to_global(z0, self.task.direction)[1]
        lane_y = to_local(
            np.array([0.0, self.road.lane_centre(self.road.lane_of(global_y)), 0.0, 0.0]),
            self.task.direction,
        )[1]
        leader = None
        best = np.inf
        for det, pred in zip(dets, preds, strict=True):
            ahead = pred[0, 0] - z0[0]
            if 0 < ahead < best and abs(pred[0, 1] - lane_y) < lane_w / 2:
                best, leader = ahead, (pred, det.length)
        return backup_plan(
            z0,
            u_prev,
            lane_y,
            leader,
            self.task.geometry,
            self.limits,
            self.dt,
            self.settings.horizon,
            self.settings.backup_decel,
        )
