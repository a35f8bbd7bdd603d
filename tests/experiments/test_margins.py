"""The margins experiment: paired seeds over arms, its table and figure, identical tables
from the same seed."""

from __future__ import annotations

import json

import pytest
from tests.experiments.rows import NO_DEADLINE, read_csv, untimed

from muacp.experiments.measures.tables import margins_markdown, summarize
from muacp.experiments.running.runner import run_plan
from muacp.experiments.studies.experiment import plan_from_definition
from muacp.experiments.studies.margins import ARMS, MARGIN_SCENARIOS, margins_jobs, margins_plan
from muacp.scenario import ScenarioError, load_scenario
from muacp.visualization.plots import plot_margin_tradeoff


def test_every_arm_of_a_noise_setting_runs_the_same_seeds_and_scenarios():
    jobs = margins_jobs(runs=8, seed=3, sigmas=(0.1, 0.3), taus=(1.0,))
    assert len(jobs) == 2 * 8 * len(ARMS)
    by_setting: dict[str, dict[int, set]] = {}
    for job in jobs:
        labels = dict(job.labels)
        fields = dict(job.overrides)
        assert fields["perception.confidence_model"] == "coupled"
        assert fields["perception.correlation_time"] == 1.0
        assert labels["noise"] == f"sigma={fields['communication.sigma']:g} tau=1"
        assert job.scenario == MARGIN_SCENARIOS[job.run % len(MARGIN_SCENARIOS)]
        arm = next(a for a in ARMS if a.label == labels["arm"])
        assert job.method == arm.method
        if arm.key is not None:
            assert fields[arm.key] == arm.value
        by_setting.setdefault(labels["noise"], {}).setdefault(job.run, set()).add(job.seed)
    for runs in by_setting.values():
        assert all(len(seeds) == 1 for seeds in runs.values())  # paired over the arms
    first, second = ({r: s.pop() for r, s in runs.items()} for runs in by_setting.values())
    assert set(first.values()).isdisjoint(second.values())  # settings draw their own seeds


def test_an_override_changes_no_seed_and_cannot_set_what_is_varied():
    plain = margins_jobs(runs=3, seed=0, sigmas=(0.3,), taus=(0.0,))
    longer = margins_jobs(runs=3, seed=0, sigmas=(0.3,), taus=(0.0,), overrides={"dt": 0.1})
    assert [j.seed for j in plain] == [j.seed for j in longer]
    assert all(dict(j.overrides)["dt"] == 0.1 for j in longer)
    with pytest.raises(ScenarioError, match="--set communication.sigma"):
        margins_jobs(runs=1, seed=0, overrides={"communication.sigma": 0.5})
    with pytest.raises(ScenarioError, match="--sigma: a value is listed twice"):
        margins_jobs(runs=1, seed=0, sigmas=(0.3, 0.3))


def test_every_arm_loads_as_the_scenario_it_claims():
    job = next(
        j for j in margins_jobs(1, 0, (0.3,), (1.0,)) if dict(j.labels)["arm"] == "tcm d_min=2"
    )
    sc = load_scenario(job.scenario, dict(job.overrides))
    assert (sc.planner.d_min, sc.perception.model, sc.perception.confidence_model) == (
        2.0,
        "noise",
        "coupled",
    )
    assert sc.communication.sigma.value(0.0) == pytest.approx(0.3)


def _row(noise, family, margin, runs, crashes, wins, nav):
    return [
        {
            "noise": noise,
            "family": family,
            "margin": margin,
            "arm": f"{family} {margin}",
            "scenario": "s",
            "method": family,
            "run": i,
            "success": i < wins,
            "collision": i < crashes,
            "navigation_time": nav,
            "avg_velocity": 10.0,
            "avg_heading": 0.0,
            "backup_activations": 1,
            "failure_reasons": "",
            "solve_ms_median": 1.0,
        }
        for i in range(runs)
    ]


def test_the_table_gives_both_rates_with_their_wilson_intervals(tmp_path):
    rows = _row("sigma=0.3 tau=1", "tcm", 0.5, 10, 1, 9, 3.0) + _row(
        "sigma=0.3 tau=1", "muacp", 2.0, 10, 0, 10, 3.5
    )
    summary = summarize(rows, ("noise", "family", "margin", "arm"))
    md = margins_markdown(summary, "t")
    # Wilson 95 % for 1 of 10: [0.0179, 0.4042]; 9 of 10: [0.5958, 0.9821]; 0 of 10: [0, 0.2775]
    assert "| tcm 0.5 | 10 | 0.100 [0.018, 0.404] | 0.900 [0.596, 0.982] | 3.00 |" in md
    assert "| muacp 2.0 | 10 | 0.000 [0.000, 0.278] | 1.000 [0.722, 1.000] | 3.50 |" in md
    plot_margin_tradeoff(summary, tmp_path / "m.png")
    assert (tmp_path / "m.png").stat().st_size > 10_000


def test_the_same_seed_gives_the_same_tables_and_the_plan_rebuilds(tmp_path):
    plan = margins_plan(runs=1, seed=5, sigmas=(0.3,), taus=(1.0,), steps=2, overrides=NO_DEADLINE)
    assert plan_from_definition(json.loads(json.dumps(plan.definition))) == plan
    tables = []
    for name in ("a", "b"):
        run_plan(plan, tmp_path / name)
        assert (tmp_path / name / "margins.png").is_file()
        md = (tmp_path / name / "margins.md").read_text()
        summary, paired = md.split("against muacp d_max=2 on the same seeds")
        assert summary.count("\n| ") == len(ARMS) + 1  # the header and one row per arm
        assert paired.count("\n| ") == len(ARMS)  # the header and every other arm
        tables.append(untimed(read_csv(tmp_path / name / "margins.csv")))
        tables.append(read_csv(tmp_path / name / "margins_paired.csv"))
    assert tables[0] == tables[2]
    assert tables[1] == tables[3]
    assert [r["arm"] for r in tables[0]] == [a.label for a in ARMS]
