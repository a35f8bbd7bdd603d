"""``muacp experiment`` (Table I, margins, mixed traffic, sweeps, resuming) and
``muacp perception-stats``."""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from muacp.errors import ScenarioError

if TYPE_CHECKING:
    pass
from muacp.cli.common import _default_out, _show_progress, _unique_overrides, _workers


def _experiment_request(args: argparse.Namespace) -> tuple[dict[str, Any], Any]:
    """What ``muacp experiment`` asks for: the definition fields given on the command line
    (with ``--resume``, each must agree with the folder's) and the sweep, if a file names
    one.

    :raises ScenarioError: a bad or repeated option, naming it
    """
    from muacp.experiments.studies.experiment import sweep_from_file, sweep_plan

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
    from muacp.experiments.running.outputs import MIN_FREE_BYTES, check_writable, output_target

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

    from muacp.experiments.running.jobs import Execution
    from muacp.experiments.running.journal import MANIFEST
    from muacp.experiments.running.runner import ExperimentFailed, ExperimentInterrupted, run_plan
    from muacp.experiments.studies.experiment import resume_experiment, sweep_plan, table1_plan
    from muacp.experiments.studies.margins import margins_plan
    from muacp.experiments.studies.mixed import mixed_plan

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
    from muacp.experiments.reporting.terminal import compact_summary

    print(compact_summary(out / f"{plan.summary}.csv"))
    print(f"wrote {out}/")
    return 0


def _cmd_perception_stats(args: argparse.Namespace) -> int:
    from muacp.experiments.studies.perception_stats import perception_stats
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
