"""The OBCA MPC: feasibility and constraint satisfaction of its solutions."""

from __future__ import annotations

import os
import signal
from dataclasses import replace

import numpy as np
import pytest
from tests.helpers import ipopt_start, lane_change_problem, make_mpc_spec

from muacp.models.footprint import polygon
from muacp.models.prediction import constant_velocity
from muacp.models.vehicle import MODELS
from muacp.planning.mpc import OBCAMPC, WarmStart
from muacp.planning.problem import MPCProblem

MARGIN = 0.8


def _problem(mpc: OBCAMPC, nb_states: list[np.ndarray], regularizer=(0.0, 1.0, 1.0)):
    p = replace(lane_change_problem(mpc.spec, nb_states, MARGIN), regularizer=regularizer)
    return mpc.solve(p, ipopt_start(mpc, p)), p.u_prev


@pytest.mark.parametrize("model", ["exact", "small_angle"])
def test_solution_meets_every_constraint(model):
    mpc = OBCAMPC(make_mpc_spec(horizon=20, slots=3, model=model))
    sp, lim = mpc.spec, mpc.spec.limits
    # a slower car in the target lane ahead and a faster one behind, both constant velocity
    nbs = [
        constant_velocity(np.array([6.0, 1.85, 0.0, 14.0]), 20, 0.05),
        constant_velocity(np.array([-9.0, 2.5, 0.0, 15.5]), 20, 0.05),
    ]
    sol, u_prev = _problem(mpc, nbs)
    assert sol.success, sol.status
    z, u = sol.states, sol.inputs
    step = MODELS[model]
    for s in range(sp.horizon):  # dynamics
        assert z[s + 1] == pytest.approx(step(z[s], u[s], sp.geometry, sp.dt), abs=1e-6)
    du = np.diff(np.vstack([u_prev, u]), axis=0)  # eq. (7)-(9)
    assert np.all(np.abs(du[:, 0]) <= lim.da_max + 1e-6)
    assert np.all(np.abs(du[:, 1]) <= lim.ddelta_max * sp.dt + 1e-6)
    assert np.all((u[:, 0] >= lim.a_min - 1e-6) & (u[:, 0] <= lim.a_max + 1e-6))
    assert np.all(np.abs(u[:, 1]) <= lim.delta_max + 1e-6)
    assert np.all((z[:, 3] >= -1e-6) & (z[:, 3] <= lim.v_max + 1e-6))
    for nb in nbs:  # full-shape avoidance with the margin, checked by Shapely
        for s in range(1, sp.horizon + 1):
            gap = polygon(*z[s, :3], 4.5, 1.8).distance(polygon(*nb[s, :3], 4.5, 1.8))
            assert gap >= MARGIN - 1e-4, (s, gap)


def test_obca_changes_the_plan():
    """A blocking car must change the plan: the constraints are not decorative."""
    mpc = OBCAMPC(make_mpc_spec(horizon=20, slots=1))
    free, _ = _problem(mpc, [])
    blocked, _ = _problem(mpc, [constant_velocity(np.array([3.0, 1.85, 0.0, 15.0]), 20, 0.05)])
    assert free.success and blocked.success
    assert np.abs(free.states[:, 1] - blocked.states[:, 1]).max() > 0.1


def test_inactive_slots_do_not_constrain():
    one = OBCAMPC(make_mpc_spec(horizon=15, slots=1))
    three = OBCAMPC(make_mpc_spec(horizon=15, slots=3))
    nb = [constant_velocity(np.array([4.0, 1.85, 0.0, 15.0]), 15, 0.05)]
    a, _ = _problem(one, nb)
    b, _ = _problem(three, nb)
    assert a.success and b.success
    assert a.states == pytest.approx(b.states, abs=1e-4)


def test_warm_start_shift_keeps_block_layout():
    mpc = OBCAMPC(make_mpc_spec(horizon=10, slots=2))
    sol, _ = _problem(mpc, [])
    z_next = sol.states[1]
    x, lam_x, lam_g = mpc.shift(sol, z_next)
    assert x.shape == sol.x.shape and lam_x.shape == sol.lam_x.shape
    assert lam_g.shape == sol.lam_g.shape
    blocks = x[4:].reshape(10, mpc.spec.block_x)
    assert x[:4] == pytest.approx(z_next)
    assert blocks[0, 2:6] == pytest.approx(sol.states[2])
    assert blocks[0, 0:2] == pytest.approx(sol.inputs[1])


def _mismatch(sol, spec, g):
    z_hat = sol.states[0]
    total = 0.0
    for s in range(spec.horizon):
        z_hat = MODELS[spec.model](z_hat, sol.inputs[s] * g, spec.geometry, spec.dt)
        total += float(np.sum((z_hat - sol.states[s + 1]) ** 2))
    return total


def test_motion_regularizer_reduces_the_predicted_mismatch():
    """Eq. (17): alpha ||z_hat - z||^2 with z_hat rolled out with the estimated grip."""
    mpc = OBCAMPC(replace(make_mpc_spec(horizon=20, slots=1), regularizer=True))
    g = np.array([0.6, 0.6])
    plain, _ = _problem(mpc, [], regularizer=(0.0, *g))
    regular, _ = _problem(mpc, [], regularizer=(50.0, *g))
    assert plain.success and regular.success
    assert _mismatch(regular, mpc.spec, g) < 0.9 * _mismatch(plain, mpc.spec, g)


def test_nan_input_is_a_failed_status_not_an_exception():
    mpc = OBCAMPC(make_mpc_spec(horizon=10, slots=1))
    n = 10
    z0 = np.array([0.0, 5.55, np.nan, 15.0])
    x0 = mpc.pack(
        np.tile(np.nan_to_num(z0), (n + 1, 1)),
        np.zeros((n, 2)),
        np.zeros((n, 1, 4)),
        np.zeros((n, 1, 4)),
    )
    problem = MPCProblem(
        z0,
        np.zeros(2),
        np.zeros((n + 1, 4)),
        np.zeros((1, n, 3)),
        np.full((1, 2), 0.5),
        np.zeros((1, n)),
        np.zeros(1, dtype=bool),
        (0.9, 10.2),
    )
    sol = mpc.solve(problem, WarmStart(x0))
    assert not sol.success


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_during_ipopt_is_raised_after_the_solve_not_a_failed_status(monkeypatch, signum):
    """CasADi ends the solve on Ctrl-C and reports ``User_Requested_Stop``: the signal must
    still reach Python's handler (KeyboardInterrupt, exit 130), not count as a failure."""
    from muacp.planning.mpc import WallClockStop

    n = 10
    mpc = OBCAMPC(make_mpc_spec(horizon=n, slots=1))
    p = lane_change_problem(mpc.spec, [np.tile([30.0, 1.85, 0.0, 15.0], (n + 1, 1))], MARGIN)
    calls = []
    iterate = WallClockStop.eval_buffer

    def interrupt_at_the_second_iteration(self, arg, res):
        calls.append(1)
        if len(calls) == 2:
            os.kill(os.getpid(), signum)
        return iterate(self, arg, res)

    class Stopped(KeyboardInterrupt):
        pass

    def stop(sig, frame):
        raise Stopped

    monkeypatch.setattr(WallClockStop, "eval_buffer", interrupt_at_the_second_iteration)
    previous = signal.signal(signum, stop)
    try:
        with pytest.raises(Stopped):
            mpc.solve(p, ipopt_start(mpc, p))
        assert len(calls) == 2  # the solve ended at once
        assert signal.getsignal(signum) is stop  # the handler is back
        calls.clear()
        monkeypatch.setattr(WallClockStop, "eval_buffer", iterate)
        assert mpc.solve(p, ipopt_start(mpc, p)).success  # and nothing is left noted
    finally:
        signal.signal(signum, previous)
