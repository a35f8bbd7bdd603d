"""The planner at another git revision against this tree's, in one process, alternately:
what the fast path's and the planning call's Python/NumPy overhead costs, on identical
plans.

    python benchmarks/overhead.py solve [REV] [ROUNDS]
    python benchmarks/overhead.py call [REV] [ROUNDS]
    python benchmarks/overhead.py episode [REV] [ROUNDS] [SCENARIO] [STEPS]

``REV`` (default ``main``) is extracted with ``git archive`` and imported as the package
``muacp_rev`` (every ``muacp`` import in its sources renamed), beside this tree's
``muacp``; both use the same compiled libraries (cached by the hash of their code).

- ``solve``: the bench ego's 60 problems (``muacp bench``'s solver scenario, N = 30,
  5 neighbours, no deadline), each solved alone by both fast paths, call by call (the
  order swapped every call), ``ROUNDS`` times (default 20). Prints the median process CPU
  time of a solve of each and the median of the per-call ratios; every solution must be
  the same bit for bit (inputs, cost, status, iterations), else it stops.
- ``call``: the bench's default configuration (60 steps) run by both packages, whole runs
  alternately, ``ROUNDS`` times (default 7): medians over the runs of the bench's solve
  median (wall, CPU) and planning-call median (CPU) [ms]; the closed-loop costs must be
  equal.
- ``episode``: every vehicle's planning calls in the first ``STEPS`` (default 100) steps
  of a bundled start (default ``lane_change_6``), no deadline, whole runs alternately:
  per stage (``muacp bench --stages``) the median CPU time per call [ms] of each; the
  episodes' states must be equal bit for bit.
"""

from __future__ import annotations

import importlib
import io
import re
import subprocess
import sys
import tarfile
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def load_rev(rev: str):
    """The package ``muacp`` at ``rev`` as ``muacp_rev``."""
    tar = subprocess.run(
        ["git", "-C", str(ROOT), "archive", rev, "src/muacp"], capture_output=True, check=True
    ).stdout
    tmp = Path(tempfile.mkdtemp(prefix="muacp_rev_"))
    with tarfile.open(fileobj=io.BytesIO(tar)) as archive:
        archive.extractall(tmp, filter="data")
    pkg = tmp / "muacp_rev"
    (tmp / "src" / "muacp").rename(pkg)
    for path in pkg.rglob("*.py"):
        text = path.read_text()
        text = re.sub(r"(from|import) muacp\b", r"\1 muacp_rev", text)
        text = re.sub(r"\bmuacp\.(?=[a-z_])", "muacp_rev.", text)
        path.write_text(text)
    sys.path.insert(0, str(tmp))
    return importlib.import_module("muacp_rev")


def _problems():
    sys.path.insert(0, str(ROOT))
    from tests.planning.plan_replay import record_problems

    return record_problems()


def solve(rev: str = "main", rounds: int = 20) -> None:
    """The bench ego's problems solved by both fast paths, call by call."""
    load_rev(rev)
    old_sqp = importlib.import_module("muacp_rev.planning.sqp")
    from muacp.planning import sqp

    calls, spec = _problems()
    solvers = {"rev": old_sqp.FastMPC(spec), "tree": sqp.FastMPC(spec)}
    cpu: dict[str, list[float]] = {"rev": [], "tree": []}
    ratios = []
    for r in range(rounds):
        for i, (p, g) in enumerate(calls):
            order = ("rev", "tree") if (i + r) % 2 == 0 else ("tree", "rev")
            sols, t = {}, {}
            for label in order:
                start = time.process_time()
                sols[label] = solvers[label].solve(p, g)
                t[label] = time.process_time() - start
            a, b = sols["rev"], sols["tree"]
            same = (
                np.array_equal(a.inputs, b.inputs)
                and np.array_equal(a.states, b.states)
                and a.cost == b.cost
                and (a.status, a.iterations, a.success) == (b.status, b.iterations, b.success)
            )
            if not same:
                raise SystemExit(f"problem {i}: the plans differ ({a.status} / {b.status})")
            for label in t:
                cpu[label].append(t[label])
            ratios.append(t["rev"] / t["tree"])
    med = {k: float(np.median(v)) * 1e3 for k, v in cpu.items()}
    print(f"{len(calls)} problems x {rounds} rounds, solved alternately; plans identical")
    print(f"solve CPU median [ms]: {rev} {med['rev']:.3f}, tree {med['tree']:.3f}")
    print(
        f"ratio of medians {med['rev'] / med['tree']:.2f}x; median per-call ratio "
        f"{np.median(ratios):.2f}x"
    )


FIGURES = ("median_ms", "cpu_median_ms", "plan_cpu_median_ms", "overhead_cpu_median_ms")


def call(rev: str = "main", rounds: int = 7) -> None:
    """The bench's default configuration by both packages, whole runs alternately."""
    load_rev(rev)
    old = importlib.import_module("muacp_rev.experiments.benchmarks.bench")
    from muacp.experiments.benchmarks import bench

    mods = {"rev": old, "tree": bench}
    for m in mods.values():
        m.solver_row("default", 30, 5, 10)  # builds (and compiles) once
    rows: dict[str, list[dict]] = {"rev": [], "tree": []}
    for r in range(rounds):
        for label in ("rev", "tree") if r % 2 == 0 else ("tree", "rev"):
            rows[label].append(mods[label].solver_row("default", 30, 5, 60))
    med = {k: {f: float(np.median([x[f] for x in v])) for f in FIGURES} for k, v in rows.items()}
    costs = {k: [x["cost"] for x in v] for k, v in rows.items()}
    print(
        f"N=30 M=5, {rounds} alternate runs of 60 steps each; costs {costs['rev'][0]:.10f}, "
        f"{costs['tree'][0]:.10f}, equal: {costs['rev'] == costs['tree']}"
    )
    print("package " + "  ".join(f"{f:>22}" for f in FIGURES))
    for k, m in med.items():
        print(f"{k:<7} " + "  ".join(f"{m[f]:22.3f}" for f in FIGURES))
    print("ratio   " + "  ".join(f"{med['rev'][f] / med['tree'][f]:21.2f}x" for f in FIGURES))


def episode(rev: str = "main", rounds: int = 3, name: str = "lane_change_6", steps: int = 100):
    """Every vehicle's planning calls of ``name`` by both packages, per stage."""
    load_rev(rev)
    pkgs = {}
    for label, root in (("rev", "muacp_rev"), ("tree", "muacp")):
        pkgs[label] = tuple(
            importlib.import_module(f"{root}.{m}")
            for m in ("experiments.benchmarks.stages", "experiments.running.run", "scenario")
        )
    rows: dict[str, list[dict]] = {"rev": [], "tree": []}
    states = {}
    for r in range(rounds + 1):  # the first round builds
        for label in ("rev", "tree") if r % 2 == 0 else ("tree", "rev"):
            stages, run, scenario = pkgs[label]
            sc = scenario.load_scenario(name)
            sc = replace(sc, steps=steps, solver=replace(sc.solver, deadline=None))
            with stages.stage_timers() as times:
                ep, _metrics = run.run_episode(sc, "muacp")
            states[label] = ep.states()
            if r:
                rows[label].append(times.summary())
        if not np.array_equal(states["rev"], states["tree"]):
            raise SystemExit("the episodes differ")
    stage_names = list(rows["tree"][0])
    print(f"{name}, {steps} steps, {rounds} alternate runs; states identical")
    print(f"{'stage':<12} {rev:>10} {'tree':>10}  ratio  (median CPU per call [ms])")
    for s in stage_names:
        a = float(np.median([x[s]["median_ms"] for x in rows["rev"]]))
        b = float(np.median([x[s]["median_ms"] for x in rows["tree"]]))
        print(f"{s:<12} {a:10.3f} {b:10.3f}  {a / b if b else float('nan'):5.2f}x")


if __name__ == "__main__":
    mode, *rest = sys.argv[1:] or ["solve"]
    args = [rest[0]] if rest else []
    args += [int(a) for a in rest[1:2]]
    if mode == "episode":
        args += rest[2:3] + [int(a) for a in rest[3:4]]
    {"solve": solve, "call": call, "episode": episode}[mode](*args)
