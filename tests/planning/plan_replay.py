"""Recorded sequences of planning calls, for the replay tests of the fast path and the
planning pipeline (``tests/planning/test_plan_replay.py``).

Both without a deadline (so nothing depends on the machine's speed):

- the solver benchmark's ego (``muacp bench``: N = 30, 5 neighbours, 60 steps): every
  problem its fast path is given, with the input guess, and the solution of each, solved
  alone, with the compiled and with the NumPy linearization;
- whole episodes (:data:`EPISODES`: soft margins and backups, the motion regularizer, a
  curved road): every vehicle's control, iterations and status, the sum of each plan's
  inputs, and the states.

:func:`write` stores them under ``tests/data/plans/`` (``python tests/planning/plan_replay.py
solves``, ``... compiled`` and ``MUACP_COMPILE=0 ... numpy``); the stored files are the
reference the tests compare against. They are rewritten only by a change meant to change
the plans (the algorithm, a setting), which says so in the CHANGELOG; never to make a
test pass after a change that should have kept them.
"""

from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

from muacp.experiments.benchmarks import bench
from muacp.planning.factory import make_planners
from muacp.planning.problem import MPCProblem, MPCSpec
from muacp.planning.sqp import FastMPC
from muacp.scenario import load_scenario
from muacp.simulation.simulator import Simulator

DATA = Path(__file__).resolve().parents[1] / "data" / "plans"
EPISODES = {"interaction_interleave": 60, "rain_3": 40, "curve_3": 40}
"""The recorded episodes and their steps."""
PROBLEM_FIELDS = ("z0", "u_prev", "zref", "nb_poses", "nb_half", "margins", "active")


def bench_scenario(steps: int = 60):
    """The solver benchmark's scenario at N = 30, M = 5, without a deadline."""
    sc = bench.bench_scenario(30, 5, steps, "fast")
    return replace(sc, solver=replace(sc.solver, deadline=None))


def record_problems(steps: int = 60) -> tuple[list[tuple[MPCProblem, np.ndarray]], MPCSpec]:
    """Every ``(problem, input guess)`` the bench ego's fast path is given, and its spec."""
    calls, specs = [], []
    solve = FastMPC.solve

    def recording(self, problem, u_guess, until=None):
        calls.append((replace(problem), np.array(u_guess, float)))
        specs.append(self.spec)
        return solve(self, problem, u_guess, until)

    FastMPC.solve = recording
    try:
        sc = bench_scenario(steps)
        bench.bench_episode(sc)
    finally:
        FastMPC.solve = solve
    return calls, specs[0]


def solve_all(spec: MPCSpec, calls, compiled: bool) -> dict[str, np.ndarray]:
    """Each problem of ``calls`` solved alone (no deadline) by the fast path, linearizing
    ``compiled`` or with NumPy: inputs, cost, iterations, status, success (the states are
    the rollout of the inputs)."""
    fast = FastMPC(spec, compiled=compiled)
    sols = [fast.solve(p, g) for p, g in calls]
    return {
        "inputs": np.stack([s.inputs for s in sols]),
        "cost": np.array([s.cost for s in sols]),
        "iterations": np.array([s.iterations for s in sols]),
        "status": np.array([s.status for s in sols]),
        "success": np.array([s.success for s in sols]),
    }


def pack_problems(calls) -> dict[str, np.ndarray]:
    """The problems as stacked arrays (``v_cap`` NaN where None; no regularizer, a
    straight road)."""
    out = {
        f: np.stack([np.asarray(getattr(p, f), float) for p, _ in calls]) for f in PROBLEM_FIELDS
    }
    out["y_bounds"] = np.array([p.y_bounds for p, _ in calls], float)
    n = calls[0][0].zref.shape[0]
    out["v_cap"] = np.stack(
        [np.full(n, np.nan) if p.v_cap is None else np.asarray(p.v_cap, float) for p, _ in calls]
    )
    out["u_guess"] = np.stack([g for _, g in calls])
    assert all(p.curvature is None and p.regularizer[0] == 0.0 for p, _ in calls)
    return out


def unpack_problems(data) -> list[tuple[MPCProblem, np.ndarray]]:
    """:func:`pack_problems` undone."""
    calls = []
    for i in range(len(data["z0"])):
        v_cap = data["v_cap"][i]
        problem = MPCProblem(
            **{f: data[f][i] for f in PROBLEM_FIELDS if f != "active"},
            active=data["active"][i].astype(bool),
            y_bounds=tuple(data["y_bounds"][i]),
            v_cap=None if np.isnan(v_cap).all() else v_cap,
        )
        calls.append((problem, data["u_guess"][i]))
    return calls


def episode_outputs(name: str, steps: int) -> dict[str, np.ndarray]:
    """Every vehicle's control, iterations, status and the sum of its plan's inputs over
    the first ``steps`` steps of ``name`` without a deadline."""
    sc = load_scenario(name)
    sc = replace(sc, steps=steps, solver=replace(sc.solver, deadline=None))
    ep = Simulator(sc).run(make_planners(sc), "muacp")
    outs = [[v.output for v in r.vehicles] for r in ep.records]
    return {
        "controls": np.array([[o.control for o in row] for row in outs]),
        "input_sums": np.array([[o.inputs.sum(axis=0) for o in row] for row in outs]),
        "iterations": np.array([[o.iterations for o in row] for row in outs]),
        "status": np.array(
            [[f"{o.status.outcome.value}|{o.status.detail}" for o in row] for row in outs]
        ),
        "states": ep.states(),
    }


def write(which: str) -> None:
    """Store the bench's solves (``which`` ``solves``, both linearizations) or the
    episodes (``which`` ``compiled`` or ``numpy``: the linearization of this process,
    ``MUACP_COMPILE=0`` for NumPy)."""
    DATA.mkdir(parents=True, exist_ok=True)
    if which == "solves":
        calls, spec = record_problems()
        out = pack_problems(calls)
        for label in ("compiled", "numpy"):
            sols = solve_all(spec, calls, label == "compiled")
            out.update({f"{label}_{k}": v for k, v in sols.items()})
        np.savez_compressed(DATA / "bench_solves.npz", **out)
        return
    for name, steps in EPISODES.items():
        np.savez_compressed(DATA / f"{name}_{which}.npz", **episode_outputs(name, steps))


if __name__ == "__main__":
    write(sys.argv[1])
