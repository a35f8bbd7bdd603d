"""``muacp perception-stats``: the correlation of confidence and box error per model."""

from __future__ import annotations

import numpy as np
import pytest

from muacp.cli import main
from muacp.experiments.studies.perception_stats import perception_stats, summarize
from muacp.scenario import load_scenario


def test_summary_by_hand():
    rho = np.array([0.2, 0.4, 0.6, 0.8])
    err = np.array([2.0, 1.5, 1.0, 0.1])
    s = summarize("x", rho, err, 6)
    assert s.pearson == pytest.approx(np.corrcoef(rho, err)[0, 1])
    assert s.spearman == pytest.approx(-1.0)
    assert (s.detections, s.pairs) == (4, 6)
    assert s.binned[0] == (0.0, 0.25, 1, 2.0) and s.binned[3] == (0.75, 1.0, 1, pytest.approx(0.1))
    flat = summarize("y", np.full(4, 0.7), err, 4)
    assert flat.pearson is None and flat.spearman is None


def test_coupled_confidence_tracks_the_error_and_constant_does_not():
    """On a short ``occlusion_3`` (the middle FV hides the LV from the top FV): the coupled
    model's rho falls as its error grows, strongly; the constant one's says nothing."""
    scenario = load_scenario("occlusion_3", {"steps": 30})
    rows = {r.model: r for r in perception_stats(scenario)}
    assert rows["noise"].pearson is None and rows["noise"].mean_confidence == pytest.approx(0.7)
    assert rows["noise_coupled"].pearson < -0.6 and rows["noise_coupled"].spearman < -0.6
    assert rows["noise_coupled"].detections == rows["noise_coupled"].pairs == 31 * 3 * 2
    assert rows["lidar"].pearson is not None and rows["lidar"].detections <= rows["lidar"].pairs


def test_cli_prints_one_row_per_model(capsys):
    assert main(["perception-stats", "lane_change_3", "--steps", "3", "--set", "seed=2"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("lane_change_3:")
    assert [line.split()[0] for line in out[2:]] == ["noise", "noise_coupled", "lidar"]
    assert main(["perception-stats", "lane_change_3", "--set", "perception.range=-1"]) == 2
