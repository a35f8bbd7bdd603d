"""Defaults of the experiments, in a module that imports nothing heavy.

The command line shows them in its help, so building the parser (``muacp --help``) reads
them from here instead of importing the experiments themselves (and SciPy, Matplotlib and
CasADi with them). :mod:`muacp.experiments.studies.experiment`,
:mod:`muacp.experiments.studies.margins` and :mod:`muacp.experiments.studies.mixed`
re-export them under their own names (``MAX_RUNS``; ``SIGMAS``, ``TAUS``, ``RUNS``;
``SETTINGS``, ``RUNS``, ...).
"""

from __future__ import annotations

from typing import Any

from muacp.errors import ScenarioError

MAX_RUNS = 100_000
"""Most runs per scenario, method and grid point."""
MAX_POINTS = 10_000
"""Most points of a sweep's grid."""
MAX_EPISODES = 1_000_000
"""Most episodes of one experiment."""


def check_size(runs: int, points: int, episodes: int) -> None:
    """Refuse an experiment too large to mean anything but a typo (every kind of experiment
    checks its size here).

    :raises ScenarioError: more than :data:`MAX_RUNS` runs, :data:`MAX_POINTS` grid points
        or :data:`MAX_EPISODES` episodes
    """
    if runs > MAX_RUNS:
        raise ScenarioError(f"runs: at most {MAX_RUNS} per scenario, method and point, got {runs}")
    if points > MAX_POINTS:
        raise ScenarioError(f"grid: at most {MAX_POINTS} points, got {points}")
    if episodes > MAX_EPISODES:
        raise ScenarioError(
            f"runs: the experiment would run {episodes} episodes, at most {MAX_EPISODES}"
        )


# The margin trade-off (:mod:`muacp.experiments.studies.margins`)

MARGIN_SIGMAS = (0.1, 0.3, 1.0)
"""Default V2V connectivity probabilities ``sigma``."""
MARGIN_TAUS = (0.0, 1.0)
"""Default correlation times of the perception errors [s]."""
MARGIN_RUNS = 102
"""Default runs per noise setting and arm (17 per scenario)."""

# Mixed traffic (:mod:`muacp.experiments.studies.mixed`)

MIXED_PERCEPTION: dict[str, Any] = {
    "perception.model": "noise",
    "perception.confidence_model": "coupled",
    "perception.failures.detection": "range_occlusion",
    "perception.failures.size_error": 0.1,
    "perception.failures.anonymous": True,
}
"""The perception of every setting but ``lidar``: coupled noise with misses, size errors
and no ids."""

MIXED_HUMANS: dict[str, Any] = {
    "traffic.density": 20.0,
    "traffic.speed_offset": [-3.0, 1.0],
    "traffic.trucks": 0.1,
}
"""The human-driven cars: 20 per km and lane over the fleet's stretch, 100 m behind to
150 m ahead, speeds from 3 m/s below to 1 m/s above the fleet's mean start speed, one in
ten a truck; drivers drawn per car from :class:`muacp.models.driver.DriverSpread`."""

MIXED_HEADLINE: dict[str, Any] = {
    **MIXED_PERCEPTION,
    **MIXED_HUMANS,
    "communication.sigma": 0.1,
    "planner.plan_memory": 10,
}
"""The headline setting's fields."""

MIXED_SETTINGS: dict[str, dict[str, Any]] = {
    "density=20 check=on": MIXED_HEADLINE,
    "density=20 check=off": {**MIXED_HEADLINE, "planner.check_steps": 0},
    "density=0": {**MIXED_HEADLINE, "traffic.density": 0.0},
    "density=10": {**MIXED_HEADLINE, "traffic.density": 10.0},
    "density=30": {**MIXED_HEADLINE, "traffic.density": 30.0},
    "lidar": {
        **MIXED_HEADLINE,
        "perception.model": "lidar",
        "perception.confidence_model": "constant",
    },
    "sigma=0.3": {**MIXED_HEADLINE, "communication.sigma": 0.3},
    "sigma=1": {**MIXED_HEADLINE, "communication.sigma": 1.0},
    "plan_memory=0": {**MIXED_HEADLINE, "planner.plan_memory": 0},
}
"""Every setting by name: the headline pair first, then the sensitivity settings."""
MIXED_HEADLINE_SETTINGS = ("density=20 check=on", "density=20 check=off")
"""The settings run with ``runs`` runs; the others with ``sensitivity_runs``."""
MIXED_RUNS = 100
"""Default runs per headline setting and arm."""
MIXED_SENSITIVITY_RUNS = 30
"""Default runs per sensitivity setting and arm."""
