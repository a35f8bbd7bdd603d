"""Animation frames: which steps are drawn, and margin ellipses from the recorded margins."""

from __future__ import annotations

from dataclasses import replace

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.patches import Ellipse

from muacp.experiments.running.run import run_episode
from muacp.records import episode_frames
from muacp.scenario import load_scenario
from muacp.visualization.animation import _draw_detections, frame_steps


def test_frame_steps_end_with_the_last_state():
    assert frame_steps(12, 2) == [0, 2, 4, 6, 8, 10, 12]
    assert frame_steps(5, 2) == [0, 2, 4, 5]


@pytest.fixture(scope="module")
def frames():
    sc = replace(load_scenario("table1_3"), steps=4)
    episode, _ = run_episode(sc, seed=4)
    return episode_frames(episode)


def test_margin_ellipses_use_the_recorded_margins(frames):
    """Each ellipse is the detected box grown by the margin its planner recorded (changed
    here to a value no formula gives), and none is drawn without a recorded margin."""
    t, k = 2, 1
    rows = np.flatnonzero((frames.margins[:, 0] == t) & (frames.margins[:, 1] == k))
    assert rows.size
    margins = frames.margins.copy()
    margins[rows, 2] = 1.234
    dropped = str(frames.margin_ids[rows[0]])
    keep = np.ones(len(margins), dtype=bool)
    keep[rows[0]] = False
    changed = replace(frames, margins=margins[keep], margin_ids=frames.margin_ids[keep])
    fig, ax = plt.subplots()
    _draw_detections(ax, changed, t, k)
    ellipses = [p for p in ax.patches if isinstance(p, Ellipse)]
    dets = frames.detections
    mine = np.flatnonzero((dets[:, 0] == t) & (dets[:, 1] == k))
    expected = [
        (dets[r, 6] + 2 * 1.234, dets[r, 7] + 2 * 1.234)
        for r in mine
        if str(frames.detection_ids[r]) != dropped
        and str(frames.detection_ids[r]) in set(frames.margin_ids[rows])
    ]
    assert len(ellipses) == len(expected) == rows.size - 1
    got = sorted((e.width, e.height) for e in ellipses)
    np.testing.assert_allclose(np.array(got).reshape(-1, 2), np.array(sorted(expected)))
    plt.close(fig)
