"""Episode figures: every figure of a noisy run is a PNG."""

from __future__ import annotations

from dataclasses import replace

from muacp.experiments.run import run_episode
from muacp.scenario import load_scenario
from muacp.visualization.plots import (
    plot_comparison,
    plot_detections,
    plot_profiles,
    plot_trajectories,
)

PNG = b"\x89PNG\r\n\x1a\n"


def test_every_figure_is_written(tmp_path):
    sc = replace(load_scenario("occlusion_3"), steps=6)
    episode, _ = run_episode(sc, seed=2)
    other, _ = run_episode(sc, "sem", seed=2)
    plot_trajectories(episode, tmp_path / "t.png")
    plot_profiles(episode, tmp_path / "p.png")
    plot_detections(episode, tmp_path / "d.png")
    plot_comparison([episode, other], tmp_path / "c.png")
    for name in ("t", "p", "d", "c"):
        assert (tmp_path / f"{name}.png").read_bytes()[:8] == PNG
