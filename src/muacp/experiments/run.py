"""Run one scenario with one method: build planners, simulate, measure."""

from __future__ import annotations

from typing import Any

from muacp.config import Scenario
from muacp.experiments.metrics import episode_metrics
from muacp.planning.factory import make_planners
from muacp.simulation.simulator import Episode, Simulator


def run_episode(
    scenario: Scenario, method: str = "muacp", seed: int | None = None, progress: bool = False
) -> tuple[Episode, dict[str, Any]]:
    """Simulate ``scenario`` with ``method`` and return the episode and its metrics."""
    planners = make_planners(scenario, method)
    episode = Simulator(scenario).run(planners, method, seed=seed, progress=progress)
    return episode, episode_metrics(episode)
