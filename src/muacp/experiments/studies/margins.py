"""The margin trade-off: does eq. (21)'s confidence-driven margin beat every fixed margin?

Eq. (21) (``d_kj = d_min + (1 - rho_kj) d_max``) can only pay where the confidence
``rho_kj`` says something about the error. This experiment runs the interaction suite under
the ``noise`` perception with the ``coupled`` confidence model (``rho`` from range and from
how much of the target other boxes hide; the deviation scaled by ``(1 - rho) / (1 -
confidence)``, :class:`muacp.uncertainty.settings.PerceptionSettings`) and V2V links up with
probability ``sigma`` (eq. 18), the errors drawn afresh every step (``correlation_time`` 0,
the paper's reading) or persisting (``tau > 0``), and compares the margin rules (*arms*):

* MUACP across ``d_max`` (eq. 21),
* TCM across fixed margins ``d_min``,
* SEM (no V2V, fixed margin),
* ``cov``: the tracker's chance-constraint margin ``d_min + k sigma`` across ``k``.

A noise setting's run ``r`` is scenario ``r mod 6`` of the suite with the seed
``run_seed(seed, setting, r)``; every arm runs the same seeds (a paired comparison), so
adding an arm or a ``--set`` changes no other arm's episodes. The summary
(``margins.csv`` / ``.md``, :func:`muacp.experiments.measures.tables.margins_markdown`) has one row
per noise setting and arm, the collision and success rates with Wilson intervals against
navigation time and averaged velocity (the paper's metrics, of the tested vehicles);
``margins.png`` (:func:`muacp.visualization.plots.plot_margin_tradeoff`) plots collision
and success rate against navigation time, one curve per method; ``margins_paired.csv``
(:func:`muacp.experiments.measures.tables.margins_paired`) compares every arm with MUACP at the
paper's ``d_max`` seed by seed.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from muacp.experiments.running.jobs import Job, run_seed
from muacp.experiments.running.runner import ExperimentPlan
from muacp.experiments.studies.defaults import MARGIN_RUNS as RUNS
from muacp.experiments.studies.defaults import MARGIN_SIGMAS as SIGMAS
from muacp.experiments.studies.defaults import MARGIN_TAUS as TAUS
from muacp.experiments.studies.defaults import check_size
from muacp.scenario import ScenarioError

MARGIN_SCENARIOS = (
    "interaction_interleave",
    "interaction_four_lane",
    "interaction_trucks",
    "interaction_slow_lv",
    "interaction_standstill",
    "interaction_two_way",
)
"""The interaction suite without ``interaction_lidar`` (its lidar is replaced by the noise
model here, as in ``sweeps/interaction_noise.yaml``)."""

PERCEPTION = {"perception.model": "noise", "perception.confidence_model": "coupled"}
"""The perception of every episode: Table I's deviation ranges at ``rho = 0.7``, scaled
with ``1 - rho``."""


@dataclass(frozen=True)
class Arm:
    """One margin rule: a method, and the value of the field that sets its margin.

    :param method: planning method (the curve it belongs to)
    :param key: dotted scenario field the arm sets (None: the method's defaults)
    :param value: its value
    """

    method: str
    key: str | None = None
    value: float | None = None

    @property
    def label(self) -> str:
        """``method`` or ``method field=value``, e.g. ``tcm d_min=1``."""
        if self.key is None:
            return self.method
        return f"{self.method} {self.key.rsplit('.', 1)[-1]}={self.value:g}"

    def overrides(self) -> dict[str, Any]:
        return {} if self.key is None else {self.key: self.value}


ARMS = (
    *(Arm("muacp", "planner.d_max", v) for v in (1.0, 2.0, 4.0)),
    *(Arm("tcm", "planner.d_min", v) for v in (0.5, 1.0, 1.5, 2.0)),
    Arm("sem"),
    Arm("cov", "tracking.margin_k", 2.0),
)
"""The arms: MUACP at ``d_max`` 1, 2 (the paper's) and 4 m (margins 0.5-4.5 m over
``rho``), TCM at fixed margins 0.5 (the paper's) to 2 m, SEM, and the covariance margin at
``k = 2``."""


def fixed_fields(
    overrides: dict[str, Any] | None,
    varied: set[str],
    arms: tuple[Arm, ...],
    steps: int | None,
    experiment: str,
) -> dict[str, Any]:
    """The fields set in every episode of an experiment over ``arms``: the ``--set``
    overrides and ``steps``.

    :param varied: the fields the experiment sets itself (the arms' keys are added)
    :raises ScenarioError: an override of one of them
    """
    extra = dict(overrides or {})
    varied = varied | {a.key for a in arms if a.key is not None}
    for key in extra:
        if key in varied:
            raise ScenarioError(f"--set {key}: the {experiment} experiment sets it")
    if steps is not None:
        extra["steps"] = steps
    return extra


def noise_label(sigma: float, tau: float) -> str:
    """The summary's name of a noise setting, e.g. ``sigma=0.3 tau=1``."""
    return f"sigma={sigma:g} tau={tau:g}"


def margins_jobs(
    runs: int,
    seed: int,
    sigmas: tuple[float, ...] = SIGMAS,
    taus: tuple[float, ...] = TAUS,
    steps: int | None = None,
    overrides: dict[str, Any] | None = None,
    arms: tuple[Arm, ...] = ARMS,
) -> list[Job]:
    """The episodes: per noise setting (``tau`` outer, ``sigma`` inner), per run, per arm.

    :param overrides: dotted scenario fields set in every episode (the seeds do not depend
        on them); they may not set what the experiment varies
    :raises ScenarioError: a bad count, a repeated value, or an override of a varied field
    """
    for key, values in (("--sigma", sigmas), ("--tau", taus)):
        if not values:
            raise ScenarioError(f"{key}: give at least one value")
        if len(set(values)) != len(values):
            raise ScenarioError(f"{key}: a value is listed twice")
    varied = {*PERCEPTION, "communication.sigma", "perception.correlation_time"}
    extra = fixed_fields(overrides, varied, arms, steps, "margins")
    points = [(s, t) for t in taus for s in sigmas]
    check_size(runs, len(points), runs * len(points) * len(arms))
    jobs: list[Job] = []
    for group, (sigma, tau) in enumerate(points):
        noise = {
            **PERCEPTION,
            "communication.sigma": sigma,
            "perception.correlation_time": tau,
        }
        for run in range(runs):
            run_seed_ = run_seed(seed, group, run)
            scenario = MARGIN_SCENARIOS[run % len(MARGIN_SCENARIOS)]
            for arm in arms:
                labels = (
                    ("noise", noise_label(sigma, tau)),
                    ("family", arm.method),
                    ("margin", arm.value),
                    ("arm", arm.label),
                )
                fields = tuple({**noise, **arm.overrides(), **extra}.items())
                jobs.append(Job(len(jobs), scenario, arm.method, run_seed_, run, fields, labels))
    return jobs


def margins_plan(
    runs: int = RUNS,
    seed: int = 0,
    sigmas: tuple[float, ...] | list[float] = SIGMAS,
    taus: tuple[float, ...] | list[float] = TAUS,
    steps: int | None = None,
    overrides: dict[str, Any] | None = None,
) -> ExperimentPlan:
    """The plan of the margins experiment (arguments as :func:`margins_jobs`)."""
    sigmas, taus = tuple(float(s) for s in sigmas), tuple(float(t) for t in taus)
    jobs = margins_jobs(runs, seed, sigmas, taus, steps, overrides)
    title = f"Margins: {runs} runs per noise setting and arm, seed {seed}"
    if overrides:
        title += ", " + ", ".join(f"{k} = {v}" for k, v in overrides.items())
    definition = {
        "kind": "margins",
        "runs": runs,
        "seed": seed,
        "sigmas": list(sigmas),
        "taus": list(taus),
        "steps": steps,
        "overrides": dict(overrides or {}),
    }
    keys = ("noise", "family", "margin", "arm")
    return ExperimentPlan(definition, tuple(jobs), keys, "margins", title)
