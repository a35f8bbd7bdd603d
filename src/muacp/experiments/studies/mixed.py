"""Mixed traffic: does the uncertainty-aware margin pay around vehicles that can only be seen?

Eq. (21)'s margin ``d_kj = d_min + (1 - rho_kj) d_max`` can only matter where a neighbour
is known from perception. With every vehicle a connected fleet member and the link up, a
cooperative planner predicts its neighbours from their own plans. This experiment puts
human-driven cars (:mod:`muacp.simulation.humans`, IDM and MOBIL drivers drawn timid to
aggressive, politeness 0 included) in and around the fleet, in every lane and inside the
gaps it merges into, and perceives them the way sensors do:

* the coupled noise model (``rho`` from range and occlusion, the error growing with
  ``1 - rho``), boxes missed with probability falling with range and occlusion, box sizes
  off by up to 10 %, and no ground-truth ids (each vehicle associates its own tracks,
  :mod:`muacp.uncertainty.association`), :data:`PERCEPTION`;
* V2V links up with probability ``sigma`` (eq. 18), plans remembered for ``plan_memory``
  steps, margins following the source of each prediction
  (:func:`muacp.planning.neighbours.margin_confidence`).

Settings (:data:`SETTINGS`): the headline, 20 human cars per km and lane with ``sigma``
0.1 and plan memory 10, with the pre-collision check on and off (off: the margins carry
safety alone); the sensitivity settings change one thing each (density 0, 10, 30; lidar
perception; ``sigma`` 0.3, 1; plan memory 0), check on. The starts
(:data:`MIXED_SCENARIOS`) are the interaction suite's six and Table I's two; run ``r`` of
every setting is start ``r mod 8`` with the seed ``run_seed(seed, 0, r)``, so every arm and
every setting runs the same seeds (paired). The arms are those of the margins experiment
(:data:`muacp.experiments.studies.margins.ARMS`).

Outputs as the margins experiment's, grouped by ``setting``: ``mixed.csv`` / ``.md``
(collision and success rates with Wilson intervals, the runs with a collision of each kind:
fleet-fleet, fleet into human, human into fleet; the median smallest TTC to a human),
``mixed_paired.csv`` (every arm against MUACP ``d_max = 2`` seed by seed: Newcombe's paired
intervals, McNemar on success and on collisions, paired t on navigation time),
``mixed.png`` (the trade-off) and ``mixed_collisions.png`` (the collision split).
"""

from __future__ import annotations

from typing import Any

from muacp.experiments.running.jobs import Job, run_seed
from muacp.experiments.running.runner import ExperimentPlan
from muacp.experiments.studies.defaults import MIXED_HEADLINE as HEADLINE  # noqa: F401 - re-exported
from muacp.experiments.studies.defaults import MIXED_HEADLINE_SETTINGS as HEADLINE_SETTINGS
from muacp.experiments.studies.defaults import MIXED_HUMANS as HUMANS  # noqa: F401 - re-exported
from muacp.experiments.studies.defaults import MIXED_PERCEPTION as PERCEPTION  # noqa: F401 - re-exported
from muacp.experiments.studies.defaults import MIXED_RUNS as RUNS
from muacp.experiments.studies.defaults import MIXED_SENSITIVITY_RUNS as SENSITIVITY_RUNS
from muacp.experiments.studies.defaults import MIXED_SETTINGS as SETTINGS
from muacp.experiments.studies.defaults import check_size
from muacp.experiments.studies.margins import ARMS, MARGIN_SCENARIOS, Arm, fixed_fields
from muacp.scenario import ScenarioError

MIXED_SCENARIOS = (*MARGIN_SCENARIOS, "table1_3", "table1_6")
"""The starts: the interaction suite (its lidar start left out, as in the margins
experiment) and Table I's three- and six-vehicle lane changes."""


def mixed_jobs(
    runs: int,
    sensitivity_runs: int,
    seed: int,
    settings: tuple[str, ...],
    steps: int | None = None,
    overrides: dict[str, Any] | None = None,
    arms: tuple[Arm, ...] = ARMS,
) -> list[Job]:
    """The episodes: per setting (in the order given), per run, per arm.

    :raises ScenarioError: an unknown or repeated setting, a bad count, or an override of a
        field the experiment sets
    """
    for name in settings:
        if name not in SETTINGS:
            raise ScenarioError(
                f"--settings: unknown setting {name!r} (choose from {', '.join(SETTINGS)})"
            )
    if not settings or len(set(settings)) != len(settings):
        raise ScenarioError("--settings: give each setting once, at least one")
    varied = {k for fields in SETTINGS.values() for k in fields}
    extra = fixed_fields(overrides, varied, arms, steps, "mixed")
    counts = [runs if name in HEADLINE_SETTINGS else sensitivity_runs for name in settings]
    check_size(max(counts), len(settings), sum(counts) * len(arms))
    jobs: list[Job] = []
    for name, count in zip(settings, counts, strict=True):
        for run in range(count):
            scenario = MIXED_SCENARIOS[run % len(MIXED_SCENARIOS)]
            for arm in arms:
                labels = (
                    ("setting", name),
                    ("family", arm.method),
                    ("margin", arm.value),
                    ("arm", arm.label),
                )
                fields = tuple({**SETTINGS[name], **arm.overrides(), **extra}.items())
                job = Job(
                    len(jobs), scenario, arm.method, run_seed(seed, 0, run), run, fields, labels
                )
                jobs.append(job)
    return jobs


def pick_arms(labels: tuple[str, ...] | list[str] | None) -> tuple[Arm, ...]:
    """The arms of :data:`ARMS` named by ``labels`` (e.g. ``tcm d_min=0.5``), in
    :data:`ARMS` order; all of them for None.

    :raises ScenarioError: an unknown label, or one listed twice
    """
    if labels is None:
        return ARMS
    known = {a.label: a for a in ARMS}
    for label in labels:
        if label not in known:
            raise ScenarioError(f"--arms: unknown arm {label!r} (choose from {', '.join(known)})")
    if len(set(labels)) != len(labels) or not labels:
        raise ScenarioError("--arms: give each arm once, at least one")
    return tuple(a for a in ARMS if a.label in labels)


def mixed_plan(
    runs: int = RUNS,
    sensitivity_runs: int = SENSITIVITY_RUNS,
    seed: int = 0,
    settings: tuple[str, ...] | list[str] = tuple(SETTINGS),
    steps: int | None = None,
    overrides: dict[str, Any] | None = None,
    arms: tuple[str, ...] | list[str] | None = None,
) -> ExperimentPlan:
    """The plan of the mixed-traffic experiment (arguments as :func:`mixed_jobs`; ``arms``
    by label, :func:`pick_arms`)."""
    settings = tuple(settings)
    chosen = pick_arms(arms)
    jobs = mixed_jobs(runs, sensitivity_runs, seed, settings, steps, overrides, chosen)
    title = (
        f"Mixed traffic: {runs} runs per headline setting and arm, {sensitivity_runs} per "
        f"sensitivity setting, seed {seed}"
    )
    if steps is not None:
        title += f", {steps} steps"
    if overrides:
        title += ", " + ", ".join(f"{k} = {v}" for k, v in overrides.items())
    definition = {
        "kind": "mixed",
        "runs": runs,
        "sensitivity_runs": sensitivity_runs,
        "seed": seed,
        "settings": list(settings),
        "steps": steps,
        "overrides": dict(overrides or {}),
        "arms": None if arms is None else [a.label for a in chosen],
    }
    keys = ("setting", "family", "margin", "arm")
    return ExperimentPlan(definition, tuple(jobs), keys, "mixed", title)
