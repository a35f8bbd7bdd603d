"""``muacp bench``: a rerunnable benchmark of the per-vehicle MPC and of whole episodes.

Solver part: for horizon ``N`` and neighbour count ``M``, one ego vehicle runs a fixed,
seeded receding-horizon lane change (``steps`` steps, default 60) from the middle lane into
a 25 m gap between two cars in the bottom lane (10.25 m free each side of the ego, above
the gap acceptance ``margin + s_0 + T_a v`` of :class:`muacp.config.FormationSettings` at
15 m/s, so the ego does merge: it is across by step 46; a gap the planner refuses would
time an ego cruising in its lane), with ``M - 2`` more cars (seeded positions)
in the other lanes; every other car drives at constant speed. ``M = 1`` keeps only the car
ahead of the gap (the ego's LV); ``M = 0`` keeps it too (the fleet needs its LV) but outside
``planner.neighbour_range``, so the MPC's one slot (the fewest it builds) stays empty: the
LV still sets the reference and the pre-collision check still sees it. The ``reference``
configuration (plain IPOPT with primal warm start), the ``fatrop`` configuration (the same
OBCA problem stated stage by stage for fatrop, warm-started alike,
:mod:`muacp.planning.fatrop_peer`) and the project's ``default`` configuration (the
sequential-QP fast path, IPOPT as its fallback) run in the same process, interleaved
(reference, fatrop, default, reference, ...), and the ratios of each peer's medians to the
default's are reported, with the closed-loop cost ratio. Figures per configuration: solve
time (the optimizer, fallback included) median / p95 / p99 / max [ms], the whole planning
call's median and p99, the median of its part outside the optimizer (``plan - solve`` per
step: world view, fusion, reference, safety check), and the same in process CPU time
(``time.process_time``, solve median / p99, call median, ``plan - solve`` median: what a
loaded machine inflates far less than wall time), fallbacks to IPOPT, mean iterations,
failures, the closed-loop cost ``sum_t ||z_t - z_ref||^2_Qz + ||u_t||^2_Qu +
||du_t||^2_Qdu`` with ``z_ref`` the target lane centre at the gap's speed, and the minimum
margin slack ``min_t (gap_t - d_min)`` on the ground truth.

Episode part: wall time (and process CPU time) of whole episodes (``lane_change_6``,
``platoon_12``, ``platoon_20``, ``platoon_50``), building the solvers included, against
simulated time. A scenario with human-driven vehicles (``mixed_6``) also runs without them
right after (same fleet, same seed), and its row gives the ratio of the two runs' CPU times,
the solvers' build apart (``cpu_ratio_without_humans``: what the humans cost, their drivers
and the fleet's larger neighbour sets together). The build is left out because solvers are
built once per spec and process: the second run of a pair finds them built (``build_cpu_s``
near 0), so a ratio of the whole CPU times charged the build to the humans alone.
Each row also gives, over every fleet vehicle's planning calls, the p99 and the largest call
(wall time of the whole call, against ``solver.deadline``) and the backups taken (all, and
``backup:deadline``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from muacp.config import PlannerSettings, Scenario, SolverSettings, TrafficSettings, VehicleSpec
from muacp.experiments.measures.metrics import footprint_polygons, pair_distances
from muacp.models.prediction import constant_velocity
from muacp.models.road import Road
from muacp.planning.factory import make_planners
from muacp.planning.interface import Outcome, Planner, PlannerInput, PlannerOutput
from muacp.scenario import load_scenario
from muacp.simulation.simulator import Episode, Simulator

GAP = 25.0
"""Bumper-to-bumper gap the ego merges into [m] (an 8.5 m gap would be refused by the gap
acceptance: the ego then cruised in its lane with zero
inputs and the benchmark timed trivial QPs)."""
EPISODES = ("lane_change_6", "platoon_12", "platoon_20", "platoon_50")


class Cruise(Planner):
    """A car that keeps its speed and lane (the benchmark's traffic)."""

    method = "cruise"

    def __init__(self, horizon: int, dt: float) -> None:
        self.horizon, self.dt = horizon, dt

    def _plan(self, inp: PlannerInput) -> PlannerOutput:
        plan = constant_velocity(inp.ego, self.horizon, self.dt)
        return PlannerOutput(np.zeros(2), plan, np.zeros((self.horizon, 2)))


def bench_scenario(
    horizon: int, neighbours: int, steps: int, solver: str, seed: int = 0
) -> Scenario:
    """The solver benchmark's scenario (see the module docstring)."""
    rng = np.random.default_rng(seed)
    length = 4.5
    front = (GAP + length) / 2
    vehicles = [
        VehicleSpec(id="gap_front", role="LV", fleet="A", lane=0, x=front, v=15.0),
        VehicleSpec(id="ego", role="FV", fleet="A", lane=1, x=0.0, v=15.0),
    ]
    if neighbours >= 2:
        vehicles.append(VehicleSpec(id="gap_back", role="LV", fleet="T0", lane=0, x=-front, v=15.0))
    taken = {0: [front, -front], 1: [0.0], 2: []}
    for k in range(max(neighbours - 2, 0)):
        for _ in range(200):
            lane = int(rng.choice([0, 1, 2]))
            x = float(rng.uniform(-45.0, 45.0))
            if all(abs(x - o) > 12.0 for o in taken[lane]):
                break
        taken[lane].append(x)
        vehicles.append(
            VehicleSpec(id=f"t{k}", role="LV", fleet=f"T{k + 1}", lane=lane, x=x, v=15.0)
        )
    planner = PlannerSettings(
        horizon=horizon,
        max_neighbours=max(neighbours, 1),
        formation_gap=front,
        neighbour_range=100.0 if neighbours > 0 else 1.0,
    )
    return Scenario(
        name=f"bench_N{horizon}_M{neighbours}",
        vehicles=tuple(vehicles),
        road=Road(lanes=3),
        steps=steps,
        seed=seed,
        planner=planner,
        solver=_solver_settings(solver),
    )


def _closed_loop_cost(scenario: Scenario, states: np.ndarray, controls: np.ndarray) -> float:
    w = scenario.weights
    ref = np.array([0.0, scenario.road.lane_centre(0), 0.0, 15.0])
    err = states[:, 1:] - ref[1:]
    du = np.diff(np.vstack([np.zeros((1, 2)), controls]), axis=0)
    return float(
        np.sum(err**2 * np.array(w.q_z[1:]))
        + np.sum(controls**2 * np.array(w.q_u))
        + np.sum(du**2 * np.array(w.q_du))
    )


def _solver_settings(name: str) -> SolverSettings:
    """The benchmark's solver: the project's defaults, or, for the plain-IPOPT reference,
    IPOPT without deadline or the planner's iteration cap (it runs to convergence)."""
    if name == "reference":
        return SolverSettings(name=name, max_iter=150, deadline=None)
    return SolverSettings(name=name)


CONFIGS = {"reference": "reference", "fatrop": "reference", "default": SolverSettings().name}
"""Configurations of the solver benchmark and their ``solver.name``: plain IPOPT, fatrop on
the same problem stated stage by stage (:mod:`muacp.planning.fatrop_peer`, warm-started as
plain IPOPT is), and the project's default (the sequential-QP fast path with its IPOPT
fallback)."""
PEERS = ("reference", "fatrop")
"""The configurations the default is compared with (:func:`ratios`)."""


@dataclass
class CpuClock(Planner):
    """Delegates to ``inner`` and keeps the process CPU time [s] of each of its planning
    calls and, for an MPC planner, of its solver chain's solve in that call (its ``chain``'s
    ``solve``, wrapped on this instance only); the wall times are ``inner``'s own."""

    inner: Planner
    plan_cpu_s: list[float] = field(default_factory=list)
    solve_cpu_s: list[float] = field(default_factory=list)
    method = "cpu_clock"

    def __post_init__(self) -> None:
        chain = getattr(self.inner, "chain", None)
        if chain is not None:
            solve = chain.solve

            def timed(*args: Any, **kwargs: Any) -> Any:
                start = time.process_time()
                result = solve(*args, **kwargs)
                self.solve_cpu_s[-1] += time.process_time() - start
                return result

            chain.solve = timed

    def plan(self, planner_input: PlannerInput) -> PlannerOutput:
        self.solve_cpu_s.append(0.0)
        start = time.process_time()
        output = self.inner.plan(planner_input)
        self.plan_cpu_s.append(time.process_time() - start)
        return output

    def _plan(self, planner_input: PlannerInput) -> PlannerOutput:
        return self.inner.plan(planner_input)  # pragma: no cover - plan() is overridden


def bench_episode(sc: Scenario, label: str = "bench") -> tuple[Episode, CpuClock]:
    """The solver benchmark's episode of ``sc``: the ego's MPC (on a :class:`CpuClock`)
    among cars that cruise; the episode and the ego's clock. ``label`` ``fatrop``: the
    ego's chain solves with fatrop (:func:`muacp.planning.fatrop_peer.use_fatrop`)."""
    planner = make_planners(sc)["ego"]
    if label == "fatrop":
        from muacp.planning.fatrop_peer import use_fatrop

        use_fatrop(planner)
    ego = CpuClock(planner)
    planners = {
        v.id: (ego if v.id == "ego" else Cruise(sc.planner.horizon, sc.dt)) for v in sc.vehicles
    }
    return Simulator(sc).run(planners, label), ego


def solver_row(config: str, horizon: int, neighbours: int, steps: int) -> dict[str, Any]:
    """One configuration's figures for horizon ``N`` and ``M`` neighbours (see the module
    docstring)."""
    sc = bench_scenario(horizon, neighbours, steps, CONFIGS[config])
    ep, ego = bench_episode(sc, config)
    k = ep.ids.index("ego")
    outs = [r.vehicles[k].output for r in ep.records]
    ms = np.array([o.solve_time_s * 1e3 for o in outs])
    plan_ms = np.array([o.compute_time_s * 1e3 for o in outs])
    plan_cpu, solve_cpu = np.array(ego.plan_cpu_s) * 1e3, np.array(ego.solve_cpu_s) * 1e3
    states = ep.states()
    lengths = np.array([v.geometry.length for v in sc.vehicles])
    widths = np.array([v.geometry.width for v in sc.vehicles])
    gaps = pair_distances(
        footprint_polygons(
            states[:, [k] + [i for i in range(len(ep.ids)) if i != k]], lengths, widths
        )
    )
    ego_gaps = gaps[:, : len(ep.ids) - 1]
    return {
        "config": config,
        "N": horizon,
        "neighbours": neighbours,
        "steps": steps,
        "median_ms": float(np.median(ms)),
        "p95_ms": float(np.percentile(ms, 95)),
        "p99_ms": float(np.percentile(ms, 99)),
        "max_ms": float(ms.max()),
        "plan_median_ms": float(np.median(plan_ms)),
        "plan_p99_ms": float(np.percentile(plan_ms, 99)),
        "overhead_median_ms": float(np.median(plan_ms - ms)),
        "cpu_median_ms": float(np.median(solve_cpu)),
        "cpu_p99_ms": float(np.percentile(solve_cpu, 99)),
        "plan_cpu_median_ms": float(np.median(plan_cpu)),
        "overhead_cpu_median_ms": float(np.median(plan_cpu - solve_cpu)),
        "fallbacks": int(sum(o.status.fallback for o in outs)),
        "iterations": float(np.mean([o.iterations for o in outs])),
        "failures": int(sum(o.status.solver_failed for o in outs)),
        "backups": int(sum(o.backup for o in outs)),
        "cost": _closed_loop_cost(sc, states[:, k], ep.controls()[:, k]),
        "min_margin_slack": float(ego_gaps.min() - sc.planner.d_min),
    }


def solver_bench(
    horizons=(20, 30, 40), neighbours=(2, 5, 10), steps: int = 60, progress=None
) -> list[dict[str, Any]]:
    """Reference and default configuration, interleaved, for every ``N`` and ``M``."""
    rows = []
    for n in horizons:
        for m in neighbours:
            for config in CONFIGS:
                rows.append(solver_row(config, n, m, steps))
                if progress:
                    progress(rows[-1])
    return rows


def episode_bench(names=EPISODES, progress=None) -> list[dict[str, Any]]:
    """Wall and process CPU time of whole episodes of bundled scenarios (the solvers' build
    included) against simulated time; the planning calls' p99 and largest wall time and the
    backups taken."""
    rows = []
    for name in names:
        sc = load_scenario(name)
        twins = [(name, sc)]
        if sc.humans or sc.traffic.active:
            alone = replace(sc, humans=(), traffic=TrafficSettings())
            twins.append((f"{name} without humans", alone))
        timed = [_episode_row(label, scenario) for label, scenario in twins]
        if len(timed) == 2:  # the runs alone: the second finds the solvers built
            timed[0]["cpu_ratio_without_humans"] = timed[0]["run_cpu_s"] / timed[1]["run_cpu_s"]
        for row in timed:
            rows.append(row)
            if progress:
                progress(row)
    return rows


def _episode_row(name: str, sc: Scenario) -> dict[str, Any]:
    """One timed episode of ``sc`` (its solvers' build included)."""
    start, cpu_start = time.perf_counter(), time.process_time()
    planners = make_planners(sc)
    build, build_cpu = time.perf_counter() - start, time.process_time() - cpu_start
    ep = Simulator(sc).run(planners, "muacp")
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu_start
    calls = [v.output for r in ep.records for v in r.vehicles]
    call_ms = np.array([o.compute_time_s * 1e3 for o in calls])
    return {
        "config": "default",
        "scenario": name,
        "vehicles": len(sc.vehicles),
        "humans": len(ep.traffic_ids),
        "steps": len(ep.records),
        "build_s": build,
        "wall_s": wall,
        "sim_s": len(ep.records) * sc.dt,
        "real_time_factor": wall / (len(ep.records) * sc.dt),
        "cpu_s": cpu,
        "build_cpu_s": build_cpu,
        "run_cpu_s": cpu - build_cpu,
        "cpu_real_time_factor": cpu / (len(ep.records) * sc.dt),
        "call_p99_ms": float(np.percentile(call_ms, 99)),
        "call_max_ms": float(call_ms.max()),
        "deadline_ms": None if sc.solver.deadline is None else sc.solver.deadline * 1e3,
        "backups": int(sum(o.backup for o in calls)),
        "deadline_backups": int(sum(o.status.outcome is Outcome.BACKUP_DEADLINE for o in calls)),
    }


def plane_bench(
    horizon: int = 30, slots: int = 5, calls: int = 2000, seed: int = 0
) -> list[dict[str, Any]]:
    """CPU time [us] of one call of the fast path's plane functions (exact planes and
    separating axes, :mod:`muacp.planning.planes`) over ``slots * horizon`` seeded pairs,
    compiled (:mod:`muacp.planning.compiled`) and run by CasADi's virtual machine, and
    whether the two give the same numbers bit for bit."""
    from muacp.planning.compiled import compiled
    from muacp.planning.planes import pair_function
    from muacp.planning.qp import Buffered

    rng = np.random.default_rng(seed)
    k = slots * horizon

    def poses() -> np.ndarray:
        return np.column_stack(
            [rng.uniform(-20, 20, k), rng.uniform(-6, 6, k), rng.normal(0.0, 0.3, k)]
        )

    args = (poses(), poses(), np.column_stack([rng.uniform(1, 8, k), rng.uniform(0.8, 1.3, k)]))
    args += (np.array([2.25, 0.9]),)
    rows = []
    for exact in (True, False):
        vm = pair_function(exact).map(
            f"bench_{'plane' if exact else 'axis'}_{k}", "serial", k, [3], []
        )
        fns = {"vm": vm, "compiled": compiled(vm)}
        us, outs = {}, {}
        for label, fn in fns.items():
            buf = Buffered(fn)
            outs[label] = [r.copy() for r in buf(*args)]
            start = time.process_time()
            for _ in range(calls):
                buf.run()
            us[label] = (time.process_time() - start) / calls * 1e6
        rows.append(
            {
                "function": "planes" if exact else "axes",
                "pairs": k,
                "calls": calls,
                "compiled": fns["compiled"] is not vm,
                "vm_us": us["vm"],
                "compiled_us": us["compiled"],
                "speedup": us["vm"] / us["compiled"],
                "identical": all(
                    np.array_equal(a, b) for a, b in zip(outs["vm"], outs["compiled"], strict=True)
                ),
            }
        )
    return rows


def ratios(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Each peer (:data:`PEERS`: plain IPOPT, fatrop) over the default: wall median and p99,
    CPU median, per ``N`` and ``M``; and the closed-loop cost of the default over the
    peer's."""
    out = []
    for ref in (r for r in rows if r["config"] in PEERS):
        dflt = next(
            r
            for r in rows
            if r["config"] == "default"
            and r["N"] == ref["N"]
            and r["neighbours"] == ref["neighbours"]
        )
        out.append(
            {
                "peer": ref["config"],
                "N": ref["N"],
                "neighbours": ref["neighbours"],
                "median_ratio": ref["median_ms"] / dflt["median_ms"],
                "p99_ratio": ref["p99_ms"] / dflt["p99_ms"],
                "cpu_median_ratio": ref["cpu_median_ms"] / dflt["cpu_median_ms"],
                "cost_ratio": dflt["cost"] / ref["cost"],
            }
        )
    return out
