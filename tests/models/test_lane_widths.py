"""Lanes of their own widths (``road.lane_widths``): edges, centres and lanes of a road of
3.0, 3.5 and 4.0 m lanes against hand-computed values, its YAML and its errors; the road of
one width keeps its old formulas to the last bit."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from muacp.cli import main
from muacp.models.road import Road
from muacp.scenario import ScenarioError, dump_scenario, load_scenario, scenario_from_dict

# by hand: edges 0, 3.0, 3.0 + 3.5 = 6.5, 6.5 + 4.0 = 10.5; centres half a lane in
EDGES = [0.0, 3.0, 6.5, 10.5]
CENTRES = [1.5, 4.75, 8.5]


def _road(**kw) -> Road:
    return Road(lanes=3, lane_widths=(3.0, 3.5, 4.0), **kw)


def test_edges_centres_and_widths_by_hand():
    road = _road()
    assert road.lane_edges().tolist() == pytest.approx(EDGES)
    assert [road.edge(k) for k in range(4)] == pytest.approx(EDGES)
    assert road.lane_centres().tolist() == pytest.approx(CENTRES)
    assert [road.lane_centre(k) for k in range(3)] == pytest.approx(CENTRES)
    assert [road.width_of(k) for k in range(3)] == [3.0, 3.5, 4.0]
    assert road.width == pytest.approx(10.5) and not road.uniform
    assert road.carriageway(1) == pytest.approx((0.0, 10.5))
    assert road.centre_line is None


def test_lane_of_takes_a_boundary_to_the_lane_above_and_clips_to_the_road():
    road = _road()
    ys = [-2.0, 0.0, 2.999, 3.0, 6.499, 6.5, 10.499, 10.5, 14.0]
    lanes = [0, 0, 0, 1, 1, 2, 2, 2, 2]
    assert [road.lane_of(y) for y in ys] == lanes
    assert road.lanes_of(np.array(ys)).tolist() == lanes
    # the old grid of one 3.7 m width would put 3.5 m in lane 0 and 7.0 m in lane 1
    assert road.lane_of(3.5) == 1 and road.lane_of(7.0) == 2


def test_a_two_way_road_puts_its_centre_line_on_the_true_boundary():
    road = Road(lanes=4, lane_widths=(3.0, 3.5, 4.0, 3.25), oncoming_lanes=2)
    assert road.centre_line == pytest.approx(6.5)
    assert road.carriageway(1) == pytest.approx((0.0, 6.5))
    assert road.carriageway(-1) == pytest.approx((6.5, 13.75))
    assert road.lane_centre(3) == pytest.approx(10.5 + 1.625)


def test_one_width_keeps_the_old_formulas_bit_for_bit():
    road = Road(lanes=5, lane_width=3.7, oncoming_lanes=2)
    assert road.uniform and road.lane_widths is None
    for k in range(5):
        assert road.lane_centre(k) == (k + 0.5) * 3.7
        assert road.width_of(k) == 3.7
    assert road.lane_centres().tolist() == ((np.arange(5) + 0.5) * 3.7).tolist()
    assert road.lane_edges().tolist() == [k * 3.7 for k in range(6)]
    assert road.centre_line == 3 * 3.7 and road.width == 5 * 3.7
    assert road.carriageway(-1) == (3 * 3.7, 5 * 3.7)
    for y in np.linspace(-1.0, 20.0, 211):
        assert road.lane_of(float(y)) == int(np.clip(np.floor(y / 3.7), 0, 4))


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"lane_widths": (3.5, 3.5)}, r"^lane_widths: must list one width per lane \(3\)"),
        ({"lane_widths": (3.5, 3.5, 3.5, 3.5)}, r"^lane_widths: must list one width per lane"),
        ({"lane_widths": [3.5, 3.5, 3.5]}, r"^lane_widths: must be a tuple of widths"),
        ({"lane_widths": (3.5, 0.5, 3.5)}, r"^lane_widths\[1\]: "),
        ({"lane_widths": (3.5, 3.5, 11.0)}, r"^lane_widths\[2\]: "),
        ({"lane_widths": (3.5, float("nan"), 3.5)}, r"^lane_widths\[1\]: "),
    ],
)
def test_bad_lane_widths_name_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        Road(lanes=3, **kwargs)


def _document(widths) -> dict:
    return {
        "name": "widths",
        "road": {"lanes": 3, "lane_widths": widths},
        "vehicles": [
            {"id": "lv", "role": "LV", "lane": 1, "x": 40, "v": 20},
            {"id": "fv", "role": "FV", "lane": 0, "x": 20, "v": 20},
        ],
    }


def test_yaml_reads_the_widths_and_dumps_them_back():
    sc = scenario_from_dict(_document([3.0, 3.5, 4.0]))
    assert sc.road.lane_widths == (3.0, 3.5, 4.0)
    text = dump_scenario(sc)
    assert "lane_widths:" in text
    assert scenario_from_dict(yaml.safe_load(text)) == sc
    plain = scenario_from_dict({**_document(None), "road": {"lanes": 3}})
    assert "lane_widths" not in dump_scenario(plain)  # one width: the document of old


def test_a_wrong_count_in_yaml_is_one_line_naming_the_field(tmp_path, capsys):
    with pytest.raises(ScenarioError, match=r"^road\.lane_widths: must list one width per lane"):
        scenario_from_dict(_document([3.5, 3.5]))
    with pytest.raises(ScenarioError, match=r"^road\.lane_widths\[0\]: must be a number"):
        scenario_from_dict(_document(["wide", 3.5, 3.5]))
    path = tmp_path / "bad.yaml"
    path.write_text(
        "name: bad\nroad: {lanes: 3, lane_widths: [3.5, 3.75]}\nvehicles:\n"
        "  - {id: lv, role: LV, lane: 1, x: 40, v: 20}\n"
        "  - {id: fv, role: FV, lane: 0, x: 20, v: 20}\n"
    )
    capsys.readouterr()
    assert main(["run", str(path), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "road.lane_widths: must list one width per lane (3)" in err


def test_a_bundled_scenario_takes_lane_widths_as_an_override():
    sc = load_scenario("lane_change_3", {"road.lane_widths": [3.0, 3.5, 4.0]})
    assert sc.road.lane_centres().tolist() == pytest.approx(CENTRES)
