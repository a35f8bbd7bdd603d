"""``muacp run`` and the commands on one run or scenario: ``scenarios``, ``export``,
``import``, ``peer``, ``animate`` and ``report``."""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from muacp.errors import ScenarioError

if TYPE_CHECKING:
    from muacp.config import Scenario
    from muacp.experiments.measures.metrics import EpisodeMetrics
from muacp.cli.common import _default_out, _num, _show_progress, _when, _write_bench_json, log


def _cmd_scenarios() -> int:
    from muacp.scenario import bundled_names, load_scenario

    for name in bundled_names():
        sc = load_scenario(name)
        fleets = len({v.fleet for v in sc.vehicles})
        extras = [f"perception {sc.perception.model}"]
        sigma = sorted({v for _, v in sc.communication.sigma.points})
        extras.append("sigma " + "/".join(f"{v:g}" for v in sigma))
        rain = max(v for _, v in sc.weather.rain.points)
        if rain > 0:
            extras.append(f"rain {rain:g} mm/h")
        way = "two-way" if sc.road.two_way else "one-way"
        print(
            f"{name:<16} {len(sc.vehicles):>2} vehicles, {fleets} fleet(s), {sc.road.lanes} "
            f"lanes {way}, {sc.steps} steps; {', '.join(extras)}"
        )
    return 0


def _run_scenario(args: argparse.Namespace) -> Scenario:
    """The scenario of ``muacp run``: loaded with its ``--set`` / ``--solver`` overrides and
    ``--steps``."""
    from muacp.scenario import load_scenario, parse_override

    overrides = dict(parse_override(text) for text in args.set)
    if args.solver:
        overrides["solver.name"] = args.solver
    overrides.update(_network_overrides(args))
    if _is_commonroad(args.scenario):
        if any(k.startswith("sumo.") for k in overrides):
            raise ValueError("--net: a SUMO network goes with a YAML scenario, not CommonRoad")
        scenario = _commonroad_scenario(
            Path(args.scenario), overrides, getattr(args, "fleet", None)
        )
    else:
        if getattr(args, "fleet", None) is not None:
            raise ValueError("--fleet: applies to a CommonRoad file (.xml) only")
        scenario = load_scenario(args.scenario, overrides or None)
    if args.steps is not None:
        scenario = replace(scenario, steps=args.steps)
    if scenario.sumo.active:
        scenario = _on_network(scenario, args)
    return scenario


def _network_overrides(args: argparse.Namespace) -> dict[str, Any]:
    """The ``sumo.*`` fields that ``--net``, ``--routes``, ``--sumocfg`` and ``--edge`` set
    (files absolute, taken from the working directory). Any of the first three replaces
    the scenario's network and demand as a whole: ``--net`` alone runs without demand."""
    out: dict[str, Any] = {}
    files = {k: getattr(args, k, None) for k in ("net", "sumocfg")}
    routes = getattr(args, "routes", None) or []
    if any(files.values()) or routes:  # the command line's network and demand, whole
        for option, value in files.items():
            out[f"sumo.{option}"] = None if value is None else _absolute(value)
        out["sumo.routes"] = [_absolute(r) for r in routes]
    if getattr(args, "edge", None) is not None:
        out["sumo.edge"] = args.edge
    return out


def _absolute(path: Path) -> str:
    return str(Path(path).expanduser().resolve())


def _on_network(scenario: Scenario, args: argparse.Namespace) -> Scenario:
    """``scenario`` on the road of its SUMO network, relative files taken from the scenario
    file's folder (the bundled scenarios' folder for a bundled one)."""
    from muacp.adapters.sumo_scenario import check_reach, scenario_on_network
    from muacp.experiments.running.run import scenario_folder

    scenario = scenario_on_network(scenario, scenario_folder(args.scenario))
    if args.sim == "sumo" and scenario.road.line is not None:
        check_reach(scenario, scenario.road.line.length)
    return scenario


def _is_commonroad(name: str) -> bool:
    """``muacp run``'s scenario argument names a CommonRoad file."""
    from muacp.scenario import bundled_names

    return str(name).lower().endswith(".xml") and name not in bundled_names()


def _commonroad_scenario(
    path: Path, overrides: dict[str, Any], fleet: int | None = None
) -> Scenario:
    """The start configuration of a CommonRoad file, with ``--set`` overrides."""
    from muacp.adapters.commonroad_import import scenario_from_commonroad
    from muacp.scenario import apply_overrides, scenario_from_dict, scenario_to_dict

    scenario = scenario_from_commonroad(path, fleet=fleet)
    if overrides:
        scenario = scenario_from_dict(apply_overrides(scenario_to_dict(scenario), overrides))
    return scenario


def _plant_options(args: argparse.Namespace) -> dict[str, Any]:
    """The adapter settings of ``--sim``.

    :raises ScenarioError: ``--gif`` without highway-env
    """
    if args.gif and args.sim != "highway":
        raise ScenarioError("--gif: highway-env frames exist only with --sim highway")
    if args.sim == "highway":
        return {"steering": args.steering, "record": args.gif}
    if args.sim == "carla":
        return {"host": args.carla_host, "port": args.carla_port}
    if args.sim == "sumo" and args.sumo_port is not None:
        return {"port": args.sumo_port}
    return {}


def _verdict(metrics: EpisodeMetrics) -> str:
    """``SUCCESS``, or ``FAILURE (reason, ...)``, a deadlock with who waits for whom
    (``deadlock fv5<fv4,fv6``)."""
    if metrics.success:
        return "SUCCESS"
    reasons = [
        f"deadlock {metrics.deadlock.text()}" if r == "deadlock" and metrics.deadlock else r
        for r in metrics.failure_reasons
    ]
    return f"FAILURE ({', '.join(reasons)})"


def _print_run(
    args: argparse.Namespace, metrics: EpisodeMetrics, compare: list[EpisodeMetrics]
) -> None:
    """The summary ``muacp run`` prints."""
    st, opt = metrics.solve_time_ms, metrics.optimizer_time_ms
    head = f"{metrics.scenario} [{args.method}, {args.sim}] seed {metrics.seed}"
    print(f"{head}: {_verdict(metrics)}")
    print(
        f"  navigation time {_when(metrics.navigation_time)} "
        f"({metrics.navigation_covered} tested vehicles), "
        f"formation time {_when(metrics.formation_time)}, "
        f"final min headway {_num(metrics.final_min_headway, ' s')}"
    )
    print(
        f"  collision {metrics.collision}, min gap {_num(metrics.min_gap, ' m')}, "
        f"line crossings {metrics.line_crossings}, road departures {metrics.road_departures}"
    )
    print(
        f"  avg velocity {_num(metrics.avg_velocity, ' m/s', 3)}, "
        f"avg heading {_num(metrics.avg_heading, ' rad', 4)} (navigation windows)"
    )
    print(
        f"  planning time median {st.median:.1f} ms, p95 {st.p95:.1f} ms, p99 {st.p99:.1f} ms, "
        f"max {st.max:.1f} ms (optimizer median {opt.median:.1f} ms); "
        f"solver failures {metrics.solver_failures}, "
        f"fallbacks {metrics.solver_fallbacks}, backups {metrics.backup_activations}"
    )
    if args.sim != "2d":
        crashed = metrics.plant_events.get("crashed", [])
        gap = metrics.min_gap_traffic
        print(
            f"  {args.sim}: crashed flags {', '.join(crashed) or 'none'}; "
            f"{metrics.traffic_vehicles} traffic vehicles"
            + ("" if gap is None else f", min gap to traffic {gap:.2f} m")
        )
    for other in compare:
        print(
            f"  compare {other.method}: {_verdict(other)}, "
            f"navigation time {_when(other.navigation_time)}, "
            f"collision {other.collision}, backups {other.backup_activations}"
        )


def _cmd_run(args: argparse.Namespace) -> int:
    scenario = _run_scenario(args)  # a bad scenario's error before the heavy imports
    from muacp.experiments.running.outputs import (
        MIN_FREE_BYTES,
        check_writable,
        output_target,
        write_run,
    )
    from muacp.experiments.running.run import make_plant, run_episode

    out = args.out if args.out is not None else _default_out(scenario.name)
    real = output_target(out, "--out")  # a link is followed (experiments.running.outputs)
    if real.exists() and (not real.is_dir() or any(real.iterdir())):
        raise ScenarioError(f"--out: {out} exists and is not an empty folder")
    check_writable(out, "--out", folder=True, free=MIN_FREE_BYTES, moved=True)  # before running
    options = _plant_options(args)
    from muacp.adapters.criticality import criticality_writer

    extra = [criticality_writer(args.criticality)]  # refused now, not after the run
    if _is_commonroad(args.scenario) and any(v.id.startswith("ego") for v in scenario.vehicles):
        from muacp.adapters.commonroad_solution import solution_writer

        extra.append(solution_writer(Path(args.scenario)))  # checked by CommonRoad's tools
    log.info(
        "run %s: method %s, simulator %s, %d steps of %g s, %d vehicles",
        scenario.name,
        args.method,
        args.sim,
        scenario.steps,
        scenario.dt,
        len(scenario.vehicles),
    )

    def simulate(method: str):
        plant = make_plant(scenario, args.sim, **options)
        result = run_episode(
            scenario, method, seed=args.seed, progress=_show_progress(args), plant=plant
        )
        return result, plant

    (episode, metrics), plant = simulate(args.method)
    compare = [simulate(m)[0] for m in args.compare]
    if args.gif:
        from muacp.adapters.highway import write_gif

        frames = plant.frames
        extra.append(lambda folder: write_gif(frames, folder / "highway.gif", scenario.dt))
    write_run(episode, metrics, out, figures=not args.no_figures, compare=compare, extra=extra)
    if args.animate:
        from muacp.visualization.animation import animate_run

        animate_run(out)
    if args.report:
        from muacp.experiments.reporting.report import write_report

        write_report(out, writer="muacp run --report")
    _print_run(args, metrics, [m for _, m in compare])
    _print_criticality(out)
    print(f"  wrote {out}/")
    return 0


def _print_criticality(out: Path) -> None:
    """The criticality lines of the summary (n/a: no such encounter), or that it was not
    computed."""
    from muacp.records import RunFolder

    result = RunFolder(out).result()
    if not result.get("criticality_computed"):
        print("  criticality not computed (--criticality: CommonRoad-CriMe TTC, THW, DCE)")
    for vid, m in (result.get("criticality") or {}).items():
        print(
            f"  criticality {vid} (CommonRoad-CriMe, episode minimum): "
            f"TTC {_num(m.get('ttc'), ' s')}, THW {_num(m.get('thw'), ' s')}, "
            f"DCE {_num(m.get('dce'), ' m')}"
        )


def _cmd_export(args: argparse.Namespace) -> int:
    from muacp.adapters.commonroad import export_run

    files = export_run(args.run_dir, args.out)
    print(f"wrote {files.scenario}")
    print(f"wrote {files.solution}")
    return 0


def _cmd_import(args: argparse.Namespace) -> int:
    from muacp.scenario import dump_scenario

    if args.format == "sumo":
        text = dump_scenario(_sumo_import(args))
    else:
        if args.edge is not None:
            raise ValueError("--edge: applies to muacp import sumo")
        from muacp.adapters.commonroad_import import scenario_from_commonroad

        text = dump_scenario(scenario_from_commonroad(args.file, fleet=args.fleet))
    if args.out is None:
        sys.stdout.write(text)
        return 0
    from muacp.experiments.running.outputs import write_output

    write_output(args.out, text, "--out")  # whole or not at all; a link followed
    print(f"wrote {args.out}")
    return 0


def _sumo_import(args: argparse.Namespace) -> Scenario:
    """The scenario of ``muacp import sumo``: the network named relative to the written
    file's folder (absolute when written to stdout)."""
    import os

    from muacp.adapters.sumo_scenario import scenario_from_network

    if args.edge is None:
        raise ValueError("--edge: missing; name the network's edge the fleet starts on")
    name = None
    if args.out is not None and Path(args.file).is_file():
        folder = Path(args.out).expanduser().resolve().parent
        name = os.path.relpath(Path(args.file).resolve(), folder)
    return scenario_from_network(args.file, args.edge, args.fleet or 3, name)


def _cmd_peer(args: argparse.Namespace) -> int:
    from muacp.experiments.benchmarks.peer import compare, rows_json, table
    from muacp.experiments.running.outputs import check_writable

    if args.json is not None:
        check_writable(args.json, "--json")  # before minutes of planning
    if args.out is not None:
        check_writable(args.out, "--out", folder=True)
        if args.out.is_dir() and any(args.out.iterdir()):
            raise ScenarioError(f"--out: {args.out} exists and is not an empty folder")
    rows = compare(list(args.files), args.out)
    print(table(rows))
    _write_bench_json(args.json, rows_json(rows))
    return 0


def _cmd_animate(args: argparse.Namespace) -> int:
    from muacp.visualization.animation import animate_run

    for path in animate_run(
        args.run_dir, args.every, args.observer, False if args.no_mp4 else None
    ):
        print(f"wrote {path}")
    return 0


def _cmd_report(args: argparse.Namespace) -> int:
    from muacp.experiments.reporting.report import write_report

    print(f"wrote {write_report(args.dir)}")
    return 0
