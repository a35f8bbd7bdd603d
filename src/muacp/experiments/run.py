"""Run one scenario with one method: build planners, simulate, measure."""

from __future__ import annotations

from typing import Any

from muacp.config import Scenario
from muacp.experiments.metrics import EpisodeMetrics, episode_metrics
from muacp.planning.factory import make_planners
from muacp.simulation.plant import KinematicPlant, Plant
from muacp.simulation.simulator import Episode, Simulator

SIMULATORS = ("2d", "highway", "carla")
"""What ``--sim`` takes: the embedded simulator, highway-env, a CARLA server."""


def make_plant(scenario: Scenario, sim: str = "2d", **options: Any) -> Plant:
    """The plant of simulator ``sim``; ``options`` go to the adapter's settings.

    :raises ValueError: unknown simulator, a missing optional extra, or a scenario the
        simulator cannot run (traffic in the 2D simulator)
    """
    if sim == "2d":
        if scenario.traffic.vehicles:
            raise ValueError(
                "traffic.vehicles: uncontrolled traffic runs only in highway-env "
                "(--sim highway); the 2D simulator has no driver model for it"
            )
        return KinematicPlant(scenario)
    if sim == "highway":
        try:
            from muacp.adapters.highway import HighwayPlant, HighwaySettings
        except ImportError as exc:
            raise ValueError(
                f"--sim highway: needs highway-env ({exc.name} is missing); "
                "install it with: pip install 'muacp[highway]'"
            ) from None
        return HighwayPlant(scenario, HighwaySettings(**options))
    if sim == "carla":
        from muacp.adapters.carla_bridge import CarlaPlant, CarlaSettings

        return CarlaPlant(scenario, CarlaSettings(**options))
    raise ValueError(f"--sim: unknown simulator {sim!r} (choose from {', '.join(SIMULATORS)})")


def run_episode(
    scenario: Scenario,
    method: str = "muacp",
    seed: int | None = None,
    progress: bool = False,
    plant: Plant | None = None,
) -> tuple[Episode, EpisodeMetrics]:
    """Simulate ``scenario`` with ``method`` and return the episode and its metrics.

    :param plant: what moves the ground truth (default: the embedded 2D simulator)
    """
    planners = make_planners(scenario, method)
    plant = plant if plant is not None else make_plant(scenario)
    try:
        episode = Simulator(scenario, plant=plant).run(
            planners, method, seed=seed, progress=progress
        )
    finally:
        plant.close()
    return episode, episode_metrics(episode)
