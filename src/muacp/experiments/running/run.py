"""Run one scenario with one method: build planners, simulate, measure."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from muacp.config import Scenario
from muacp.experiments.measures.metrics import EpisodeMetrics, episode_metrics
from muacp.planning.factory import make_planners
from muacp.simulation.plant import KinematicPlant, Plant
from muacp.simulation.simulator import Episode, Simulator

SIMULATORS = ("2d", "highway", "carla", "sumo")
"""What ``--sim`` takes: the embedded simulator, highway-env, a CARLA server, SUMO."""


def scenario_folder(source: str | Path) -> Path:
    """The folder a scenario's relative files are taken from: the bundled scenarios' own
    for a bundled name, else the YAML file's folder."""
    from importlib import resources

    from muacp.scenario import bundled_names

    if isinstance(source, str) and source in bundled_names():
        return Path(str(resources.files("muacp").joinpath("scenarios")))
    return Path(source).expanduser().resolve().parent


def scenario_for(
    source: str | Path, overrides: dict[str, Any] | None = None, sim: str = "2d"
) -> Scenario:
    """The scenario an experiment's episode runs: loaded with its overrides and, under SUMO
    on a network (``sumo:``), put on the network's road with its files taken from the
    scenario's folder (:func:`scenario_folder`), as ``muacp run`` does.

    :raises ValueError: naming the field, file or edge
    """
    from muacp.scenario import load_scenario

    scenario = load_scenario(source, overrides or None)
    if sim != "sumo" or not scenario.sumo.active:
        return scenario
    _needs_sumo()
    from muacp.adapters.sumo_scenario import check_reach, scenario_on_network

    scenario = scenario_on_network(scenario, scenario_folder(source))
    if scenario.road.line is not None:
        check_reach(scenario, scenario.road.line.length)
    return scenario


def _needs_sumo() -> None:
    """:raises ValueError: SUMO is not installed"""
    try:
        import muacp.adapters.sumo  # noqa: F401
    except ImportError as exc:
        raise ValueError(
            f"--sim sumo: needs SUMO ({exc.name} is missing); "
            "install it with: pip install 'muacp[sumo]'"
        ) from None


def check_simulator(scenario: Scenario, sim: str = "2d") -> None:
    """What :func:`make_plant` would refuse, checked without building the plant (an
    experiment checks every grid point before it runs one): an unknown simulator,
    human-driven vehicles, a traffic density or a curved road outside the 2D simulator,
    highway-env or SUMO missing, a step highway-env cannot take (``1/dt`` must be an
    integer number of Hz) or lanes of their own widths on a generated SUMO road.

    :raises ValueError: naming the field or option
    """
    if sim not in SIMULATORS:
        raise ValueError(f"--sim: unknown simulator {sim!r} (choose from {', '.join(SIMULATORS)})")
    if sim != "2d" and scenario.humans:
        raise ValueError(
            f"vehicles: human-driven vehicles (role HV, e.g. {scenario.humans[0].id!r}) run only "
            "in the 2D simulator (--sim 2d)"
        )
    if sim != "2d" and scenario.recorded:
        raise ValueError(
            f"recorded: replayed recorded vehicles run only in the 2D simulator (--sim 2d), "
            f"not in {sim}"
        )
    network = sim == "sumo" and scenario.sumo.active  # a SUMO network carries its bends
    if network and scenario.traffic.vehicles > 0:
        raise ValueError(
            "traffic.vehicles: on a SUMO network the traffic is its own demand (sumo.routes, "
            "sumo.sumocfg); leave traffic.vehicles at 0"
        )
    if network:
        sumo = scenario.sumo
        for name, file in [("net", sumo.net), ("sumocfg", sumo.sumocfg)] + [
            (f"routes[{k}]", r) for k, r in enumerate(sumo.routes)
        ]:
            if file is not None and not Path(file).is_file():
                raise ValueError(
                    f"sumo.{name}: no file {file!r} from the working directory (muacp run "
                    "and muacp experiment take relative files from the scenario's folder; "
                    "elsewhere give them absolute)"
                )
    if sim == "sumo" and not network and not scenario.road.uniform:
        raise ValueError(
            "road.lane_widths: the SUMO road generated from the scenario has lanes of one "
            "width (road.lane_width); lanes of their own widths run on a SUMO network (sumo.net)"
        )
    if sim != "2d" and scenario.road.curved and not network:
        raise ValueError(
            f"road.path: a curved road runs only in the 2D simulator (--sim 2d), not in {sim}"
        )
    if sim != "2d" and scenario.traffic.density > 0:
        raise ValueError(
            "traffic.density: runs only in the 2D simulator (--sim 2d); "
            f"{sim} takes traffic.vehicles"
        )
    if sim == "highway":
        try:
            import muacp.adapters.highway  # noqa: F401
        except ImportError as exc:
            raise ValueError(
                f"--sim highway: needs highway-env ({exc.name} is missing); "
                "install it with: pip install 'muacp[highway]'"
            ) from None
        hz = 1.0 / scenario.dt
        if abs(hz - round(hz)) > 1e-9:
            raise ValueError(f"dt: highway-env needs 1/dt to be an integer [Hz], got {scenario.dt}")
    if sim == "sumo":
        _needs_sumo()


def make_plant(scenario: Scenario, sim: str = "2d", **options: Any) -> Plant:
    """The plant of simulator ``sim``; ``options`` go to the adapter's settings.

    :raises ValueError: unknown simulator, a missing optional extra, or a scenario the
        simulator cannot run (see :func:`check_simulator`)
    """
    check_simulator(scenario, sim)
    if sim == "2d":
        return KinematicPlant(scenario)
    if sim == "highway":
        from muacp.adapters.highway import HighwayPlant, HighwaySettings

        return HighwayPlant(scenario, HighwaySettings(**options))
    if sim == "sumo":
        from muacp.adapters.sumo import SumoPlant, SumoSettings

        if scenario.sumo.active:
            from muacp.adapters.sumo_network import SumoNetworkPlant

            return SumoNetworkPlant(scenario, SumoSettings(**options))
        return SumoPlant(scenario, SumoSettings(**options))
    from muacp.adapters.carla_bridge import CarlaPlant, CarlaSettings  # sim == "carla"

    return CarlaPlant(scenario, CarlaSettings(**options))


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
