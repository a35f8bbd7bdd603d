"""Where a planning call spends its time: CPU-clock timers per stage (``muacp bench --stages``).

The RC-MPC planning call (:mod:`muacp.planning.rcmpc`) runs, per vehicle and step:

* ``world view``: the neighbour set (:func:`muacp.planning.neighbours.observe`: the
  method's world view, fusion, predictions, margins);
* ``formation``: the slot order, the stretch schedule and the lane corridor
  (:meth:`~muacp.planning.platoon.PlatoonRole.update_order`,
  :meth:`~muacp.planning.platoon.PlatoonRole.corridor`);
* ``gap checks``: the merge decision (:meth:`~muacp.planning.platoon.PlatoonRole.lateral_goal`,
  gap acceptance against every neighbour's prediction);
* ``reference``: the slot trajectory, the IDM cap and the lane-change reference;
* ``problem``: the headway margins and the OBCA slots
  (:func:`~muacp.planning.neighbours.with_headway`,
  :meth:`~muacp.planning.neighbours.SlotAssigner.fill`);
* ``solve``: the solver chain (fast path, IPOPT fallback);
* ``safety``: the overlap test and the pre-collision check with the backup plan;

and ``other`` is the rest of the call (screening the messages, the motion estimator,
packing the output). Each stage is timed on the process CPU clock (``time.process_time``,
which a loaded machine inflates far less than wall time) by wrapping those functions for
the duration of :func:`stage_timers`; nothing in the planner changes. :func:`stage_bench`
runs the bundled ``lane_change_6``, ``platoon_12`` and ``platoon_20`` (6, 12 and 20
vehicles) and gives, per stage, the median, p99 and mean CPU time per planning call.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import replace
from typing import Any

import numpy as np

STAGES = ("world view", "formation", "gap checks", "reference", "problem", "solve", "safety")
"""The stages, in the order of the call; ``other`` and ``call`` come after them."""
SCENARIOS = ("lane_change_6", "platoon_12", "platoon_20")
"""The bundled starts :func:`stage_bench` times: 6, 12 and 20 vehicles."""


class StageTimes:
    """CPU seconds per stage, one entry per planning call."""

    def __init__(self) -> None:
        self.calls: list[dict[str, float]] = []
        self.current: dict[str, float] | None = None

    def add(self, stage: str, seconds: float) -> None:
        if self.current is not None:
            self.current[stage] = self.current.get(stage, 0.0) + seconds

    def summary(self) -> dict[str, dict[str, float]]:
        """Per stage (and ``other``, ``call``): ``median_ms``, ``p99_ms``, ``mean_ms``."""
        out = {}
        for stage in (*STAGES, "other", "call"):
            t = np.array([c.get(stage, 0.0) for c in self.calls]) * 1e3
            if not t.size:
                t = np.zeros(1)
            out[stage] = {
                "median_ms": float(np.median(t)),
                "p99_ms": float(np.percentile(t, 99)),
                "mean_ms": float(t.mean()),
            }
        return out


def _timed(times: StageTimes, stage: str, fn: Callable) -> Callable:
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        start = time.process_time()
        try:
            return fn(*args, **kwargs)
        finally:
            times.add(stage, time.process_time() - start)

    return wrapper


def _call(times: StageTimes, fn: Callable) -> Callable:
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        times.current = {}
        start = time.process_time()
        try:
            return fn(*args, **kwargs)
        finally:
            call = times.current
            call["call"] = time.process_time() - start
            call["other"] = call["call"] - sum(call.get(s, 0.0) for s in STAGES)
            times.calls.append(call)
            times.current = None

    return wrapper


@contextmanager
def stage_timers() -> Iterator[StageTimes]:
    """Time every RC-MPC planning call's stages while the context is open."""
    from muacp.planning import rcmpc
    from muacp.planning.chain import SolverChain
    from muacp.planning.neighbours import SlotAssigner
    from muacp.planning.platoon import PlatoonRole
    from muacp.planning.safety import SafetyLayer

    times = StageTimes()
    targets = [
        (rcmpc, "observe", "world view"),
        (PlatoonRole, "update_order", "formation"),
        (PlatoonRole, "corridor", "formation"),
        (PlatoonRole, "lateral_goal", "gap checks"),
        (rcmpc.RCMPCPlanner, "_reference", "reference"),
        (rcmpc, "with_headway", "problem"),
        (SlotAssigner, "fill", "problem"),
        (SolverChain, "solve", "solve"),
        (SafetyLayer, "overlaps", "safety"),
        (SafetyLayer, "check", "safety"),
    ]
    saved = [(owner, name, getattr(owner, name)) for owner, name, _ in targets]
    saved.append((rcmpc.RCMPCPlanner, "_step", rcmpc.RCMPCPlanner._step))
    try:
        for owner, name, stage in targets:
            setattr(owner, name, _timed(times, stage, getattr(owner, name)))
        rcmpc.RCMPCPlanner._step = _call(times, rcmpc.RCMPCPlanner._step)
        yield times
    finally:
        for owner, name, fn in saved:
            setattr(owner, name, fn)


def stage_bench(
    steps: int = 100, scenarios: tuple[str, ...] = SCENARIOS, progress: Callable | None = None
) -> list[dict[str, Any]]:
    """One row per scenario: ``scenario``, ``vehicles``, ``calls`` and, per stage,
    ``<stage>`` -> ``{median_ms, p99_ms, mean_ms}`` of the CPU time per planning call
    (``steps`` steps of each, perfect information, the scenario's own solver)."""
    from muacp.experiments.running.run import run_episode
    from muacp.scenario import load_scenario

    rows = []
    for name in scenarios:
        sc = load_scenario(name)
        sc = replace(sc, steps=min(steps, sc.steps))
        with stage_timers() as times:
            run_episode(sc, "muacp")
        row = {"scenario": name, "vehicles": len(sc.vehicles), "calls": len(times.calls)}
        row.update(times.summary())
        rows.append(row)
        if progress is not None:
            progress(row)
    return rows


def stage_table(rows: list[dict[str, Any]]) -> str:
    """A Markdown table of :func:`stage_bench`'s rows: median (p99) CPU ms per call."""
    head = "| stage | " + " | ".join(f"{r['vehicles']} vehicles ({r['scenario']})" for r in rows)
    lines = [head + " |", "|---|" + "---|" * len(rows)]
    for stage in (*STAGES, "other", "call"):
        cells = [f"{r[stage]['median_ms']:.3f} ({r[stage]['p99_ms']:.3f})" for r in rows]
        lines.append(f"| {stage} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
