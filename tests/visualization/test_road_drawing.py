"""The drawn road: lane lines on the lanes' true edges, a closed lane's box as wide as the
lane."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402

from muacp.models.road import LaneEnd, Road  # noqa: E402
from muacp.visualization.plots import draw_road  # noqa: E402


def test_lane_lines_and_a_closed_lane_follow_each_lanes_width():
    road = Road(
        lanes=4,
        lane_widths=(3.0, 3.5, 4.0, 3.25),
        oncoming_lanes=1,
        lane_ends=(LaneEnd(lane=1, at=60.0),),
    )
    fig, ax = plt.subplots()
    draw_road(ax, road, 0.0, 100.0)
    ys = sorted({round(float(line.get_ydata()[0]), 9) for line in ax.lines})
    assert ys == pytest.approx([0.0, 3.0, 6.5, 10.5, 13.75])
    gold = [line for line in ax.lines if line.get_color() == "goldenrod"]
    assert len(gold) == 1 and gold[0].get_ydata()[0] == pytest.approx(10.5)  # the centre line
    (box,) = [p for p in ax.patches if p.get_hatch() == "//"]
    assert (box.get_y(), box.get_height(), box.get_x()) == pytest.approx((3.0, 3.5, 60.0))
    plt.close(fig)
