"""Injected faults, each against what it must do, counted by hand: burst
statistics against the Gilbert-Elliott closed form, exact latency, detector drops, forced
planner failures, stuck and limited actuators; and MUACP without a collision under each."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from muacp.experiments.running.run import run_episode
from muacp.planning.interface import Planner, PlannerInput, PlannerOutput
from muacp.planning.world import PlanMemory
from muacp.scenario import load_scenario
from muacp.sensing import Detection, Message, PerfectChannel
from muacp.simulation.faults import FaultInjector
from muacp.simulation.simulator import Simulator
from muacp.uncertainty.communication import FusedTrack
from muacp.uncertainty.faults import (
    ActuatorFault,
    BurstLoss,
    Delay,
    DetectorDrop,
    FaultSettings,
    GilbertElliott,
    PlannerFailure,
)


class Scripted(Planner):
    """Commands ``control(step)``; keeps every input it got."""

    method = "scripted"

    def __init__(self, control):
        self.control = control
        self.inputs = []

    def _plan(self, inp):
        self.inputs.append(inp)
        u = np.asarray(self.control(inp.step), dtype=float)
        return PlannerOutput(u, np.repeat(inp.ego[None], 3, axis=0), u[None])


def with_faults(scenario, **blocks):
    return replace(scenario, faults=replace(FaultSettings(), **blocks))


def constant_planners(scenario, u=(0.0, 0.0)):
    return {v.id: Scripted(lambda step, u=u: u) for v in scenario.vehicles}


# -- V2V burst losses -------------------------------------------------------------------------


def runs_of(flags: np.ndarray) -> np.ndarray:
    """Lengths of the runs of True in ``flags``."""
    padded = np.concatenate([[False], flags, [False]]).astype(int)
    edges = np.flatnonzero(np.diff(padded))
    return edges[1::2] - edges[::2]


def test_gilbert_elliott_matches_its_closed_form():
    settings = BurstLoss(p_good_to_bad=0.05, p_bad_to_good=0.25, loss=0.8)
    link, rng = GilbertElliott(settings), np.random.default_rng(3)
    lost, bad = np.zeros(200_000, bool), np.zeros(200_000, bool)
    for t in range(lost.size):
        lost[t] = link.step(rng)
        bad[t] = link.bad
    closed = 0.05 / (0.05 + 0.25) * 0.8
    assert settings.stationary_loss == pytest.approx(closed)
    assert lost.mean() == pytest.approx(closed, abs=0.01)
    assert runs_of(bad).mean() == pytest.approx(1 / 0.25, rel=0.05)


def test_burst_losses_through_the_channel_per_link(scenario):
    """With ``loss = 1`` a burst is a bad period: mean length ``1 / p_bg`` per link, loss
    rate ``p_gb / (p_gb + p_bg)``; each receiver's links are independent chains."""
    sc = with_faults(scenario, v2v_burst=BurstLoss(p_good_to_bad=0.1, p_bad_to_good=0.4))
    injector = FaultInjector(sc, np.random.default_rng(8))
    channel = injector.channel(PerfectChannel())
    got = {"lv": [], "fv": []}
    for t in range(1, 40_001):
        sent = (Message("lv", t - 1, np.zeros(4)), Message("fv", t - 1, np.zeros(4)))
        for receiver in got:
            got[receiver].append(bool(channel.deliver(receiver, sent, t * sc.dt, None)))
    lost = {r: ~np.array(v) for r, v in got.items()}
    for flags in lost.values():
        assert flags.mean() == pytest.approx(0.1 / 0.5, abs=0.015)
        assert runs_of(flags).mean() == pytest.approx(1 / 0.4, rel=0.06)
    assert abs(np.corrcoef(lost["lv"], lost["fv"])[0, 1]) < 0.05
    assert injector.record().counts["v2v_burst"]["lost"] == sum(f.sum() for f in lost.values())


def test_every_method_meets_the_same_faults(scenario):
    sc = with_faults(scenario, v2v_burst=BurstLoss(p_good_to_bad=0.2, p_bad_to_good=0.3))
    a = Simulator(sc).run(constant_planners(sc), "a", seed=4, steps=60)
    b = Simulator(sc).run(constant_planners(sc, (1.0, 0.02)), "b", seed=4, steps=60)
    assert a.faults.acted == b.faults.acted and a.faults.counts["v2v_burst"]["lost"] > 5
    heard = [[v.received for v in r.vehicles] for r in a.records]
    assert heard == [[v.received for v in r.vehicles] for r in b.records]


def test_a_scenario_without_faults_runs_as_before(scenario):
    """An all-default block (and one whose kinds are set but cannot act) wraps nothing and
    draws nothing: the same ground truth, no fault record."""
    idle = with_faults(scenario, v2v_burst=BurstLoss(p_good_to_bad=0.0, p_bad_to_good=0.5))
    assert not idle.faults.active and not scenario.faults.active
    runs = [
        Simulator(s).run(constant_planners(s, (0.5, 0.01)), "c", seed=2, steps=20)
        for s in (scenario, idle)
    ]
    assert np.array_equal(runs[0].states(), runs[1].states())
    assert runs[0].faults is None and runs[1].faults is None


# -- latency ----------------------------------------------------------------------------------


def test_latency_delivers_exactly_late_with_the_sent_step(scenario):
    sc = with_faults(scenario, v2v_delay=Delay(steps=3))
    planners = constant_planners(sc)
    ep = Simulator(sc).run(planners, "c", seed=0, steps=12)
    for inp in planners["lv"].inputs:
        steps = [m.step for m in inp.messages]
        assert steps == ([inp.step - 4] if inp.step >= 4 else []), inp.step
        for m in inp.messages:  # the state is the sender's at its send step, not now
            assert m.state == pytest.approx(ep.records[m.step].vehicles[1].state)
    assert ep.faults.counts["v2v_delay"]["delayed"] == 2 * (12 - 4)


def test_a_late_plan_is_read_at_its_age():
    plan = np.arange(40.0).reshape(10, 4)
    memory = PlanMemory(steps=10)
    det = Detection("b", np.zeros(4), 4.5, 1.8)
    inp = PlannerInput(7, np.zeros(4), np.zeros(2), (det,), (Message("b", 3, plan[0], plan),))
    out = memory.recall({"b": FusedTrack(det, None)}, inp)
    assert out["b"].plan == pytest.approx(plan[3:])  # age 4: row 4 is now, row 3 one ago


# -- detector drop ----------------------------------------------------------------------------


def test_a_detector_drop_hides_the_target_on_exactly_its_steps(scenario):
    drop = DetectorDrop(vehicle="lv", target="fv", start=5, steps=3)
    sc = with_faults(scenario, detector_drop=drop)
    planners = constant_planners(sc)
    ep = Simulator(sc).run(planners, "c", seed=0, steps=12)
    blind = [inp.step for inp in planners["lv"].inputs if not inp.detections]
    assert blind == [5, 6, 7]
    assert all(inp.detections for inp in planners["fv"].inputs)
    assert ep.faults.acted == tuple((t, "lv", "detector_drop") for t in (5, 6, 7))
    assert ep.faults.counts["detector_drop"] == {"dropped": 3, "windows": 1}


def test_random_drop_windows_last_k_steps(scenario):
    sc = with_faults(scenario, detector_drop=DetectorDrop(steps=4, probability=0.05))
    planners = constant_planners(sc)
    ep = Simulator(sc).run(planners, "c", seed=1, steps=400)
    for vid, p in planners.items():
        blind = np.array([not inp.detections for inp in p.inputs])
        lengths = runs_of(blind)
        assert len(lengths) > 3
        # windows are k long; one that opens as another ends makes a multiple of k
        assert all(n % 4 == 0 for n in lengths[:-1]), (vid, lengths)
    windows = ep.faults.counts["detector_drop"]["windows"]
    assert ep.faults.vehicle_steps()["detector_drop"] <= 4 * windows


# -- planner failure --------------------------------------------------------------------------


def test_a_failed_planner_takes_the_backup_on_exactly_its_steps():
    sc = load_scenario("lane_change_3", {"steps": 30})
    sc = with_faults(sc, planner_failure=PlannerFailure(vehicle="fv1", start=10, steps=4))
    ep, m = run_episode(sc, "muacp", seed=0)
    k = ep.ids.index("fv1")
    forced = [r.step for r in ep.records if r.vehicles[k].output.status.detail == "fault:planner"]
    assert forced == [10, 11, 12, 13]
    for t in forced:
        assert ep.records[t].vehicles[k].output.backup
        assert ep.records[t].vehicles[k].output.status.solver == ""
    others = [r.vehicles[j].output.status.detail for r in ep.records for j in range(3) if j != k]
    assert "fault:planner" not in others
    assert m.faults["kinds"]["planner_failure"] == {"steps": 4, "windows": 1}
    assert m.vehicles[k].backup_activations >= 4


# -- actuator ---------------------------------------------------------------------------------


def applied_accel(ep, k):
    v = ep.states()[:, k, 3]
    return np.diff(v) / ep.scenario.dt


def test_a_stuck_actuator_holds_the_command_of_its_first_step(scenario):
    sc = with_faults(scenario, actuator=ActuatorFault(vehicle="fv", start=5, steps=4))
    planners = {"lv": Scripted(lambda t: (0.0, 0.0)), "fv": Scripted(lambda t: (0.1 * t, 0.0))}
    ep = Simulator(sc).run(planners, "c", seed=0, steps=12)
    expected = [0.5 if 5 <= t < 9 else 0.1 * t for t in range(12)]
    assert applied_accel(ep, 1) == pytest.approx(expected)
    assert applied_accel(ep, 0) == pytest.approx(np.zeros(12))
    # the planner is told what it commanded, not what the stuck actuator did
    assert planners["fv"].inputs[7].last_input == pytest.approx([0.6, 0.0])
    assert ep.faults.counts["actuator"] == {"steps": 4, "windows": 1}


def test_a_limited_actuator_scales_the_range_and_the_steering_rate(scenario):
    fault = ActuatorFault(
        vehicle="fv",
        mode="limit",
        start=3,
        steps=5,
        accel_scale=0.5,
        steer_rate_scale=0.25,
    )
    sc = with_faults(scenario, actuator=fault)
    planners = {"lv": Scripted(lambda t: (0.0, 0.0)), "fv": Scripted(lambda t: (3.0, 0.0))}
    ep = Simulator(sc).run(planners, "c", seed=0, steps=10)
    expected = [2.0 if 3 <= t < 8 else 3.0 for t in range(10)]
    assert applied_accel(ep, 1) == pytest.approx(expected)

    injector = FaultInjector(sc, np.random.default_rng(0))
    steer = [injector.commands(t, {"fv": np.array([0.0, 0.1])})["fv"][1] for t in range(6)]
    rate = 0.25 * sc.limits.ddelta_max * sc.dt
    assert steer == pytest.approx([0.1, 0.1, 0.1, 0.1, 0.1, 0.1])  # no change, no limit
    injector = FaultInjector(sc, np.random.default_rng(0))
    steps = [injector.commands(t, {"fv": np.array([0.0, 0.01 * t])})["fv"][1] for t in range(6)]
    assert steps == pytest.approx([0.0, 0.01, 0.02, 0.02 + rate, 0.02 + 2 * rate, 0.02 + 3 * rate])


# -- MUACP under every fault --------------------------------------------------------------------

EVERY_FAULT = {
    "v2v_burst": {"faults.v2v_burst": {"p_good_to_bad": 0.1, "p_bad_to_good": 0.2}},
    "v2v_delay": {"faults.v2v_delay": {"steps": 5}},
    "v2v_corrupt": {"faults.v2v_corrupt": {"p_nan": 0.1, "p_jump": 0.1}},
    "detector_drop": {"faults.detector_drop": {"start": 20, "steps": 10}},
    "planner_failure": {"faults.planner_failure": {"start": 20, "steps": 10}},
    "actuator": {"faults.actuator": {"vehicle": "fv1", "start": 20, "steps": 10}},
}


@pytest.mark.parametrize("kind", list(EVERY_FAULT))
def test_muacp_keeps_clear_of_collisions_under_each_fault(kind):
    sc = load_scenario("lane_change_6", EVERY_FAULT[kind])
    assert sc.faults.kinds == (kind,)
    _, m = run_episode(sc, "muacp", seed=0)
    assert not m.collision
    assert m.faults["vehicle_steps"][kind] > 0
    row = m.row()
    assert row["fault_steps"] == sum(m.faults["vehicle_steps"].values())


def test_a_fault_sweep_keeps_every_row_and_its_fault_columns(tmp_path):
    """Whole ``faults`` blocks as grid values, next to a point without faults: every row
    is written, the fault columns filled where faults ran and empty where none did."""
    import csv

    from muacp.experiments.studies.experiment import run_sweep, sweep_from_file

    cfg = tmp_path / "s.yaml"
    cfg.write_text(
        "name: s\nscenarios: [lane_change_3]\nmethods: [muacp, tcm]\nruns: 2\nsteps: 6\n"
        "grid:\n  faults:\n    - {}\n    - {v2v_corrupt: {p_nan: 0.5}}\n"
    )
    summary = run_sweep(sweep_from_file(cfg), tmp_path / "out")
    assert len(summary) == 4 and all(r["runs"] == 2 and r["errors"] == 0 for r in summary)
    with open(tmp_path / "out" / "runs.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 8
    for row in rows:
        faulty = "v2v_corrupt" in row["point"]
        assert (row["fault_steps"] != "") == faulty, row
        if faulty:
            assert int(row["rejected_messages"]) > 0
