"""The mixed-traffic experiment: paired seeds across arms and settings, its refusals, and a
tiny run that writes the tables and figures (collisions split by kind)."""

from __future__ import annotations

import csv

import pytest

from muacp.cli import main
from muacp.experiments.running.runner import run_plan
from muacp.experiments.studies.experiment import plan_from_definition
from muacp.experiments.studies.margins import ARMS
from muacp.experiments.studies.mixed import (
    MIXED_SCENARIOS,
    SETTINGS,
    mixed_jobs,
    mixed_plan,
    pick_arms,
)
from muacp.scenario import ScenarioError, load_scenario


def test_every_arm_and_setting_runs_the_same_seeds_and_starts():
    jobs = mixed_jobs(3, 2, 7, ("density=20 check=on", "lidar"))
    assert len(jobs) == (3 + 2) * len(ARMS)
    by_run = {}
    for job in jobs:
        labels = dict(job.labels)
        by_run.setdefault(job.run, set()).add((job.seed, job.scenario))
        assert job.scenario == MIXED_SCENARIOS[job.run % len(MIXED_SCENARIOS)]
        fields = dict(job.overrides)
        assert fields["traffic.density"] == 20.0 and fields["communication.sigma"] == 0.1
        if labels["setting"] == "lidar":
            assert fields["perception.model"] == "lidar"
    assert all(len(pairs) == 1 for pairs in by_run.values())  # one seed per run, all arms
    off = dict(mixed_jobs(1, 0, 0, ("density=20 check=off",))[0].overrides)
    assert off["planner.check_steps"] == 0


def test_every_setting_loads_on_every_start():
    for fields in SETTINGS.values():
        for name in MIXED_SCENARIOS:
            sc = load_scenario(name, fields)
            assert sc.traffic.active or fields["traffic.density"] == 0.0


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"settings": ("nope",)}, "--settings: unknown setting 'nope'"),
        ({"settings": ("lidar", "lidar")}, "--settings: give each setting once"),
        ({"overrides": {"traffic.density": 5}}, "--set traffic.density: the mixed experiment"),
        ({"arms": ["tcm d_min=9"]}, "--arms: unknown arm 'tcm d_min=9'"),
    ],
)
def test_bad_requests_are_refused_with_one_line(kwargs, message):
    with pytest.raises(ScenarioError) as err:
        mixed_plan(**{"runs": 1, "sensitivity_runs": 1, **kwargs})
    assert message in str(err.value)


def test_the_definition_rebuilds_the_same_plan():
    plan = mixed_plan(2, 1, 3, ("sigma=1",), 10, None, ["sem", "muacp d_max=2"])
    again = plan_from_definition(plan.definition)
    assert again.jobs == plan.jobs and [a.label for a in pick_arms(["sem"])] == ["sem"]


def test_a_tiny_run_writes_tables_and_figures(tmp_path):
    plan = mixed_plan(1, 0, 0, ("density=20 check=on",), 6, None, ["muacp d_max=2", "sem"])
    run_plan(plan, tmp_path / "mixed")
    folder = tmp_path / "mixed"
    for name in ("runs.csv", "mixed.csv", "mixed.md", "mixed_paired.csv", "mixed_collisions.png"):
        assert (folder / name).is_file(), name
    rows = list(csv.DictReader((folder / "runs.csv").read_text().splitlines()))
    assert len(rows) == 2 and all(int(r["human_vehicles"]) > 0 for r in rows)
    summary = list(csv.DictReader((folder / "mixed.csv").read_text().splitlines()))
    assert {r["arm"] for r in summary} == {"muacp d_max=2", "sem"}
    assert all("runs_human_into_fleet" in r for r in summary)
    text = (folder / "mixed.md").read_text()
    assert "collisions by kind" in text and "collision McNemar p" in text


def test_cli_refuses_mixed_flags_elsewhere(tmp_path, capsys):
    assert main(["experiment", "margins", "--settings", "lidar", "--out", str(tmp_path)]) == 2
    assert "--settings: only with mixed" in capsys.readouterr().err
