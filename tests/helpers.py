"""Shared test helpers: small scenarios, MPC problem factories, solving by solver name and
one feasibility assertion for every solver (fixtures live in ``conftest.py``)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import shapely

from muacp.config import Scenario, VehicleSpec, Weights
from muacp.models.footprint import corners_of
from muacp.models.limits import Limits
from muacp.models.road import Road
from muacp.models.vehicle import MODELS, VehicleGeometry
from muacp.planning.mpc import OBCAMPC, WarmStart
from muacp.planning.obca import dual_guess
from muacp.planning.problem import MPCProblem, MPCSolution, MPCSpec
from muacp.planning.reference import ReferenceSettings, reference
from muacp.planning.sqp import FastMPC

SOLVERS = ("fast", "ipopt")
"""The two transcriptions of the MPC problem, as :func:`solve` names them."""


def make_scenario(vehicles: list[dict] | None = None, **overrides) -> Scenario:
    """A three-lane scenario: LV in lane 0, one FV in lane 1, unless told otherwise."""
    if vehicles is None:
        vehicles = [
            {"id": "lv", "role": "LV", "lane": 0, "x": 20.0, "v": 15.0},
            {"id": "fv", "role": "FV", "lane": 1, "x": 10.0, "v": 15.0},
        ]
    specs = tuple(VehicleSpec(**v) for v in vehicles)
    road = overrides.pop("road", Road(lanes=3, lane_width=3.7))
    base = Scenario(name="test", vehicles=specs, road=road)
    return replace(base, **overrides)


def random_scenario(seed: int, steps: int = 120) -> Scenario:
    """A random one-way scenario: 2-5 lanes, 3-7 vehicles, 8-28 m/s, starts >= 9 m apart."""
    from muacp.scenario import scenario_from_dict

    rng = np.random.default_rng(seed)
    lanes = int(rng.integers(2, 6))
    n = int(rng.integers(3, 8))
    v0 = float(rng.uniform(8, 28))
    lv_lane = int(rng.integers(0, lanes))
    vehicles = [{"id": "lv", "role": "LV", "lane": lv_lane, "x": 12.0 * n, "v": round(v0, 2)}]
    occupied = {lv_lane: [12.0 * n]}
    for k in range(1, n):
        for _ in range(100):
            lane, x = int(rng.integers(0, lanes)), float(rng.uniform(0, 12.0 * n))
            if all(abs(x - o) > 9.0 for o in occupied.get(lane, [])):
                break
        occupied.setdefault(lane, []).append(x)
        vehicles.append(
            {
                "id": f"f{k}",
                "role": "FV",
                "lane": lane,
                "x": round(x, 2),
                "v": round(v0 + float(rng.uniform(-2, 2)), 2),
            }
        )
    return scenario_from_dict(
        {"name": f"random{seed}", "steps": steps, "road": {"lanes": lanes}, "vehicles": vehicles}
    )


def make_mpc_spec(horizon: int = 15, slots: int = 2, model: str = "exact") -> MPCSpec:
    """A default car's MPC at 20 Hz."""
    return MPCSpec(
        horizon=horizon,
        slots=slots,
        dt=0.05,
        geometry=VehicleGeometry(),
        limits=Limits(),
        weights=Weights(),
        model=model,
    )


def lane_change_problem(spec: MPCSpec, nb_states: list[np.ndarray], margin: float) -> MPCProblem:
    """The ego at 15 m/s in the middle lane heading for lane 0, with the given neighbour
    predictions ``(N+1, 4)`` in the first slots (margin ``margin`` [m])."""
    n, m = spec.horizon, spec.slots
    z0 = np.array([0.0, 5.55, 0.0, 15.0])
    settings = ReferenceSettings(spec.dt, spec.geometry, spec.limits, 1.0, 2.0, 0.3, 5.0)
    zref, _ = reference(
        z0, (5.55, 0.0, 0.0), 1.85, 15.0 * 0.05 * np.arange(n + 1), np.full(n + 1, 15.0),
        settings,
    )  # fmt: skip
    nb_poses = np.zeros((m, n, 3))
    active = np.zeros(m, dtype=bool)
    for j, st in enumerate(nb_states):
        nb_poses[j], active[j] = st[1:, :3], True
    nb_poses[~active, :, 0] = -1e3
    return MPCProblem(
        z0=z0,
        u_prev=np.zeros(2),
        zref=zref,
        nb_poses=nb_poses,
        nb_half=np.full((m, 2), [2.25, 0.9]),
        margins=np.full((m, n), margin),
        active=active,
        y_bounds=(0.9, 10.2),
    )


def ipopt_start(mpc: OBCAMPC, problem: MPCProblem) -> WarmStart:
    """A cold start: straight ahead at 15 m/s, zero inputs, closed-form OBCA duals."""
    sp, n = mpc.spec, mpc.spec.horizon
    states = np.array([problem.z0 + [15.0 * sp.dt * s, 0, 0, 0] for s in range(n + 1)])
    half = np.array([sp.geometry.length / 2, sp.geometry.width / 2])
    gam, mu = dual_guess(states[1:, :3], half, problem.nb_poses, problem.nb_half)
    gam[:, ~problem.active], mu[:, ~problem.active] = 0.0, 0.0
    return WarmStart(mpc.pack(states, np.zeros((n, 2)), gam, mu))


def solve(solver: str, spec: MPCSpec, problem: MPCProblem) -> MPCSolution:
    """Solve ``problem`` from a cold start: ``fast`` (the SQP from zero inputs), ``ipopt``
    (warm-started IPOPT) or ``reference`` (plain IPOPT)."""
    if solver == "fast":
        return FastMPC(spec).solve(problem, np.zeros((spec.horizon, 2)))
    mpc = OBCAMPC(replace(spec, solver=solver))
    return mpc.solve(problem, ipopt_start(mpc, problem))


def assert_feasible(
    solution: MPCSolution,
    problem: MPCProblem,
    spec: MPCSpec,
    margin_tol: float = 1e-3,
    road_tol: float = 0.005,
) -> None:
    """Every constraint of the problem holds in the solution: dynamics (eq. 2 or 11), input
    ranges and rates (eq. 8-9), heading and speed bounds (eq. 7, with the speed cap), the
    road rows (every corner on the road, to ``road_tol`` [m], the soft rows' share) and each
    active slot's margin against the Shapely distance of the footprints (to ``margin_tol``
    [m])."""
    assert solution.success, solution.status
    z, u, lim, n = solution.states, solution.inputs, spec.limits, spec.horizon
    assert z.shape == (n + 1, 4) and u.shape == (n, 2)
    assert z[0] == pytest.approx(problem.z0, abs=1e-6)
    step = MODELS[spec.model]
    for s in range(n):
        assert z[s + 1] == pytest.approx(step(z[s], u[s], spec.geometry, spec.dt), abs=1e-6)
    du = np.diff(np.vstack([problem.u_prev, u]), axis=0)
    assert np.all(np.abs(du[:, 0]) <= lim.da_max + 1e-6)
    assert np.all(np.abs(du[:, 1]) <= lim.ddelta_max * spec.dt + 1e-6)
    assert np.all((u[:, 0] >= lim.a_min - 1e-6) & (u[:, 0] <= lim.a_max + 1e-6))
    assert np.all(np.abs(u[:, 1]) <= lim.delta_max + 1e-6)
    assert np.all(np.abs(z[1:, 2]) <= lim.phi_max + 1e-6)
    v_hi = lim.v_max if problem.v_cap is None else np.minimum(lim.v_max, problem.v_cap[1:])
    assert np.all((z[1:, 3] >= -1e-6) & (z[1:, 3] <= v_hi + 1e-6))
    length, width = spec.geometry.length, spec.geometry.width
    ys = corners_of(z[1:], length, width)[..., 1]
    lo, hi = problem.y_bounds
    assert ys.min() >= lo - width / 2 - road_tol and ys.max() <= hi + width / 2 + road_tol
    ego = shapely.polygons(corners_of(z[1:], length, width))
    for j in np.flatnonzero(problem.active):
        size = 2 * problem.nb_half[j]
        other = shapely.polygons(corners_of(problem.nb_poses[j], size[0], size[1]))
        gaps = shapely.distance(ego, other)
        assert np.all(gaps >= problem.margins[j] - margin_tol), (j, gaps.min())
