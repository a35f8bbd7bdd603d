"""The parser of the ``muacp`` command line: every subcommand and option, and the argument
types that refuse a bad value with one line (exit 2)."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    pass


EXIT_BAD_INPUT = 2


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


_seed = _int_at_least(0)


_positive_int = _int_at_least(1)


def build_parser() -> argparse.ArgumentParser:
    # Light modules only: --help and a scenario's one-line error answer at once.
    from muacp import __version__
    from muacp.choices import SOLVERS
    from muacp.experiments.studies.defaults import MARGIN_RUNS, MAX_RUNS, MIXED_RUNS, MIXED_SETTINGS
    from muacp.experiments.studies.defaults import MARGIN_SIGMAS as SIGMAS
    from muacp.experiments.studies.defaults import MARGIN_TAUS as TAUS
    from muacp.experiments.studies.defaults import MIXED_SENSITIVITY_RUNS as SENSITIVITY_RUNS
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
    run.add_argument(
        "--net",
        type=Path,
        help="a SUMO network (.net.xml): the road is read from it (sets sumo.net)",
    )
    run.add_argument(
        "--routes",
        type=Path,
        action="append",
        default=[],
        help="SUMO route file (.rou.xml) with the network's demand (repeatable; sets sumo.routes)",
    )
    run.add_argument(
        "--sumocfg",
        type=Path,
        help="a SUMO configuration: its network and demand (sets sumo.sumocfg)",
    )
    run.add_argument("--edge", help="the network's edge the fleet starts on (sets sumo.edge)")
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
    imp.add_argument("format", choices=["commonroad", "sumo"], help="the format")
    imp.add_argument("file", type=Path, help="a CommonRoad scenario XML or a SUMO .net.xml file")
    imp.add_argument("-o", "--out", type=Path, help="scenario YAML to write (default: stdout)")
    imp.add_argument(
        "--fleet",
        type=_positive_int,
        help="CommonRoad: plan the ego and the N-1 recorded vehicles nearest to it, replay "
        "the others (default: 1; every vehicle of a file muacp exported); SUMO: a fleet of "
        "N near the edge's start (default: 3)",
    )
    imp.add_argument("--edge", help="SUMO: the edge the fleet starts on (required)")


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
