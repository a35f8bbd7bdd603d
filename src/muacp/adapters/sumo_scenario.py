"""A scenario on a SUMO network (extra ``muacp[sumo]``): the files of its ``sumo`` block
resolved, the road read from the network (:mod:`muacp.adapters.sumo_road`) put in place of
the scenario's, and a scenario written from a network (``muacp import sumo``).

Relative files are taken from the scenario file's folder; a ``sumocfg`` without ``net``
brings its ``net-file``. Both files and the fleet's starts are checked before anything
runs: every refusal is one line naming the field.
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from muacp.adapters.sumo_road import network_road
from muacp.config import Scenario, VehicleSpec
from muacp.models.network import SumoNetwork
from muacp.models.road import Road


def same_road(a: Road, b: Road, tolerance: float = 0.1) -> bool:
    """``a`` and ``b`` are one road: lanes, starts, ends and widths alike, reference lines within
    ``tolerance`` [m] of each other every metre along ``b``'s."""
    if a.lanes != b.lanes or a.oncoming_lanes != b.oncoming_lanes or a.line is None:
        return False
    if b.line is None:
        return False
    if any(abs(a.width_of(k) - b.width_of(k)) > 1e-3 for k in range(a.lanes)):
        return False
    for marks_a, marks_b in ((a.lane_ends, b.lane_ends), (a.lane_starts, b.lane_starts)):
        ends_a = sorted((e.lane, e.at) for e in marks_a)
        ends_b = sorted((e.lane, e.at) for e in marks_b)
        if [e[0] for e in ends_a] != [e[0] for e in ends_b]:
            return False
        if any(abs(x[1] - y[1]) > 1.0 for x, y in zip(ends_a, ends_b, strict=True)):
            return False
    s = np.linspace(0.0, b.line.length, max(2, math.ceil(b.line.length) + 1))
    return bool(np.max(np.hypot(*(a.line.point(s) - b.line.point(s)).T)) <= tolerance)


def _file(value: str, base: Path | None, field: str) -> str:
    """``value`` as an absolute path (relative to ``base``), which must be a file."""
    path = Path(value).expanduser()
    if not path.is_absolute() and base is not None:
        path = base / path
    if not path.is_file():
        raise ValueError(f"{field}: no file {value!r}" + (f" (in {base})" if base else ""))
    return str(path.resolve())


def config_files(sumocfg: str) -> tuple[str | None, tuple[str, ...]]:
    """The network and route files a SUMO configuration names (absolute paths).

    :raises ValueError: a file that is not a SUMO configuration
    """
    try:
        root = ET.parse(sumocfg).getroot()
    except (ET.ParseError, OSError) as exc:
        raise ValueError(f"sumo.sumocfg: not a readable SUMO configuration ({exc})") from None
    base = Path(sumocfg).parent

    def value(tag: str) -> list[str]:
        node = root.find(f"./input/{tag}")
        text = "" if node is None else node.get("value", "")
        return [str((base / v).resolve()) for v in text.replace(",", " ").split()]

    nets = value("net-file")
    return (nets[0] if nets else None), tuple(value("route-files"))


def resolved_files(scenario: Any, base: Path | None) -> Any:
    """``scenario.sumo`` with every file made absolute (relative ones taken from ``base``,
    the scenario file's folder) and the network read from ``sumocfg`` when not given.

    :raises ValueError: a file that does not exist, a configuration without a network
    """
    sumo = scenario.sumo
    cfg = None if sumo.sumocfg is None else _file(sumo.sumocfg, base, "sumo.sumocfg")
    net = None if sumo.net is None else _file(sumo.net, base, "sumo.net")
    if net is None and cfg is not None:
        net = config_files(cfg)[0]
        if net is None or not Path(net).is_file():
            raise ValueError(f"sumo.sumocfg: {Path(cfg).name} names no network (net-file)")
    routes = tuple(_file(r, base, f"sumo.routes[{k}]") for k, r in enumerate(sumo.routes))
    return replace(sumo, net=net, sumocfg=cfg, routes=routes)


def scenario_on_network(scenario: Any, base: Path | None = None) -> Any:
    """``scenario`` on the road of its ``sumo`` network (:func:`network_road`): the road
    replaced by the network's, the files absolute (:func:`resolved_files`); the scenario
    itself when it names no network.

    :raises ValueError: one line naming the file, edge, junction or vehicle
    """
    if not scenario.sumo.active:
        return scenario
    sumo = resolved_files(scenario, base)
    network = network_road(sumo.net, sumo.edge)
    for k, v in enumerate(scenario.vehicles):
        if not 0.0 <= v.x < network.length:
            raise ValueError(
                f"vehicles[{k}].x: {v.x:g} m is not on the road read from edge {sumo.edge} "
                f"(0 to {network.length:.0f} m)"
            )
    try:
        return replace(scenario, road=network.road, sumo=sumo)
    except ValueError as exc:
        raise ValueError(f"sumo.edge {sumo.edge}: {exc}") from None


def check_reach(scenario: Any, length: float) -> None:
    """Refuse an episode in which a fleet vehicle could drive past the end of a network's
    road ``length`` [m] long (SUMO has no road there to put it on).

    :raises ValueError: naming ``steps``
    """
    drive = scenario.limits.v_max * scenario.steps * scenario.dt
    reach = max(v.x for v in scenario.vehicles) + drive
    if reach > length:
        raise ValueError(
            f"steps: at up to {scenario.limits.v_max:g} m/s for {scenario.steps} steps the "
            f"fleet may reach {reach:.0f} m, past the end of the road read from edge "
            f"{scenario.sumo.edge} ({length:.0f} m); start it nearer or shorten the episode"
        )


FLEET_SPEED = 15.0
"""Start speed of the fleet :func:`scenario_from_network` places [m/s]."""
FLEET_GAP = 15.5
"""Distance between the starts of consecutive vehicles it places [m]."""


def scenario_from_network(
    path: Path | str, edge: str, fleet: int = 3, net_name: str | None = None
) -> Any:
    """A scenario on the road of edge ``edge`` of the SUMO network ``path``
    (:func:`network_road`): its ``sumo`` block names the network (as ``net_name``, default
    the absolute path), and a fleet of ``fleet`` vehicles starts near the edge's start at
    :data:`FLEET_SPEED`: the LV in the rightmost lane that never ends, the FVs
    :data:`FLEET_GAP` apart behind it, across the lanes there from the start (lanes that go
    on first).

    :raises ValueError: one line naming the file, edge or junction, or ``--fleet``
    """
    if not 1 <= fleet <= 50:
        raise ValueError(f"--fleet: must be in [1, 50], got {fleet}")
    network = network_road(path, edge)
    road = network.road
    lead_x = 10.0 + FLEET_GAP * (fleet - 1)
    there = [i for i in range(road.lanes) if road.start_of(i) is None]  # at the edge's start
    on = [i for i in there if road.end_of(i) is None]
    ending = [i for i in there if (road.end_of(i) or 0.0) > lead_x + 100.0]
    lanes = on + [i for i in ending if i not in on]
    vehicles = [VehicleSpec(id="lv", role="LV", lane=on[0], x=lead_x, v=FLEET_SPEED)]
    for k in range(1, fleet):
        lane = lanes[k % len(lanes)]
        x = lead_x - FLEET_GAP * k
        vehicles.append(VehicleSpec(id=f"fv{k}", role="FV", lane=lane, x=x, v=FLEET_SPEED))
    if fleet == 1:  # a lone LV has no gap to measure: a second vehicle ahead, in its lane
        vehicles.append(VehicleSpec(id="fv1", role="FV", lane=on[0], x=10.0, v=FLEET_SPEED))
    stem = Path(path).name.split(".")[0]
    name = re.sub(r"[^0-9a-zA-Z]+", "_", stem).strip("_").lower() or "network"
    sumo = SumoNetwork(net=net_name or str(Path(path).resolve()), edge=edge)
    return Scenario(
        name=name if name[:1].isalpha() else f"net_{name}",
        vehicles=tuple(vehicles),
        road=road,
        steps=200,
        description=f"imported from SUMO network {Path(path).name}: {network.description()}",
        sumo=sumo,
    )
