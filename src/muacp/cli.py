"""The ``muacp`` command line: parses arguments and calls the library, nothing more.

Bad input (a missing file, bad YAML, a bad value) prints one line naming the field and
exits with code 2.
"""

from __future__ import annotations

import argparse
import logging
import math
import os
import sys
import time
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from muacp.errors import ScenarioError
from muacp.planning.threads import limit_blas_threads

if TYPE_CHECKING:
    from muacp.config import Scenario
    from muacp.experiments.metrics import EpisodeMetrics

EXIT_BAD_INPUT = 2

log = logging.getLogger(__name__)


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2, like every other bad input
        self.exit(EXIT_BAD_INPUT, f"muacp: error: {message}\n")


def _int_at_least(low: int):
    """An argparse type: an integer ``>= low``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = low - 1
        if value < low:
            raise argparse.ArgumentTypeError(f"must be an integer >= {low}, got {text!r}")
        return value

    return parse


def _int_in(low: int, high: int):
    """An argparse type: an integer in ``[low, high]``."""
    at_least = _int_at_least(low)

    def parse(text: str) -> int:
        value = at_least(text)
        if value > high:
            raise argparse.ArgumentTypeError(f"must be at most {high}, got {text!r}")
        return value

    return parse


def _floats_in(low: float, high: float):
    """An argparse type: comma-separated numbers, each in ``[low, high]``."""

    def parse(text: str) -> tuple[float, ...]:
        try:
            values = tuple(float(v) for v in text.split(","))
        except ValueError:
            values = (math.nan,)
        if not all(low <= v <= high for v in values):
            raise argparse.ArgumentTypeError(
                f"must be comma-separated numbers in [{low:g}, {high:g}], got {text!r}"
            )
        return values

    return parse


_seed = _int_at_least(0)
_positive_int = _int_at_least(1)


def _names(text: str) -> tuple[str, ...]:
    """An argparse type: comma-separated names (spaces around each dropped)."""
    values = tuple(v.strip() for v in text.split(","))
    if not all(values):
        raise argparse.ArgumentTypeError(f"must be comma-separated names, got {text!r}")
    return values


def _ints_in(low: int, high: int):
    """An argparse type: comma-separated integers, each in ``[low, high]``."""

    def parse(text: str) -> tuple[int, ...]:
        try:
            values = tuple(int(v) for v in text.split(","))
        except ValueError:
            values = (low - 1,)
        if not all(low <= v <= high for v in values):
            raise argparse.ArgumentTypeError(
                f"must be comma-separated integers in [{low}, {high}], got {text!r}"
            )
        return values

    return parse


def build_parser() -> argparse.ArgumentParser:
    # Light modules only: --help and a scenario's one-line error answer at once.
    from muacp import __version__
    from muacp.choices import SOLVERS
    from muacp.experiments.defaults import MARGIN_RUNS, MAX_RUNS, MIXED_RUNS, MIXED_SETTINGS
    from muacp.experiments.defaults import MARGIN_SIGMAS as SIGMAS
    from muacp.experiments.defaults import MARGIN_TAUS as TAUS
    from muacp.experiments.defaults import MIXED_SENSITIVITY_RUNS as SENSITIVITY_RUNS
    from muacp.planning.profiles import PROFILES as METHODS
    from muacp.uncertainty.settings import MAX_TIME

    parser = _Parser(prog="muacp", description="Multi-uncertainty aware cooperative planning.")
    parser.add_argument("--version", action="version", version=f"muacp {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    sub.add_parser("scenarios", help="list the bundled scenarios")
    run = sub.add_parser("run", help="run one scenario (2D simulator, highway-env, SUMO or CARLA)")
    run.add_argument("scenario", help="a bundled scenario name or a path to a YAML file")
    run.add_argument("--seed", type=_seed, help="seed of the run (default: the scenario's)")
    run.add_argument(
        "--method",
        default="muacp",
        choices=sorted(METHODS),
        help="planning method (default: muacp)",
    )
    run.add_argument(
        "--steps", type=_positive_int, help="episode length in steps (default: the scenario's)"
    )
    run.add_argument(
        "--fleet",
        type=_positive_int,
        help="a CommonRoad file: plan its ego and the N-1 recorded vehicles nearest to it, "
        "replay the others (default: 1; every vehicle of a file muacp exported)",
    )
    run.add_argument(
        "--out", type=Path, help="output folder (default: runs/<scenario>-<timestamp>/)"
    )
    run.add_argument(
        "--compare",
        choices=sorted(METHODS),
        action="append",
        default=[],
        help="also run this method (same seed) and overlay it (repeatable)",
    )
    run.add_argument(
        "--sim",
        default="2d",
        choices=["2d", "highway", "sumo", "carla"],
        help="simulator: the embedded 2D one (default), highway-env, SUMO, or a CARLA server",
    )
    run.add_argument(
        "--steering",
        default="matched",
        choices=["matched", "raw"],
        help="highway-env steering: yaw-rate matched to muacp's model (default) or raw",
    )
    run.add_argument(
        "--gif", action="store_true", help="highway-env: also write its rendered frames as a GIF"
    )
    run.add_argument(
        "--sumo-port",
        type=_positive_int,
        help="SUMO: TraCI port of a running sumo / sumo-gui (default: $MUACP_SUMO_PORT, "
        "else libsumo in-process)",
    )
    run.add_argument("--carla-host", help="CARLA server host (default: $CARLA_HOST or localhost)")
    run.add_argument("--carla-port", type=_positive_int, default=2000, help="CARLA server port")
    run.add_argument(
        "--animate", action="store_true", help="also write animation.gif (see muacp animate)"
    )
    run.add_argument(
        "--report", action="store_true", help="also write report.html (see muacp report)"
    )
    run.add_argument(
        "--solver",
        choices=list(SOLVERS),
        help="MPC solver (default: the scenario's solver.name, fast unless it says)",
    )
    run.add_argument(
        "--set",
        metavar="KEY=VALUE",
        action="append",
        default=[],
        help="override one scenario field by its dotted key, e.g. planner.horizon=30 or "
        "communication.sigma=0.5 (repeatable; the run's scenario.yaml has the result)",
    )
    run.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    run.add_argument(
        "--criticality",
        action=argparse.BooleanOptionalAction,
        default=False,
        help="also compute the CommonRoad-CriMe criticality (TTC, THW, DCE) into result.json; "
        "needs muacp[commonroad], costs several times the run (default: off)",
    )
    run.add_argument(
        "-q", "--quiet", action="store_true", help="no progress bar, warnings and errors only"
    )
    run.add_argument(
        "--progress",
        action="store_true",
        help="show the progress bar even when stderr is not a terminal",
    )
    exp = sub.add_parser("experiment", help="run a Monte Carlo experiment")
    exp.add_argument(
        "config",
        nargs="?",
        help="'table1' (the paper's Table I), 'margins' (the margin trade-off on the "
        "interaction suite), 'mixed' (the margins among human drivers) or a sweep YAML file "
        "(optional with --resume)",
    )
    exp.add_argument(
        "--runs",
        type=_int_in(1, MAX_RUNS),
        help="runs per method and platoon size (table1; default 20), per noise setting and "
        f"arm (margins; default {MARGIN_RUNS}), per headline setting and arm (mixed; default "
        f"{MIXED_RUNS})",
    )
    exp.add_argument(
        "--sensitivity-runs",
        type=_int_in(0, MAX_RUNS),
        help=f"mixed: runs per sensitivity setting and arm (default {SENSITIVITY_RUNS})",
    )
    exp.add_argument(
        "--settings",
        type=_names,
        help="mixed: the settings to run, comma-separated (default all: "
        f"{', '.join(MIXED_SETTINGS)})",
    )
    exp.add_argument(
        "--arms",
        type=_names,
        help="mixed: the arms to run by label, comma-separated, e.g. 'muacp d_max=2,sem' "
        "(default all of the margins experiment's)",
    )
    exp.add_argument("--seed", type=_seed, help="experiment seed (table1, margins; default 0)")
    exp.add_argument(
        "--solver",
        choices=list(SOLVERS),
        help="MPC solver of every episode (table1; default: the scenarios' own, fast)",
    )
    exp.add_argument("--steps", type=_positive_int, help="episode length override")
    exp.add_argument(
        "--set",
        metavar="KEY=VALUE",
        action="append",
        default=[],
        help="table1, margins: override a scenario field of every episode by its dotted key, "
        "e.g. planner.horizon=30 (repeatable; the title and scenarios/*.yaml record it)",
    )
    exp.add_argument(
        "--sigma",
        type=_floats_in(0.0, 1.0),
        help="margins: V2V connectivity probabilities, comma-separated (default "
        f"{','.join(f'{v:g}' for v in SIGMAS)})",
    )
    exp.add_argument(
        "--tau",
        type=_floats_in(0.0, MAX_TIME),
        help="margins: perception error correlation times [s], comma-separated (default "
        f"{','.join(f'{v:g}' for v in TAUS)})",
    )
    exp.add_argument(
        "--jobs",
        type=_positive_int,
        default=1,
        help="parallel worker processes (at most the CPU count unless --force-jobs)",
    )
    exp.add_argument("--force-jobs", action="store_true", help="allow --jobs above the CPU count")
    exp.add_argument(
        "--resume",
        type=Path,
        metavar="DIR",
        help="continue the stopped experiment in DIR: its finished episodes are kept, the "
        "others run (the experiment is DIR's; options given must agree with it)",
    )
    exp.add_argument(
        "--backend",
        default="process",
        choices=["process", "ray"],
        help="process pool (default) or a Ray cluster (RAY_ADDRESS or local)",
    )
    exp.add_argument(
        "--out", type=Path, help="output folder (default: runs/<experiment>-<timestamp>/)"
    )
    exp.add_argument(
        "-q", "--quiet", action="store_true", help="no progress bar, warnings and errors only"
    )
    anim = sub.add_parser("animate", help="animate a run folder as a GIF (and MP4)")
    anim.add_argument("run_dir", type=Path, help="a folder written by muacp run")
    anim.add_argument("--every", type=_positive_int, default=2, help="steps per frame (default 2)")
    anim.add_argument("--observer", help="whose detections and V2V links to draw")
    anim.add_argument(
        "--no-mp4", action="store_true", help="skip the MP4 even when ffmpeg is available"
    )
    report = sub.add_parser("report", help="one self-contained HTML page of a run or experiment")
    report.add_argument("dir", type=Path, help="a folder written by muacp run or experiment")
    bench = sub.add_parser("bench", help="benchmark the MPC solve and whole episodes")
    bench.add_argument(
        "--quick",
        action="store_true",
        help="N = 20 and 30 with 5 neighbours only, both configurations, no episodes; with "
        "--scaling: 10 steps per point",
    )
    bench.add_argument(
        "--horizons",
        type=_ints_in(2, 200),
        help="horizons N of the solver part, comma-separated (default 20,30,40; --quick 20,30)",
    )
    bench.add_argument(
        "--neighbours",
        type=_ints_in(0, 20),
        help="neighbour counts M of the solver part, comma-separated (default 2,5,10; --quick 5)",
    )
    bench.add_argument(
        "--steps",
        type=_positive_int,
        help="receding-horizon steps per solver run (default 60)",
    )
    bench.add_argument("--json", type=Path, help="write every row to this JSON file")
    bench.add_argument(
        "--scaling",
        action="store_true",
        help="solve time vs N (10..60, 5 neighbours) and vs neighbours (0..10, N = 30), "
        "the fitted growth exponents and scaling.png; the default solver only",
    )
    bench.add_argument(
        "--reference",
        action="store_true",
        help="--scaling: also the plain-IPOPT reference, interleaved in the same run",
    )
    bench.add_argument(
        "--out",
        type=Path,
        help="--scaling: folder of scaling.png and scaling.json (default: next to --json, "
        "else runs/bench-scaling-<timestamp>/)",
    )
    bench.add_argument(
        "--planes",
        action="store_true",
        help="only the plane functions of the fast path: CPU time a call, compiled and "
        "uncompiled (N = 30, 5 neighbours), and whether they agree bit for bit",
    )
    bench.add_argument(
        "--episodes",
        help="only these bundled scenarios' episodes, comma-separated (no solver part), "
        "e.g. platoon_20,platoon_50",
    )
    bench.add_argument(
        "--stages",
        action="store_true",
        help="only the planning call's stages (world view, formation, gap checks, reference, "
        "problem, solve, safety): CPU time per call at 6, 12 and 20 vehicles "
        "(--steps steps each, default 100), as a Markdown table",
    )
    exp.add_argument(
        "--progress",
        action="store_true",
        help="show the progress bar even when stderr is not a terminal",
    )
    stats = sub.add_parser(
        "perception-stats",
        help="how well each perception model's confidence tracks its box error",
    )
    stats.add_argument("scenario", help="a bundled scenario name or a path to a YAML file")
    stats.add_argument("--seed", type=_seed, help="seed of the run (default: the scenario's)")
    stats.add_argument(
        "--steps", type=_positive_int, help="episode length in steps (default: the scenario's)"
    )
    stats.add_argument(
        "--set",
        metavar="KEY=VALUE",
        action="append",
        default=[],
        help="override one scenario field by its dotted key, e.g. perception.range=40",
    )
    _add_commonroad_commands(sub)
    _add_peer_command(sub)
    _add_logging_options(sub)
    return parser


def _add_commonroad_commands(sub: Any) -> None:
    """``muacp export commonroad RUN_DIR`` and ``muacp import commonroad FILE``."""
    export = sub.add_parser("export", help="write a run folder in another format")
    export.add_argument("format", choices=["commonroad"], help="the format")
    export.add_argument("run_dir", type=Path, help="a folder written by muacp run")
    export.add_argument(
        "-o", "--out", type=Path, help="output folder (default: RUN_DIR/commonroad/)"
    )
    imp = sub.add_parser("import", help="make a muacp scenario of another format's file")
    imp.add_argument("format", choices=["commonroad"], help="the format")
    imp.add_argument("file", type=Path, help="a CommonRoad scenario XML file")
    imp.add_argument("-o", "--out", type=Path, help="scenario YAML to write (default: stdout)")
    imp.add_argument(
        "--fleet",
        type=_positive_int,
        help="plan the ego and the N-1 recorded vehicles nearest to it, replay the others "
        "(default: 1; every vehicle of a file muacp exported)",
    )


def _add_peer_command(sub: Any) -> None:
    """``muacp peer FILE.xml ...``: muacp and CommonRoad's reactive planner side by side."""
    peer = sub.add_parser(
        "peer",
        help="muacp (a fleet of 1) and CommonRoad's reactive planner on the same benchmarks "
        "(needs muacp[peer])",
    )
    peer.add_argument("files", nargs="+", type=Path, help="CommonRoad benchmark XML files")
    peer.add_argument("--out", type=Path, help="keep both planners' runs and solutions here")
    peer.add_argument("--json", type=Path, help="also write the table's rows as JSON")


def _cmd_peer(args: argparse.Namespace) -> int:
    from muacp.experiments.outputs import check_writable
    from muacp.experiments.peer import compare, rows_json, table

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


def _add_logging_options(sub: Any) -> None:
    """``-v/--verbose`` (repeatable) and ``-q/--quiet`` on every subcommand."""
    for command in sub.choices.values():
        command.add_argument(
            "-v",
            "--verbose",
            action="count",
            default=0,
            help="log what happens (-v: info, -vv: debug) on stderr",
        )
        if "--quiet" not in command._option_string_actions:
            command.add_argument(
                "-q", "--quiet", action="store_true", help="warnings and errors only"
            )


def configure_logging(verbose: int = 0, quiet: bool = False) -> int:
    """Send the ``muacp`` loggers to stderr at the level the options ask for: warnings by
    default, info with ``-v``, debug with ``-vv``, warnings and errors only with ``--quiet``
    (whatever ``-v`` says); return it.
    A handler of an earlier call is replaced (it may write to a stream gone since)."""
    level = logging.WARNING if quiet else max(logging.DEBUG, logging.WARNING - 10 * verbose)
    logger = logging.getLogger("muacp")
    for handler in [h for h in logger.handlers if getattr(h, "muacp_cli", False)]:
        logger.removeHandler(handler)
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("muacp: %(levelname)s: %(message)s"))
    handler.muacp_cli = True  # type: ignore[attr-defined]
    logger.addHandler(handler)
    logger.setLevel(level)
    return level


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


def _default_out(name: str) -> Path:
    stamp = time.strftime("%Y%m%d-%H%M%S")
    out = Path("runs") / f"{name}-{stamp}"
    n = 1
    while out.exists():
        n += 1
        out = Path("runs") / f"{name}-{stamp}-{n}"
    return out


def _show_progress(args: argparse.Namespace) -> bool:
    return not args.quiet and (args.progress or sys.stderr.isatty())


def _run_scenario(args: argparse.Namespace) -> Scenario:
    """The scenario of ``muacp run``: loaded with its ``--set`` / ``--solver`` overrides and
    ``--steps``."""
    from muacp.scenario import load_scenario, parse_override

    overrides = dict(parse_override(text) for text in args.set)
    if args.solver:
        overrides["solver.name"] = args.solver
    if _is_commonroad(args.scenario):
        scenario = _commonroad_scenario(
            Path(args.scenario), overrides, getattr(args, "fleet", None)
        )
    else:
        if getattr(args, "fleet", None) is not None:
            raise ValueError("--fleet: applies to a CommonRoad file (.xml) only")
        scenario = load_scenario(args.scenario, overrides or None)
    if args.steps is not None:
        scenario = replace(scenario, steps=args.steps)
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


def _num(value: float | None, unit: str, digits: int = 2) -> str:
    """``value`` with its unit, or ``n/a`` when it is None."""
    return "n/a" if value is None else f"{value:.{digits}f}{unit}"


def _when(time_s: float | None) -> str:
    """A time [s], or ``never``."""
    return "never" if time_s is None else f"{time_s:.2f} s"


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
    from muacp.experiments.outputs import MIN_FREE_BYTES, check_writable, output_target, write_run
    from muacp.experiments.run import make_plant, run_episode

    out = args.out if args.out is not None else _default_out(scenario.name)
    real = output_target(out, "--out")  # a link is followed (experiments.outputs)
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
        from muacp.experiments.report import write_report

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
    from muacp.adapters.commonroad_import import scenario_from_commonroad
    from muacp.scenario import dump_scenario

    text = dump_scenario(scenario_from_commonroad(args.file, fleet=args.fleet))
    if args.out is None:
        sys.stdout.write(text)
        return 0
    from muacp.experiments.outputs import write_output

    write_output(args.out, text, "--out")  # whole or not at all; a link followed
    print(f"wrote {args.out}")
    return 0


def _workers(args: argparse.Namespace) -> int:
    """``--jobs``, capped at the CPU count unless ``--force-jobs`` (said on stderr)."""
    from muacp.experiments.jobs import cpu_count

    cpus = cpu_count()
    if args.jobs > cpus and not args.force_jobs:
        print(
            f"muacp: --jobs {args.jobs} is more than the {cpus} CPUs here; using {cpus} "
            "(--force-jobs to insist)",
            file=sys.stderr,
        )
        return cpus
    return args.jobs


def _unique_overrides(texts: list[str]) -> dict[str, Any]:
    """The ``--set KEY=VALUE`` overrides by key.

    :raises ScenarioError: a bad one, or a key given twice
    """
    from muacp.scenario import parse_override

    overrides: dict[str, Any] = {}
    for text in texts:
        key, value = parse_override(text)
        if key in overrides:
            raise ScenarioError(f"--set {key}: given twice")
        overrides[key] = value
    return overrides


def _experiment_request(args: argparse.Namespace) -> tuple[dict[str, Any], Any]:
    """What ``muacp experiment`` asks for: the definition fields given on the command line
    (with ``--resume``, each must agree with the folder's) and the sweep, if a file names
    one.

    :raises ScenarioError: a bad or repeated option, naming it
    """
    from muacp.experiments.experiment import sweep_from_file, sweep_plan

    if args.config is None and args.resume is None:
        raise ScenarioError(
            "config: give 'table1', 'margins', 'mixed' or a sweep YAML file, or --resume DIR"
        )
    if args.resume is not None and args.out is not None and args.out != args.resume:
        raise ScenarioError("--out: not with --resume (the experiment stays in its folder)")
    overrides = _unique_overrides(args.set)
    given: dict[str, Any] = {
        k: v
        for k, v in (
            ("runs", args.runs),
            ("seed", args.seed),
            ("steps", args.steps),
            ("solver", args.solver),
            ("overrides", overrides or None),
        )
        if v is not None
    }
    if args.config != "mixed":
        for key, flag in (
            ("sensitivity_runs", "--sensitivity-runs"),
            ("settings", "--settings"),
            ("arms", "--arms"),
        ):
            if getattr(args, key) is not None and args.config is not None:
                raise ScenarioError(f"{flag}: only with mixed")
    if args.config == "mixed" or (
        args.config is None and (args.sensitivity_runs is not None or args.settings or args.arms)
    ):
        if args.solver is not None:
            raise ScenarioError("--solver: only with table1 (mixed runs the default solver)")
        if args.sigma is not None or args.tau is not None:
            raise ScenarioError("--sigma, --tau: only with margins (mixed sets its settings)")
        given.update(
            (k, v)
            for k, v in (
                ("sensitivity_runs", args.sensitivity_runs),
                ("settings", None if args.settings is None else list(args.settings)),
                ("arms", None if args.arms is None else list(args.arms)),
            )
            if v is not None
        )
        return ({"kind": "mixed", **given} if args.config else given), None
    if args.config != "margins":
        for key, flag in (("sigma", "--sigma"), ("tau", "--tau")):
            if getattr(args, key) is not None:
                raise ScenarioError(f"{flag}: only with margins")
    if args.config == "margins" or (args.config is None and (args.sigma or args.tau)):
        if args.solver is not None:
            raise ScenarioError("--solver: only with table1 (margins runs the default solver)")
        given.update(
            (k, list(v)) for k, v in (("sigmas", args.sigma), ("taus", args.tau)) if v is not None
        )
        return ({"kind": "margins", **given} if args.config else given), None
    if args.config in (None, "table1"):
        return ({"kind": "table1", **given} if args.config else given), None
    flags = {"runs": "--runs", "seed": "--seed", "solver": "--solver", "overrides": "--set"}
    for key, flag in flags.items():
        if key in given:
            where = "table1" if key == "solver" else "table1 or margins"
            raise ScenarioError(f"{flag}: only with {where}; a sweep file sets it")
    config = sweep_from_file(args.config)
    if args.steps is not None:
        config = replace(config, steps=args.steps)
    definition = dict(sweep_plan(config).definition)
    if args.steps is None:
        definition.pop("steps")  # resuming: the folder's
    return definition, config


def _check_experiment_out(out: Path) -> None:
    """An experiment's ``--out``, before any episode: a new or empty folder (a link
    followed), on a file system with room to start."""
    from muacp.experiments.outputs import MIN_FREE_BYTES, check_writable, output_target

    real = output_target(out, "--out")
    if real.exists() and (not real.is_dir() or any(real.iterdir())):
        raise ScenarioError(f"--out: {out} exists and is not an empty folder")
    check_writable(out, "--out", folder=True, free=MIN_FREE_BYTES)


def _resume_command(folder: Path, args: argparse.Namespace, workers: int) -> str:
    import shlex

    command = f"muacp experiment --resume {shlex.quote(str(folder))}"
    if workers > 1:
        command += f" --jobs {workers}"
    if args.backend != "process":
        command += f" --backend {args.backend}"
    return command


def _cmd_experiment(args: argparse.Namespace) -> int:
    import signal

    from muacp.experiments.experiment import resume_experiment, sweep_plan, table1_plan
    from muacp.experiments.jobs import Execution
    from muacp.experiments.journal import MANIFEST
    from muacp.experiments.margins import margins_plan
    from muacp.experiments.mixed import mixed_plan
    from muacp.experiments.runner import ExperimentFailed, ExperimentInterrupted, run_plan

    given, config = _experiment_request(args)
    workers = _workers(args)
    execution = Execution(workers, args.backend, _show_progress(args))
    try:
        if args.resume is not None:
            out = args.resume
            plan, _ = resume_experiment(out, execution, given)
        else:
            if given.get("kind") == "margins":
                fields = {k: v for k, v in given.items() if k != "kind"}
                plan = margins_plan(**fields)
            elif given.get("kind") == "mixed":
                fields = {k: v for k, v in given.items() if k != "kind"}
                plan = mixed_plan(**fields)
            elif config is None:
                plan = table1_plan(
                    given.get("runs", 20),
                    given.get("seed", 0),
                    args.steps,
                    args.solver,
                    given.get("overrides"),
                )
            else:
                plan = sweep_plan(config)
            name = str(plan.definition.get("name", plan.summary))
            out = args.out if args.out is not None else _default_out(name)
            _check_experiment_out(out)
            run_plan(plan, out, execution)
    except ExperimentInterrupted as stop:
        why = f"muacp: interrupted ({signal.Signals(stop.signum).name})"
        if (stop.folder / MANIFEST).is_file():
            print(
                f"{why}: kept {stop.kept} of {stop.total} episodes in {stop.folder}; "
                f"continue with: {_resume_command(stop.folder, args, workers)}",
                file=sys.stderr,
            )
        else:
            print(f"{why} before any episode finished; nothing kept", file=sys.stderr)
        return 128 + stop.signum
    except ExperimentFailed as exc:
        print(
            f"muacp: error: the experiment stopped: {exc}; kept {exc.kept} of {exc.total} "
            f"episodes in {exc.folder}; continue with: "
            f"{_resume_command(exc.folder, args, workers)}",
            file=sys.stderr,
        )
        return 1
    from muacp.experiments.terminal import compact_summary

    print(compact_summary(out / f"{plan.summary}.csv"))
    print(f"wrote {out}/")
    return 0


def _cmd_perception_stats(args: argparse.Namespace) -> int:
    from muacp.experiments.perception_stats import perception_stats
    from muacp.scenario import load_scenario, parse_override

    overrides = dict(parse_override(text) for text in args.set)
    scenario = load_scenario(args.scenario, overrides or None)
    if args.steps is not None:
        scenario = replace(scenario, steps=args.steps)
    rows = perception_stats(scenario, args.seed)
    print(f"{scenario.name}: confidence rho against the position error e [m] of every box")
    print(f"{'model':<14} {'boxes':>6} {'pairs':>6} {'mean rho':>8} {'mean e':>7} "
          f"{'pearson':>8} {'spearman':>8}  mean e per rho bin")  # fmt: skip
    for r in rows:
        corr = [f"{c:8.3f}" if c is not None else f"{'-':>8}" for c in (r.pearson, r.spearman)]
        bins = ", ".join(
            f"[{lo:.2f}, {hi:.2f}) {n}: {'-' if e is None else f'{e:.2f}'}"
            for lo, hi, n, e in r.binned
        )
        print(
            f"{r.model:<14} {r.detections:>6} {r.pairs:>6} {r.mean_confidence:8.3f} "
            f"{r.mean_error:7.3f} {corr[0]} {corr[1]}  {bins}"
        )
    return 0


def _cmd_animate(args: argparse.Namespace) -> int:
    from muacp.visualization.animation import animate_run

    for path in animate_run(
        args.run_dir, args.every, args.observer, False if args.no_mp4 else None
    ):
        print(f"wrote {path}")
    return 0


def _cmd_report(args: argparse.Namespace) -> int:
    from muacp.experiments.report import write_report

    print(f"wrote {write_report(args.dir)}")
    return 0


def _episode_line(row: dict) -> str:
    """The line ``muacp bench`` prints for an episode row."""
    return (
        f"episode {row['scenario']:<14} {row['vehicles']:>3} vehicles"
        + (f" among {row['humans']} humans" if row.get("humans") else "")
        + f": {row['wall_s']:.2f} s wall for {row['sim_s']:.2f} s simulated "
        f"({row['real_time_factor']:.2f}x real time); CPU {row['cpu_s']:.2f} s "
        f"({row['cpu_real_time_factor']:.2f}x)"
        + (
            f", {row['cpu_ratio_without_humans']:.2f}x the CPU without them (solvers' build apart)"
            if "cpu_ratio_without_humans" in row
            else ""
        )
        + f"; planning call p99 {row['call_p99_ms']:.1f} ms, largest "
        f"{row['call_max_ms']:.1f} ms; backups {row['backups']} "
        f"({row['deadline_backups']} backup:deadline)"
    )


def _cmd_bench(args: argparse.Namespace) -> int:
    from muacp.experiments.bench import episode_bench, ratios, solver_bench
    from muacp.experiments.outputs import check_writable

    if args.json is not None:
        check_writable(args.json, "--json")  # before minutes of benchmarking

    def show(row: dict) -> None:
        if "scenario" in row:
            print(_episode_line(row), flush=True)
        else:
            print(
                f"{row['config']:<9} N={row['N']:<3} M={row['neighbours']:<3} "
                f"median {row['median_ms']:6.2f} ms  p95 {row['p95_ms']:6.2f}  "
                f"p99 {row['p99_ms']:6.2f}  max {row['max_ms']:6.2f}  "
                f"iter {row['iterations']:5.1f}  failures {row['failures']}  "
                f"fallbacks {row['fallbacks']}  plan median {row['plan_median_ms']:6.2f}  "
                f"plan-solve {row['overhead_median_ms']:5.2f}  cpu: solve median "
                f"{row['cpu_median_ms']:6.2f} p99 {row['cpu_p99_ms']:6.2f} plan "
                f"{row['plan_cpu_median_ms']:6.2f} "
                f"plan-solve {row['overhead_cpu_median_ms']:5.2f}  cost {row['cost']:9.1f}  "
                f"min slack {row['min_margin_slack']:.2f} m",
                flush=True,
            )

    if args.scaling:
        return _bench_scaling(args, show)
    if args.reference or args.out is not None:
        raise ScenarioError(f"{'--reference' if args.reference else '--out'}: only with --scaling")
    if args.stages:
        from muacp.experiments.stages import stage_bench, stage_table

        for flag, given in (("--quick", args.quick), ("--planes", args.planes)):
            if given:
                raise ScenarioError(f"{flag}: not with --stages")
        names = _scenario_names(args.episodes) if args.episodes else None
        rows = stage_bench(args.steps or 100, *((names,) if names else ()))
        print(stage_table(rows), end="")
        _write_bench_json(args.json, rows)
        return 0
    if args.planes:
        from muacp.experiments.bench import plane_bench

        for flag, given in (
            ("--quick", args.quick),
            ("--episodes", args.episodes is not None),
            ("--horizons", args.horizons is not None),
            ("--neighbours", args.neighbours is not None),
        ):
            if given:
                raise ScenarioError(f"{flag}: not with --planes")

        rows = plane_bench()
        for r in rows:
            print(
                f"{r['function']:<6} {r['pairs']} pairs: virtual machine {r['vm_us']:.1f} us, "
                f"compiled {r['compiled_us']:.1f} us ({r['speedup']:.1f}x"
                f"{'' if r['compiled'] else ', no compiler: both uncompiled'}); "
                f"identical: {r['identical']}"
            )
        _write_bench_json(args.json, rows)
        return 0
    if args.episodes is not None:
        rows = episode_bench(_scenario_names(args.episodes), progress=show)
        _write_bench_json(args.json, rows)
        return 0
    horizons, neighbours = ((20, 30), (5,)) if args.quick else ((20, 30, 40), (2, 5, 10))
    horizons, neighbours = args.horizons or horizons, args.neighbours or neighbours
    rows = solver_bench(horizons, neighbours, args.steps or 60, progress=show)
    for r in ratios(rows):
        print(
            f"ratio reference/default N={r['N']} M={r['neighbours']}: median "
            f"{r['median_ratio']:.2f}x, p99 {r['p99_ratio']:.2f}x, CPU median "
            f"{r['cpu_median_ratio']:.2f}x; cost default/reference {r['cost_ratio']:.4f}"
        )
    if not args.quick and args.horizons is None and args.neighbours is None:
        rows += episode_bench(progress=show)
    _write_bench_json(args.json, rows)
    return 0


def _scenario_names(text: str) -> tuple[str, ...]:
    from muacp.scenario import bundled_names

    names = tuple(n.strip() for n in text.split(","))
    known = set(bundled_names())
    for name in names:
        if name not in known:
            raise ScenarioError(f"--episodes: no bundled scenario {name!r}")
    return names


def _write_bench_json(path: Path | None, value: Any, what: str = "--json") -> None:
    from muacp.experiments.outputs import write_output
    from muacp.records import json_text

    if path is None:
        return
    write_output(path, json_text(value), what)  # strict JSON: a NaN is written as null
    print(f"wrote {path}")


def _bench_scaling(args: argparse.Namespace, show: Any) -> int:
    from muacp.experiments.outputs import check_writable
    from muacp.experiments.scaling import scaling_bench, scaling_fits, table, write_scaling

    if args.episodes is not None:
        raise ScenarioError("--episodes: not with --scaling")
    out = args.out
    if out is None:
        out = args.json.parent if args.json is not None else _default_out("bench-scaling")
    check_writable(out, "--out", folder=True)
    steps = args.steps or (10 if args.quick else 60)
    rows = scaling_bench(steps=steps, reference=args.reference, progress=show)
    fits = scaling_fits(rows)
    print(table(rows, fits))
    data = args.json or out / "scaling.json"
    try:
        write_scaling(rows, fits, out / "scaling.png", data)
    except OSError as exc:
        raise ScenarioError(f"--out: cannot write {out} ({exc.strerror})") from None
    print(f"wrote {out / 'scaling.png'} and {data}")
    return 0


def _dispatch(args: argparse.Namespace) -> int:
    """Run the subcommand ``args`` names."""
    commands = {
        "export": _cmd_export,
        "import": _cmd_import,
        "experiment": _cmd_experiment,
        "bench": _cmd_bench,
        "animate": _cmd_animate,
        "report": _cmd_report,
        "perception-stats": _cmd_perception_stats,
        "peer": _cmd_peer,
    }
    if args.command == "scenarios":
        return _cmd_scenarios()
    return commands.get(args.command, _cmd_run)(args)


class _OutputFailed(Exception):
    """Standard output could not be written (a full disk or device)."""


class _Stdout:
    """``sys.stdout`` whose write errors (other than a closed pipe) are
    :class:`_OutputFailed`, told apart from every other ``OSError``."""

    def __init__(self, stream: Any) -> None:
        self._stream = stream

    def _call(self, name: str, *args: Any) -> Any:
        try:
            return getattr(self._stream, name)(*args)
        except BrokenPipeError:
            raise
        except OSError as exc:
            raise _OutputFailed(exc.strerror or str(exc)) from None

    def write(self, text: str) -> int:
        return self._call("write", text)

    def flush(self) -> None:
        self._call("flush")

    def __getattr__(self, name: str) -> Any:
        return getattr(self._stream, name)


def _silence_stdout() -> None:
    """Point standard output at the null device: Python's flush at exit stays quiet."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``muacp`` console script."""
    args = build_parser().parse_args(argv)
    configure_logging(args.verbose, args.quiet)
    limit_blas_threads()
    stdout, sys.stdout = sys.stdout, _Stdout(sys.stdout)
    try:
        code = _dispatch(args)
        sys.stdout.flush()  # a write error of the output surfaces here, not at exit
        return code
    except (ScenarioError, FileExistsError, ValueError) as exc:
        print(f"muacp: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt as exc:  # SIGINT, or SIGTERM raised as Terminated
        print("muacp: interrupted", file=sys.stderr)
        return 128 + int(getattr(exc, "signum", 2))
    except BrokenPipeError:  # `muacp run ... | head`: the reader left, nothing to report
        _silence_stdout()
        return 141
    except _OutputFailed as exc:
        _silence_stdout()
        print(f"muacp: error: cannot write the output ({exc})", file=sys.stderr)
        return 1
    finally:
        sys.stdout = stdout


if __name__ == "__main__":
    sys.exit(main())
