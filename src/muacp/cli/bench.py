"""``muacp bench``: the solver benchmark, episodes, scaling and stage timers."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING, Any

from muacp.errors import ScenarioError

if TYPE_CHECKING:
    pass
from muacp.cli.common import _default_out, _scenario_names, _write_bench_json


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
    from muacp.experiments.benchmarks.bench import episode_bench, ratios, solver_bench
    from muacp.experiments.running.outputs import check_writable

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
        from muacp.experiments.benchmarks.stages import stage_bench, stage_table

        for flag, given in (("--quick", args.quick), ("--planes", args.planes)):
            if given:
                raise ScenarioError(f"{flag}: not with --stages")
        names = _scenario_names(args.episodes) if args.episodes else None
        rows = stage_bench(args.steps or 100, *((names,) if names else ()))
        print(stage_table(rows), end="")
        _write_bench_json(args.json, rows)
        return 0
    if args.planes:
        from muacp.experiments.benchmarks.bench import plane_bench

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
            f"ratio {r.get('peer', 'reference')}/default N={r['N']} M={r['neighbours']}: median "
            f"{r['median_ratio']:.2f}x, p99 {r['p99_ratio']:.2f}x, CPU median "
            f"{r['cpu_median_ratio']:.2f}x; cost default/{r.get('peer', 'reference')} "
            f"{r['cost_ratio']:.6f}"
        )
    if not args.quick and args.horizons is None and args.neighbours is None:
        rows += episode_bench(progress=show)
    _write_bench_json(args.json, rows)
    return 0


def _bench_scaling(args: argparse.Namespace, show: Any) -> int:
    from muacp.experiments.benchmarks.scaling import (
        scaling_bench,
        scaling_fits,
        table,
        write_scaling,
    )
    from muacp.experiments.running.outputs import check_writable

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
