"""The solver chain of one vehicle: fast path, IPOPT fallback, hold, warm starts (SPEC 4).

Every step the MPC problem of eq. (16) (:class:`muacp.planning.problem.MPCProblem`) is solved

* with ``solver.name: fast`` by the sequential QP of :mod:`muacp.planning.sqp` first, from
  the last plan's inputs shifted one step; when it fails, IPOPT answers
  (:mod:`muacp.planning.mpc`) and keeps answering for ``solver.fallback_hold`` steps
  (alternating solvers made plans flip);
* by IPOPT, warm-started in primal and dual variables from its shifted last solution
  (:meth:`~muacp.planning.mpc.OBCAMPC.shift`), or, when there is none, from a rollout of the
  input guess with closed-form OBCA duals (:func:`muacp.planning.obca.dual_guess`); slots whose
  neighbour changed get closed-form duals in either case. A fallback with no multipliers to
  start from is solved cold (plain IPOPT: warm-start options without multipliers made IPOPT
  fail).

The whole chain stops at the planning call's deadline (``solver.deadline`` after the call
began, less a reserve for the safety check): the fast path between its QPs and inside each
(DAQP's time limit), and a fallback however long the fast path before it took; a fast
solve stopped there gets no fallback. A missed deadline is a failed solve, and the safety
layer takes the backup (``backup:deadline``). Time is read on the chain's ``clock``
(``time.perf_counter`` unless one is injected).

Solvers are built once per MPC spec and shared by every vehicle with an equal spec.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from muacp.config import SolverSettings
from muacp.models.vehicle import exact_step
from muacp.planning.mpc import OBCAMPC, WarmStart
from muacp.planning.obca import dual_guess
from muacp.planning.problem import (
    MPCProblem,
    MPCSolution,
    MPCSpec,
    input_bounds,
    rate_bounds,
    speed_caps,
)
from muacp.planning.sqp import DEADLINE, FastMPC

MISSED = MPCSolution(np.zeros((0, 4)), np.zeros((0, 2)), False, DEADLINE, 0, np.nan)
"""The solution of a call whose deadline passed before a solver could start."""


@dataclass(frozen=True)
class ChainResult:
    """What the chain made of one problem.

    :param solution: the solution of the solver that answered last
    :param solver: ``fast``, ``ipopt`` or ``reference``: which solver that was
    :param fallback: IPOPT answered because the fast path failed or is on hold
    :param solve_time_s: wall time of every solve of the step together [s]
    """

    solution: MPCSolution
    solver: str
    fallback: bool
    solve_time_s: float


class SolverChain:
    """The fast path, the IPOPT fallback and its hold, and the warm starts between steps.

    :param clock: the clock deadlines are read on [s]; IPOPT's own ``max_wall_time`` and
        DAQP's time limit run on the real clock whatever is injected
    """

    def __init__(
        self,
        spec: MPCSpec,
        settings: SolverSettings,
        clock: Callable[[], float] = time.perf_counter,
    ) -> None:
        self.spec = spec
        self.settings = settings
        self.mpc = OBCAMPC(spec)
        self.fast = FastMPC(spec, settings) if settings.name == "fast" else None
        self.cold = OBCAMPC(replace(spec, solver="reference")) if self.fast else None
        self.clock = clock
        self._ego_half = np.array([spec.geometry.length / 2, spec.geometry.width / 2])
        self._hold = 0  # steps left on IPOPT after the fast path failed
        self._last: MPCSolution | None = None  # IPOPT's last solution, for the warm start
        self._last_inputs: np.ndarray | None = None

    @property
    def clock(self) -> Callable[[], float]:
        """The clock deadlines are read on, shared with every solver of the chain."""
        return self._clock

    @clock.setter
    def clock(self, clock: Callable[[], float]) -> None:
        self._clock = clock
        for solver in filter(None, (self.fast, self.mpc, self.cold)):
            solver.clock = clock

    def solve(
        self, problem: MPCProblem, changed: tuple[bool, ...], until: float | None = None
    ) -> ChainResult:
        """Solve ``problem``; ``changed`` flags the slots whose neighbour is new; every solver
        stops at the :attr:`clock` instant ``until`` (the planning call's deadline; the
        timed-out solution of a solver, or :data:`MISSED`, when it has passed)."""
        start = time.perf_counter()
        sol, solver, fallback = None, self.settings.name, False
        if self.fast is not None and self._hold == 0:
            fast = self.fast.solve(problem, self._input_guess(problem), until)
            if fast.success or fast.timed_out:  # past the deadline: no fallback
                sol = fast
            else:  # stay with IPOPT a while: alternating solvers made plans flip
                self._hold = self.settings.fallback_hold
        if sol is None and until is not None and self.clock() >= until:
            sol = MISSED
        if sol is None:
            warm = self._initial_guess(problem, changed)
            cold = self.cold is not None and warm.lam_x is None
            sol = (self.cold if cold else self.mpc).solve(problem, warm, until)
            if self.fast is not None:
                solver, fallback = "reference" if cold else "ipopt", True
                self._hold = max(self._hold - 1, 0)
        return ChainResult(sol, solver, fallback, time.perf_counter() - start)

    def remember(self, solution: MPCSolution, backup: bool) -> None:
        """Keep what the next step starts from: nothing after a backup was taken, except an
        IPOPT iterate stopped at a limit (the call's deadline), which the next fallback
        continues from (shifted) rather than starting cold again: a cold solve that needs
        a little more than one call's time finishes over two calls instead of being cut
        at every call while the backup plan brakes."""
        keep = solution.x is not None and (
            not backup or (solution.timed_out and bool(np.all(np.isfinite(solution.x))))
        )
        self._last = solution if keep else None
        self._last_inputs = solution.inputs if keep or not backup else None

    def _initial_guess(self, problem: MPCProblem, changed: tuple[bool, ...]) -> WarmStart:
        """Shifted last solution, or a rollout with closed-form duals when there is none."""
        n, p = self.spec.horizon, problem
        if self._last is not None:
            x0, lam_x, lam_g = self.mpc.shift(self._last, p.z0)
            if self.spec.solver == "reference":
                lam_x = lam_g = None
            states = np.vstack([p.z0, x0[4:].reshape(n, -1)[:, 2:6]])
            new = [j for j in range(self.spec.slots) if changed[j]]
            if new:
                gam, mu = self.mpc.unpack_duals(x0)
                g_new, m_new = dual_guess(states[1:, :3], self._ego_half, p.nb_poses, p.nb_half)
                gam[:, new], mu[:, new] = g_new[:, new], m_new[:, new]
                x0 = self.mpc.with_duals(x0, gam, mu)
            return WarmStart(x0, lam_x, lam_g)
        inputs = self._input_guess(p)
        states = [p.z0]
        for s in range(n):
            states.append(exact_step(states[-1], inputs[s], self.spec.geometry, self.spec.dt))
        states = np.array(states)
        gam, mu = dual_guess(states[1:, :3], self._ego_half, p.nb_poses, p.nb_half)
        gam[:, ~p.active], mu[:, ~p.active] = 0.0, 0.0
        return WarmStart(self.mpc.pack(states, inputs, gam, mu))

    def _input_guess(self, problem: MPCProblem) -> np.ndarray:
        """``(N, 2)``: the last plan's inputs shifted one step, else ``u_prev`` held; when
        that breaks the speed cap behind traffic, its accelerations lowered to the cap's
        (:func:`capped_guess`)."""
        n = self.spec.horizon
        if self._last_inputs is not None and len(self._last_inputs) == n:
            guess = np.vstack([self._last_inputs[1:], self._last_inputs[-1:]])
        else:
            guess = np.repeat(np.asarray(problem.u_prev, float)[None], n, axis=0)
        if problem.v_cap is None:
            return guess
        return capped_guess(guess, problem, self.spec)


def capped_guess(guess: np.ndarray, problem: MPCProblem, spec: MPCSpec) -> np.ndarray:
    """The input guess ``(N, 2)`` itself when its speeds (``v_{k+1} = v_k + a_k dt`` from
    the ego's) keep under the problem's speed cap, else with each acceleration lowered to
    the cap's own, ``(v_cap[k+1] - v_cap[k]) / dt``, and kept within the ranges and rates
    of eq. (8)-(9) from ``u_prev``'s acceleration.

    A guess that breaks the cap (a plan made before the car ahead was known: the first
    plan, or the last plan when a new track ahead appears) breaks it on nearly every step,
    by more than the first QP can repair inside its trust region (a step in ``a`` of at
    most ``solver.sqp_trust``): every QP fails, the trust region only shrinks, and the
    solve ends at ``max_iterations`` (the IPOPT fallback, often past the deadline). The cap
    is an IDM rollout from ``u_prev`` within eq. (8)-(9)
    (:func:`muacp.planning.reference.following_speed`), so the lower of the two
    acceleration sequences meets the cap, and the clipping changes nothing when the guess
    is within eq. (8)-(9) itself."""
    dt = spec.dt
    v_cap = np.asarray(problem.v_cap, float)
    speeds = float(problem.z0[3]) + dt * np.cumsum(guess[:, 0])
    if np.all(speeds <= speed_caps(spec.limits, v_cap, len(guess))):
        return guess
    (a_lo, _), (a_hi, _) = input_bounds(spec.limits)
    rate = float(rate_bounds(spec.limits, dt)[0])
    cap_accel = np.diff(v_cap) / dt
    out = np.array(guess, float)
    last = float(problem.u_prev[0])
    for k in range(len(out)):
        a = min(float(out[k, 0]), float(cap_accel[k]))
        a = min(max(a, last - rate, a_lo), last + rate, a_hi)
        out[k, 0] = last = a
    return out
