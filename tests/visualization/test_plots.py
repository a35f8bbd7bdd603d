"""Episode figures: every figure of a noisy run is a PNG."""

from __future__ import annotations

from dataclasses import replace

import pytest
from PIL import Image

from muacp.experiments.running.run import run_episode
from muacp.scenario import load_scenario
from muacp.visualization.plots import (
    PANEL_LENGTH,
    plot_comparison,
    plot_detections,
    plot_profiles,
    plot_trajectories,
    road_panels,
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


def test_road_panels_cover_the_run_in_equal_stretches_of_at_most_the_panel_length():
    assert road_panels(0.0, 100.0) == [(0.0, 100.0)]
    assert road_panels(-10.0, 2 * PANEL_LENGTH - 10.0) == [
        (-10.0, PANEL_LENGTH - 10.0),
        (PANEL_LENGTH - 10.0, 2 * PANEL_LENGTH - 10.0),
    ]
    three = road_panels(0.0, 420.0)
    assert len(three) == 3 and three[0] == (0.0, 140.0) and three[-1][1] == 420.0
    assert len(road_panels(0.0, 10_000.0)) == 6  # at most six, longer ones beyond that


@pytest.mark.parametrize("spread, panels", [(60.0, 1), (400.0, 3)])
def test_a_long_run_is_drawn_in_panels_that_keep_its_lanes_readable(tmp_path, spread, panels):
    """A 420 m run used to be a 2323 x 173 px strip (its lanes 11 px high): in panels of at
    most 150 m each lane keeps tens of pixels."""
    sc = load_scenario("lane_change_3", {"steps": 4, "vehicles.0.x": spread})
    episode, _ = run_episode(sc, seed=0)
    assert len(road_panels(*_x_range(episode))) == panels
    plot_trajectories(episode, tmp_path / "t.png")
    width, height = Image.open(tmp_path / "t.png").size
    lane_px = height / panels * sc.road.lane_width / (sc.road.width + 6.0)
    assert lane_px >= 25 and height / width > 0.07 * panels


def _x_range(episode):
    x = episode.states()[..., 0]
    return x.min() - 5.0, x.max() + 5.0
