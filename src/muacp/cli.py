"""The ``muacp`` command line: parses arguments and calls the library, nothing more.

Bad input (a missing file, bad YAML, a bad value) prints one line naming the field and
exits with code 2.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from muacp.scenario import ScenarioError, bundled_names, load_scenario, parse_override

if TYPE_CHECKING:
    from muacp.config import Scenario
    from muacp.experiments.metrics import EpisodeMetrics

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


_seed = _int_at_least(0)
_positive_int = _int_at_least(1)


def build_parser() -> argparse.ArgumentParser:
    from muacp import __version__
    from muacp.config import SOLVERS
    from muacp.planning.factory import METHODS

    parser = _Parser(prog="muacp", description="Multi-uncertainty aware cooperative planning.")
    parser.add_argument("--version", action="version", version=f"muacp {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    sub.add_parser("scenarios", help="list the bundled scenarios")
    run = sub.add_parser("run", help="run one scenario (2D simulator, highway-env or CARLA)")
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
        choices=["2d", "highway", "carla"],
        help="simulator: the embedded 2D one (default), highway-env, or a CARLA server",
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
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.add_argument(
        "--progress",
        action="store_true",
        help="show the progress bar even when stderr is not a terminal",
    )
    exp = sub.add_parser("experiment", help="run a Monte Carlo experiment")
    exp.add_argument("config", help="'table1' (the paper's Table I) or a sweep YAML file")
    exp.add_argument(
        "--runs",
        type=_positive_int,
        default=20,
        help="runs per method and platoon size (table1; default 20)",
    )
    exp.add_argument("--seed", type=_seed, default=0, help="experiment seed (table1)")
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
        help="table1: override a scenario field of every episode by its dotted key, e.g. "
        "planner.horizon=30 (repeatable; the title and scenarios/*.yaml record it)",
    )
    exp.add_argument("--jobs", type=_positive_int, default=1, help="parallel worker processes")
    exp.add_argument(
        "--backend",
        default="process",
        choices=["process", "ray"],
        help="process pool (default) or a Ray cluster (RAY_ADDRESS or local)",
    )
    exp.add_argument(
        "--out", type=Path, help="output folder (default: runs/<experiment>-<timestamp>/)"
    )
    exp.add_argument("--quiet", action="store_true", help="no progress bar")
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
        help="N = 20 with 5 neighbours only, both configurations, no episodes",
    )
    bench.add_argument(
        "--steps",
        type=_positive_int,
        default=60,
        help="receding-horizon steps per solver run (default 60)",
    )
    bench.add_argument("--json", type=Path, help="write every row to this JSON file")
    exp.add_argument(
        "--progress",
        action="store_true",
        help="show the progress bar even when stderr is not a terminal",
    )
    return parser


def _cmd_scenarios() -> int:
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
    overrides = dict(parse_override(text) for text in args.set)
    if args.solver:
        overrides["solver.name"] = args.solver
    scenario = load_scenario(args.scenario, overrides or None)
    if args.steps is not None:
        scenario = replace(scenario, steps=args.steps)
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
    return {}


def _num(value: float | None, unit: str, digits: int = 2) -> str:
    """``value`` with its unit, or ``n/a`` when it is None."""
    return "n/a" if value is None else f"{value:.{digits}f}{unit}"


def _when(time_s: float | None) -> str:
    """A time [s], or ``never``."""
    return "never" if time_s is None else f"{time_s:.2f} s"


def _verdict(metrics: EpisodeMetrics) -> str:
    """``SUCCESS``, or ``FAILURE (reason, ...)``."""
    if metrics.success:
        return "SUCCESS"
    return f"FAILURE ({', '.join(metrics.failure_reasons)})"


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
        f"  planning time median {st.median:.1f} ms, p95 {st.p95:.1f} ms, "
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
    from muacp.experiments.outputs import write_run
    from muacp.experiments.run import make_plant, run_episode

    scenario = _run_scenario(args)
    out = args.out if args.out is not None else _default_out(scenario.name)
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise ScenarioError(f"--out: {out} exists and is not an empty folder")
    options = _plant_options(args)

    def simulate(method: str):
        plant = make_plant(scenario, args.sim, **options)
        result = run_episode(
            scenario, method, seed=args.seed, progress=_show_progress(args), plant=plant
        )
        return result, plant

    (episode, metrics), plant = simulate(args.method)
    compare = [simulate(m)[0] for m in args.compare]
    extra = []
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

        write_report(out)
    _print_run(args, metrics, [m for _, m in compare])
    print(f"  wrote {out}/")
    return 0


def _cmd_experiment(args: argparse.Namespace) -> int:
    from muacp.experiments.experiment import run_sweep, run_table1, sweep_from_file
    from muacp.experiments.jobs import Execution

    progress = _show_progress(args)
    if args.config == "table1":
        out = args.out if args.out is not None else _default_out("table1")
        overrides = dict(parse_override(text) for text in args.set)
        run_table1(
            out,
            args.runs,
            args.seed,
            args.steps,
            args.solver,
            overrides,
            Execution(args.jobs, args.backend, progress),
        )
        print((out / "table1.md").read_text())
    else:
        if args.set:
            raise ScenarioError("--set: only with table1; a sweep file sets fields in its grid")
        config = sweep_from_file(args.config)
        if args.steps is not None:
            config = replace(config, steps=args.steps)
        out = args.out if args.out is not None else _default_out(config.name)
        run_sweep(config, out, Execution(args.jobs, args.backend, progress))
        print((out / "summary.md").read_text())
    print(f"wrote {out}/")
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


def _cmd_bench(args: argparse.Namespace) -> int:
    import json

    from muacp.experiments.bench import episode_bench, ratios, solver_bench

    if args.json is not None and args.json.exists() and args.json.is_dir():
        raise ScenarioError(f"--json: {args.json} is a folder")

    def show(row: dict) -> None:
        if "scenario" in row:
            print(
                f"episode {row['scenario']:<14} {row['vehicles']:>3} vehicles: "
                f"{row['wall_s']:.2f} s wall for {row['sim_s']:.2f} s simulated "
                f"({row['real_time_factor']:.2f}x real time)",
                flush=True,
            )
        else:
            print(
                f"{row['config']:<9} N={row['N']:<3} M={row['neighbours']:<3} "
                f"median {row['median_ms']:6.2f} ms  p95 {row['p95_ms']:6.2f}  "
                f"p99 {row['p99_ms']:6.2f}  max {row['max_ms']:6.2f}  "
                f"iter {row['iterations']:5.1f}  failures {row['failures']}  "
                f"fallbacks {row['fallbacks']}  plan median {row['plan_median_ms']:6.2f}  "
                f"cost {row['cost']:9.1f}  min slack {row['min_margin_slack']:.2f} m",
                flush=True,
            )

    horizons, neighbours = ((20,), (5,)) if args.quick else ((20, 40), (2, 5, 10))
    rows = solver_bench(horizons, neighbours, args.steps, progress=show)
    for r in ratios(rows):
        print(
            f"ratio reference/default N={r['N']} M={r['neighbours']}: median "
            f"{r['median_ratio']:.2f}x, p99 {r['p99_ratio']:.2f}x; cost default/reference "
            f"{r['cost_ratio']:.4f}"
        )
    if not args.quick:
        rows += episode_bench(progress=show)
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(rows, indent=2) + "\n")
        print(f"wrote {args.json}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``muacp`` console script."""
    args = build_parser().parse_args(argv)
    try:
        if args.command == "scenarios":
            return _cmd_scenarios()
        if args.command == "experiment":
            return _cmd_experiment(args)
        if args.command == "bench":
            return _cmd_bench(args)
        if args.command == "animate":
            return _cmd_animate(args)
        if args.command == "report":
            return _cmd_report(args)
        return _cmd_run(args)
    except (ScenarioError, FileExistsError, ValueError) as exc:
        print(f"muacp: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("muacp: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # `muacp run ... | head`: the reader left, nothing to report
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # no second error when Python flushes stdout
        return 141


if __name__ == "__main__":
    sys.exit(main())
