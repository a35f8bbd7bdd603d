"""The road of a SUMO network: its lanes are the network's lane shapes (sumolib's points,
an independent reference), lanes that end are lane ends, what is no highway-like road is
refused with one line, and the slots that carry SUMO's cars."""

from __future__ import annotations

import subprocess
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

sumolib = pytest.importorskip("sumolib")

from muacp.adapters.sumo_network import (  # noqa: E402
    assign_slots,
    body_sizes,
    parked_state,
    size_group,
)
from muacp.adapters.sumo_road import network_road, offset_right  # noqa: E402
from muacp.adapters.sumo_scenario import same_road, scenario_on_network  # noqa: E402
from muacp.cli import main  # noqa: E402
from muacp.models.network import SumoNetwork  # noqa: E402
from muacp.scenario import load_scenario  # noqa: E402

BUNDLED = Path(str(resources.files("muacp").joinpath("scenarios")))
NET = BUNDLED / "sumo" / "on_ramp.net.xml"
CROSSING = Path(__file__).resolve().parents[1] / "data" / "sumo" / "crossing.net.xml"
LEFTHAND = CROSSING.with_name("on_ramp_lefthand.net.xml")


def _lane_points(shape: list[tuple[float, float]], per_segment: int = 10) -> np.ndarray:
    """A lane shape's vertices and points between them."""
    p = np.asarray(shape, float)
    u = np.linspace(0.0, 1.0, per_segment + 1)[1:, None]
    return np.vstack([p[:1], *[a + u * (b - a) for a, b in zip(p[:-1], p[1:], strict=True)]])


def test_lane_centres_lie_on_the_networks_lane_shapes():
    read = network_road(NET, "merge")
    road, net = read.road, sumolib.net.readNet(str(NET))
    assert read.edges == ("merge", "main_out")
    assert road.lanes == 3 and road.lane_width == pytest.approx(3.5)
    checked = 0
    for k, edge in enumerate(read.edges):
        for lane, index in enumerate(read.lanes[k]):
            if index is None:
                continue
            points = _lane_points(net.getEdge(edge).getLanes()[index].getShape())
            s = road.line.project(points)
            centre = np.column_stack([s, np.full(len(s), road.lane_centre(lane)), 0 * s])
            world = road.to_world(centre)[:, :2]
            assert np.max(np.hypot(*(world - points).T)) < 0.03  # [m]
            checked += 1
    assert checked == 5  # 3 lanes on merge, 2 on main_out


def test_the_acceleration_lane_ends_where_its_sumo_lane_does():
    read = network_road(NET, "merge")
    net = sumolib.net.readNet(str(NET))
    assert read.lanes == ((0, 1, 2), (None, 0, 1))  # merge lane 0 has no successor
    (end,) = read.road.lane_ends
    last = np.asarray(net.getLane("merge_0").getShape()[-1])
    z = read.road.to_world(np.array([end.at, read.road.lane_centre(0), 0.0]))
    assert end.lane == 0 and np.hypot(*(z[:2] - last)) < 0.03
    assert read.sumo_lane(1, 10.0) == ("merge", 1)
    assert read.sumo_lane(1, 400.0) == ("main_out", 0)
    assert read.sumo_lane(0, 400.0) is None


def test_an_acceleration_lane_that_joins_beside_the_road_is_a_lane_that_begins():
    """From the highway before the ramp (edge main_in): the ramp's acceleration lane on edge
    merge is road lane 0, beginning where that SUMO lane does and ending where it ends; the
    highway's lanes are road lanes 1 and 2 all along, on SUMO's lane shapes."""
    read = network_road(NET, "main_in")
    road, net = read.road, sumolib.net.readNet(str(NET))
    assert read.edges == ("main_in", "merge", "main_out")
    assert read.lanes == ((None, 0, 1), (0, 1, 2), (None, 0, 1)) and road.lanes == 3
    (start,), (end,) = road.lane_starts, road.lane_ends
    assert start.lane == 0 and end.lane == 0
    shape = net.getLane("merge_0").getShape()
    for at, point in ((start.at, shape[0]), (end.at, shape[-1])):
        z = road.to_world(np.array([at, road.lane_centre(0), 0.0]))
        assert np.hypot(*(z[:2] - np.asarray(point))) < 0.03  # [m]
    assert not road.is_open(0, start.at - 1.0) and road.is_open(0, start.at + 1.0)
    for k, edge in enumerate(read.edges):
        for lane, index in enumerate(read.lanes[k]):
            if index is None:
                continue
            points = _lane_points(net.getEdge(edge).getLanes()[index].getShape())
            s = road.line.project(points)
            centre = np.column_stack([s, np.full(len(s), road.lane_centre(lane)), 0 * s])
            assert np.max(np.hypot(*(road.to_world(centre)[:, :2] - points).T)) < 0.03
    assert read.sumo_lane(0, 10.0) is None and read.sumo_lane(1, 10.0) == ("main_in", 0)


def test_the_bend_has_the_networks_radius():
    road = network_road(NET, "merge").road
    s = np.linspace(420.0, 680.0, 50)  # inside the 800 m bend of the edge line
    radius = 800.0 + 10.5  # the reference line lies 3 lanes of 3.5 m to its right
    np.testing.assert_allclose(road.curvature(s), 1.0 / radius, rtol=0.1)


def test_the_bundled_scenario_carries_the_networks_road():
    sc = load_scenario("sumo_on_ramp")
    on = scenario_on_network(sc, BUNDLED)
    assert same_road(sc.road, on.road, tolerance=0.05)
    assert on.sumo.net == str(NET.resolve()) and Path(on.sumo.routes[0]).is_file()


def test_offset_right_mitres_a_corner():
    square = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]])
    out = offset_right(square, 1.0)
    np.testing.assert_allclose(out, [[0.0, -1.0], [11.0, -1.0], [11.0, 10.0]], atol=1e-12)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--net", "missing.net.xml", "--edge", "merge"], "sumo.net: no file"),
        (["--net", str(NET), "--edge", "nowhere"], "sumo.edge: no edge 'nowhere'"),
        (["--net", str(CROSSING), "--edge", "A1B1"], "crossing traffic"),
        (["--net", str(NET), "--edge", "merge", "--routes", "none.rou.xml"], "sumo.routes[0]"),
        (["--sumocfg", "none.sumocfg", "--edge", "merge"], "sumo.sumocfg: no file"),
    ],
)
def test_bad_networks_are_one_line_and_exit_2(tmp_path, capsys, monkeypatch, args, message):
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "run"
    code = main(["run", "lane_change_3", "--sim", "sumo", "--out", str(out), "-q", *args])
    err = capsys.readouterr().err
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1
    assert not out.exists()  # nothing written


def test_a_junction_with_traffic_lights_is_refused(tmp_path):
    from muacp.adapters.sumo import sumo_bin

    net = tmp_path / "tls.net.xml"
    done = subprocess.run(
        [str(sumo_bin() / "netconvert"), "--sumo-net-file", str(NET), "--tls.set",
         "merge_end", "-o", str(net), "--no-warnings", "true"],
        capture_output=True, text=True, check=False,
    )  # fmt: skip
    if done.returncode != 0:
        pytest.skip(f"netconvert failed: {done.stderr}")
    with pytest.raises(ValueError, match="junction merge_end: a traffic_light junction"):
        network_road(net, "merge")


def test_a_scenario_off_the_networks_road_is_refused():
    sc = load_scenario("sumo_on_ramp", {"vehicles.0.x": 5000.0})
    with pytest.raises(ValueError, match=r"vehicles\[0\].x: 5000 m is not on the road"):
        scenario_on_network(sc, BUNDLED)


def test_the_sumo_block_names_its_bad_field():
    with pytest.raises(ValueError, match="routes: needs a network"):
        SumoNetwork(routes=("a.rou.xml",))
    with pytest.raises(ValueError, match="routes: give routes or sumocfg, not both"):
        SumoNetwork(net="a.net.xml", routes=("a.rou.xml",), sumocfg="a.sumocfg", edge="e")
    with pytest.raises(ValueError, match="edge: missing"):
        SumoNetwork(net="a.net.xml")
    with pytest.raises(ValueError, match="tracked"):
        SumoNetwork(net="a.net.xml", edge="e", tracked=0)
    assert not SumoNetwork().active


def test_slots_keep_their_cars_and_fill_nearest_first():
    slots, left = assign_slots([None, None], {"a": 50.0, "b": 10.0, "c": 30.0}, reach=100.0)
    assert slots == ["b", "c"] and left == 1
    slots, left = assign_slots(slots, {"a": 5.0, "b": 150.0, "c": 40.0}, reach=100.0)
    assert slots == ["a", "c"] and left == 0  # c keeps its slot, a takes the one b left
    assert assign_slots(slots, {}, reach=100.0) == ([None, None], 0)


def test_body_sizes_and_groups():
    sizes = body_sizes(
        {"car": (4.8, 1.8), "DEFAULT_VEHTYPE": (5.0, 1.8), "DEFAULT_PEDTYPE": (0.2, 0.5),
         "truck": (12.0, 2.5), "twin": (4.8, 1.8), "muacp_fleet": (4.5, 1.8)}
    )  # fmt: skip
    assert sizes == [(12.0, 2.5), (5.0, 1.8), (4.8, 1.8)]
    assert size_group((4.8, 1.8), sizes) == 2
    assert size_group((4.9, 1.8), sizes) == 1  # the smallest that holds it
    assert size_group((20.0, 3.0), sizes) == 0  # none holds it: the largest
    a, b = parked_state(0), parked_state(1)
    assert a[1] < -100.0 and abs(a[0] - b[0]) >= 10.0


def test_import_sumo_writes_a_scenario_on_the_networks_road(tmp_path, capsys):
    out = tmp_path / "scenarios" / "ramp.yaml"
    args = ["import", "sumo", str(NET), "--edge", "merge", "--fleet", "4", "-o", str(out)]
    assert main(args) == 0
    sc = load_scenario(out)
    read = network_road(NET, "merge")
    assert same_road(sc.road, read.road, tolerance=1e-6)
    assert (out.parent / sc.sumo.net).resolve() == NET.resolve()  # relative to the file
    assert sc.sumo.edge == "merge" and len(sc.vehicles) == 4
    lv = next(v for v in sc.vehicles if v.role == "LV")
    assert lv.lane == 1  # lane 0 ends: the LV leads in the rightmost lane that goes on
    assert main(["import", "sumo", str(NET), "-o", str(tmp_path / "x.yaml")]) == 2
    assert "--edge: missing" in capsys.readouterr().err
    assert not (tmp_path / "x.yaml").exists()


def test_import_sumo_starts_the_fleet_in_lanes_that_are_there(tmp_path):
    out = tmp_path / "main_in.yaml"
    args = ["import", "sumo", str(NET), "--edge", "main_in", "--fleet", "3", "-o", str(out)]
    assert main(args) == 0
    sc = load_scenario(out)
    assert sc.road.lane_starts[0].lane == 0  # the acceleration lane begins further on
    assert sorted({v.lane for v in sc.vehicles}) == [1, 2]
    assert same_road(sc.road, network_road(NET, "main_in").road, tolerance=1e-6)


def _two_edge_net(tmp_path: Path, lanes: tuple[int, int], connections: list[tuple[int, int]]):
    """A straight network of edges ``a`` then ``b`` with ``lanes`` lanes and the lane
    ``connections`` from ``a`` to ``b`` (netconvert; the test skips without it)."""
    from muacp.adapters.sumo import sumo_bin

    (tmp_path / "n.nod.xml").write_text(
        '<nodes><node id="p" x="0" y="0"/><node id="q" x="200" y="0"/>'
        '<node id="r" x="400" y="0"/></nodes>'
    )
    (tmp_path / "n.edg.xml").write_text(
        f'<edges><edge id="a" from="p" to="q" numLanes="{lanes[0]}"/>'
        f'<edge id="b" from="q" to="r" numLanes="{lanes[1]}"/></edges>'
    )
    links = "".join(
        f'<connection from="a" to="b" fromLane="{i}" toLane="{j}"/>' for i, j in connections
    )
    (tmp_path / "n.con.xml").write_text(f"<connections>{links}</connections>")
    net = tmp_path / "n.net.xml"
    args = ["-n", "n.nod.xml", "-e", "n.edg.xml", "-x", "n.con.xml", "-o", net.name]
    done = subprocess.run(
        [str(sumo_bin() / "netconvert"), *args, "--no-warnings", "true"],
        capture_output=True, text=True, check=False, cwd=tmp_path,
    )  # fmt: skip
    if done.returncode != 0:
        pytest.skip(f"netconvert failed: {done.stderr}")
    return net


def test_lanes_that_the_model_cannot_hold_are_refused(tmp_path):
    (tmp_path / "drop").mkdir()
    drop = _two_edge_net(tmp_path / "drop", (3, 3), [(0, 0), (2, 2)])
    with pytest.raises(ValueError, match="edge a: lane 1 ends between lanes that go on"):
        network_road(drop, "a")
    (tmp_path / "apart").mkdir()
    apart = _two_edge_net(tmp_path / "apart", (2, 3), [(0, 0), (1, 2)])
    with pytest.raises(ValueError, match="do not stay side by side onto edge b"):
        network_road(apart, "a")
    (tmp_path / "side").mkdir()
    side = _two_edge_net(tmp_path / "side", (3, 2), [(1, 0), (2, 1)])
    read = network_road(side, "a")  # a lane drop at the road's right side: a lane end
    assert read.lanes == ((0, 1, 2), (None, 0, 1)) and read.road.lane_ends[0].lane == 0


def test_a_lane_added_on_the_right_begins_where_its_edge_does(tmp_path):
    added = _two_edge_net(tmp_path, (2, 3), [(0, 1), (1, 2)])
    read = network_road(added, "a")
    assert read.lanes == ((None, 0, 1), (0, 1, 2)) and read.road.lanes == 3
    (start,) = read.road.lane_starts
    first = sumolib.net.readNet(str(added)).getLane("b_0").getShape()[0]  # past the junction
    assert start.lane == 0 and start.at == pytest.approx(first[0], abs=0.03)
    assert read.road.lane_ends == ()


def test_a_left_hand_network_numbers_its_lanes_from_the_right():
    # the bundled on-ramp's plain XML built with `netconvert ... --lefthand true`: SUMO
    # counts its lanes from the left there, the acceleration lane is SUMO's lane 0
    read = network_road(LEFTHAND, "merge")
    road, net = read.road, sumolib.net.readNet(str(LEFTHAND))
    assert read.edges == ("merge", "main_out") and road.lanes == 3
    assert read.lanes == ((2, 1, 0), (1, 0, None))  # road lane -> SUMO index, per edge
    merge = net.getEdge("merge").getLanes()
    assert [ln.getIndex() for ln in merge if not ln.getOutgoing()] == [0]
    (end,) = road.lane_ends  # the acceleration lane, the leftmost, ends
    assert end.lane == 2
    assert end.at == pytest.approx(road.line.project(np.asarray(merge[0].getShape()[-1])), abs=0.01)
    for k, edge in enumerate(read.edges):  # every lane centre on its SUMO lane's shape
        for lane, index in enumerate(read.lanes[k]):
            if index is None:
                continue
            points = _lane_points(net.getEdge(edge).getLanes()[index].getShape())
            s = road.line.project(points)
            centre = np.column_stack([s, np.full(len(s), road.lane_centre(lane)), 0 * s])
            world = road.to_world(centre)[:, :2]
            assert np.max(np.hypot(*(world - points).T)) < 0.03  # [m]
    right = network_road(NET, "merge")  # the same network in right-hand traffic
    assert right.lanes[0] == (0, 1, 2) and right.road.lane_ends[0].lane == 0


def _net_of_widths(tmp_path: Path, widths: dict[str, tuple[float, ...]]) -> Path:
    """A straight network of edges ``a`` then ``b``, lane ``i`` of edge ``e`` ``widths[e][i]``
    m wide, every lane connected straight on (netconvert; the test skips without it)."""
    from muacp.adapters.sumo import sumo_bin

    (tmp_path / "n.nod.xml").write_text(
        '<nodes><node id="p" x="0" y="0"/><node id="q" x="200" y="0"/>'
        '<node id="r" x="400" y="0"/></nodes>'
    )
    edges = ""
    for name, (start, end) in {"a": ("p", "q"), "b": ("q", "r")}.items():
        lanes = "".join(f'<lane index="{i}" width="{w}"/>' for i, w in enumerate(widths[name]))
        edges += f'<edge id="{name}" from="{start}" to="{end}" numLanes="3">{lanes}</edge>'
    (tmp_path / "n.edg.xml").write_text(f"<edges>{edges}</edges>")
    links = "".join(f'<connection from="a" to="b" fromLane="{i}" toLane="{i}"/>' for i in range(3))
    (tmp_path / "n.con.xml").write_text(f"<connections>{links}</connections>")
    net = tmp_path / "n.net.xml"
    args = ["-n", "n.nod.xml", "-e", "n.edg.xml", "-x", "n.con.xml", "-o", net.name]
    done = subprocess.run(
        [str(sumo_bin() / "netconvert"), *args, "--no-warnings", "true"],
        capture_output=True, text=True, check=False, cwd=tmp_path,
    )  # fmt: skip
    if done.returncode != 0:
        pytest.skip(f"netconvert failed: {done.stderr}")
    return net


def test_lanes_of_their_own_widths_keep_them_and_lie_on_the_networks_lanes(tmp_path):
    widths = (3.0, 3.5, 4.0)
    net = _net_of_widths(tmp_path, {"a": widths, "b": widths})
    read = network_road(net, "a")
    road, sumo = read.road, sumolib.net.readNet(str(net))
    assert road.lane_widths == pytest.approx(widths)
    assert "read as 3.00/3.50/4.00 m" in read.description()
    for k, edge in enumerate(read.edges):
        for lane, index in enumerate(read.lanes[k]):
            points = _lane_points(sumo.getEdge(edge).getLanes()[index].getShape())
            s = road.line.project(points)
            centre = np.column_stack([s, np.full(len(s), road.lane_centre(lane)), 0 * s])
            assert np.max(np.hypot(*(road.to_world(centre)[:, :2] - points).T)) < 0.03  # [m]


def test_a_lane_whose_width_varies_along_the_road_is_refused(tmp_path):
    (tmp_path / "mean").mkdir()
    mean = _net_of_widths(tmp_path / "mean", {"a": (3.0, 3.5, 4.0), "b": (3.0, 3.7, 4.0)})
    assert network_road(mean, "a").road.lane_widths == pytest.approx((3.0, 3.6, 4.0))
    (tmp_path / "wide").mkdir()
    wide = _net_of_widths(tmp_path / "wide", {"a": (3.0, 3.5, 4.0), "b": (3.0, 4.5, 4.0)})
    with pytest.raises(ValueError, match=r"^edge a: lane 1 from 3.50 to 4.50 m wide along"):
        network_road(wide, "a")
