"""Closed-loop episodes: success, limits on every executed step, exact gaps (the metrics
themselves are tested in ``tests/experiments/test_metrics.py``)."""

from __future__ import annotations

import numpy as np
import pytest

from muacp.experiments.running.run import run_episode
from muacp.planning.interface import Planner, PlannerOutput
from muacp.scenario import load_scenario
from muacp.simulation.simulator import Simulator, initial_state


class Constant(Planner):
    """A planner that always commands the same input."""

    method = "constant"

    def __init__(self, u):
        self.u = np.asarray(u, dtype=float)
        self.inputs = []

    def _plan(self, inp):
        self.inputs.append(inp)
        return PlannerOutput(self.u, np.repeat(inp.ego[None], 2, axis=0), self.u[None])


def test_simulator_steps_ground_truth_and_passes_messages(scenario):
    planners = {"lv": Constant([0.0, 0.0]), "fv": Constant([1.0, 0.0])}
    ep = Simulator(scenario).run(planners, "constant", steps=4)
    assert len(ep.records) == 4
    z = ep.final["fv"]
    assert z[0] == pytest.approx(10.0 + sum(15.0 + 0.05 * k for k in range(4)) * 0.05)
    assert z[3] == pytest.approx(15.2)
    second = planners["lv"].inputs[1]
    assert [m.sender for m in second.messages] == ["fv"] and second.messages[0].step == 0
    assert [d.id for d in second.detections] == ["fv"]
    assert second.last_input == pytest.approx([0.0, 0.0])


def _check_limits(ep):
    sc = ep.scenario
    lim = sc.limits
    u = ep.controls()
    du = np.diff(np.concatenate([np.zeros((1,) + u.shape[1:]), u]), axis=0)
    assert np.all(np.abs(du[..., 0]) <= lim.da_max + 1e-5)
    assert np.all(np.abs(du[..., 1]) <= lim.ddelta_max * sc.dt + 1e-5)
    assert np.all((u[..., 0] >= lim.a_min - 1e-9) & (u[..., 0] <= lim.a_max + 1e-9))
    assert np.all(np.abs(u[..., 1]) <= lim.delta_max + 1e-9)
    z = ep.states()
    assert np.all((z[..., 3] >= 0) & (z[..., 3] <= lim.v_max + 1e-5))
    for rec in ep.records:  # every planned step too
        for v in rec.vehicles:
            plan_u = v.output.inputs
            assert np.all(np.abs(plan_u[:, 1]) <= lim.delta_max + 1e-5)
            assert np.all(np.abs(np.diff(plan_u[:, 0])) <= lim.da_max + 1e-5)


def test_lane_change_3_succeeds_within_limits():
    sc = load_scenario("lane_change_3")
    ep, m = run_episode(sc)
    assert m.success, m
    assert not m.collision and m.min_gap >= sc.planner.d_min - 0.05
    assert m.solver_failures == 0 and m.backup_activations == 0
    assert m.navigation_time is not None and m.navigation_time < 5.0
    _check_limits(ep)
    for k in range(len(sc.vehicles)):  # all in the target lane at the end
        assert ep.states()[-1, k, 1] == pytest.approx(sc.road.lane_centre(0), abs=0.1)


def _without_timing(metrics):
    out = {k: v for k, v in metrics.items() if k not in ("solve_time_ms", "optimizer_time_ms")}
    out["vehicles"] = [
        {k: v for k, v in veh.items() if k != "solve_time_ms"} for veh in metrics["vehicles"]
    ]
    return out


def test_same_seed_same_episode():
    # no deadline: a call cut short by the machine's load would differ run to run
    sc = load_scenario("lane_change_3", {"solver.deadline": None})
    ep_a, a = run_episode(sc, seed=7)
    ep_b, b = run_episode(sc, seed=7)
    assert np.array_equal(ep_a.states(), ep_b.states())
    assert _without_timing(a.as_dict()) == _without_timing(b.as_dict())


@pytest.mark.slow
@pytest.mark.parametrize("name", ["lane_change_6", "two_way_6lane"])
def test_paper_scenarios_succeed(name):
    sc = load_scenario(name)
    ep, m = run_episode(sc)
    assert m.success, m
    assert m.line_crossings == 0 and not m.collision
    assert m.min_gap >= sc.planner.d_min - 0.05
    _check_limits(ep)


def test_initial_state_respects_lane_direction():
    sc = load_scenario("two_way_6lane")
    z = initial_state(sc, "b_lv")
    assert z[1] == pytest.approx(sc.road.lane_centre(3)) and z[2] == pytest.approx(np.pi)


def test_noisy_episode_is_reproducible_and_seed_dependent():
    # no deadline: a call cut short by the machine's load would differ run to run
    sc = load_scenario("table1_3", {"steps": 8, "solver.deadline": None})
    ep_a, _ = run_episode(sc, "muacp", seed=11)
    ep_b, _ = run_episode(sc, "muacp", seed=11)
    ep_c, _ = run_episode(sc, "muacp", seed=12)
    assert np.array_equal(ep_a.states(), ep_b.states())
    assert not np.array_equal(ep_a.states(), ep_c.states())
    det_a = ep_a.records[3].vehicles[1].detections[0].state
    det_b = ep_b.records[3].vehicles[1].detections[0].state
    assert np.array_equal(det_a, det_b)


def test_every_method_runs_on_every_bundled_scenario_briefly():
    from muacp.experiments.running.run import make_plant
    from muacp.planning.factory import METHODS
    from muacp.scenario import bundled_names

    for name in bundled_names():
        sc = load_scenario(name, {"steps": 2})
        sim = "highway" if sc.traffic.vehicles and not sc.humans else "2d"  # a highway-env start
        for method in METHODS:
            _, m = run_episode(sc, method, plant=make_plant(sc, sim))
            assert m.steps == 2 and not m.collision and m.sim == sim


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2])
def test_unseen_random_scenarios_stay_safe(seed):
    from tests.helpers import random_scenario

    sc = random_scenario(seed)
    ep, m = run_episode(sc)
    assert not m.collision and m.min_gap >= sc.planner.d_min - 0.1
    _check_limits(ep)
