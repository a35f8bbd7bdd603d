"""SUMO's road and frames for a muacp scenario (optional extra ``muacp[sumo]``).

**Frames**, the one place where SUMO's and muacp's conventions meet. SUMO gives a vehicle's
position as the middle of its front bumper and its angle in degrees, clockwise from north
(``+y``); muacp's state ``[x, y, phi, v]`` has the centre of the body (the footprint of
eq. 5 is centred on ``(x, y)``) and the heading in radians, counter-clockwise from ``+x``.
With body length ``L``:

* ``x_f = x + (L/2) cos phi``, ``y_f = y + (L/2) sin phi``, ``angle = (90 - deg(phi)) mod 360``
  (:func:`muacp_to_sumo`);
* ``phi = rad(90 - angle)`` taken within ``pi`` of a reference heading (0 for ``+x``, ``pi``
  for the oncoming carriageway, so headings stay continuous with muacp's ground truth),
  ``x = x_f - (L/2) cos phi``, ``y = y_f - (L/2) sin phi`` (:func:`sumo_to_muacp`).

The network is generated in muacp's own axes (no translation): ``netgenerate --grid`` with
two junctions makes one straight edge ``A0B0`` along ``+x`` and its reverse ``B0A0``; the
junction line is put on muacp's centre line ``y = n_f w`` (``n_f`` lanes towards ``+x``), and
SUMO lays each edge's lanes to the right of it, so ``A0B0``'s lane ``i`` is muacp's lane ``i``
and ``B0A0``'s lane ``i`` is muacp's lane ``lanes - 1 - i``. A one-way road loses ``B0A0``; a
two-way road with unequal sides gets ``B0A0``'s lane count patched by ``netconvert``. The two
directions are separate edges, so SUMO never changes lanes across the solid centre line.
"""

from __future__ import annotations

import math
import subprocess
from pathlib import Path

from muacp.models.frames import wrap_angle
from muacp.models.road import Road

FORWARD_EDGE = "A0B0"
"""netgenerate's edge along ``+x`` (junction ``A0`` to ``B0``)."""
ONCOMING_EDGE = "B0A0"
"""netgenerate's reverse edge, along ``-x``."""


def sumo_angle(phi: float) -> float:
    """SUMO's angle [deg], clockwise from north, of muacp heading ``phi`` [rad]."""
    return (90.0 - math.degrees(phi)) % 360.0


def muacp_heading(angle: float, reference: float = 0.0) -> float:
    """muacp heading [rad] of SUMO angle ``angle`` [deg], within
    ``[reference - pi, reference + pi)``."""
    return float(wrap_angle(math.radians(90.0 - angle) - reference)) + reference


def muacp_to_sumo(x: float, y: float, phi: float, length: float) -> tuple[float, float, float]:
    """SUMO's ``(x_front, y_front, angle)`` [m, m, deg] of a muacp pose (centre ``x, y``
    [m], heading ``phi`` [rad]) of a body ``length`` [m] long."""
    half = 0.5 * length
    return x + half * math.cos(phi), y + half * math.sin(phi), sumo_angle(phi)


def sumo_to_muacp(
    x_front: float, y_front: float, angle: float, length: float, reference: float = 0.0
) -> tuple[float, float, float]:
    """muacp's centre and heading ``(x, y, phi)`` [m, m, rad] of SUMO's front bumper
    ``(x_front, y_front)`` [m] and ``angle`` [deg] (``reference``: see :func:`muacp_heading`)."""
    phi = muacp_heading(angle, reference)
    half = 0.5 * length
    return x_front - half * math.cos(phi), y_front - half * math.sin(phi), phi


def sumo_lane(road: Road, lane: int) -> tuple[str, int]:
    """The SUMO edge and lane index of muacp ``lane``."""
    road.check_lane(lane)
    if road.direction(lane) > 0:
        return FORWARD_EDGE, lane
    return ONCOMING_EDGE, road.lanes - 1 - lane


def muacp_lane(road: Road, edge: str, index: int) -> int:
    """The muacp lane of SUMO lane ``index`` of ``edge`` (inverse of :func:`sumo_lane`)."""
    if edge == FORWARD_EDGE:
        return index
    if edge == ONCOMING_EDGE:
        return road.lanes - 1 - index
    raise ValueError(f"edge: not an edge of the generated road, got {edge!r}")


def netgenerate_args(
    road: Road, x_start: float, x_end: float, speed: float, output: Path
) -> list[str]:
    """``netgenerate`` options (binary left out) for ``road`` from ``x_start`` to ``x_end``
    [m] with speed limit ``speed`` [m/s], written to ``output``."""
    if not x_end > x_start:
        raise ValueError(f"x_end: must be above x_start ({x_start}), got {x_end}")
    if not road.uniform:
        raise ValueError(
            "road.lane_widths: the generated SUMO road has lanes of one width (road.lane_width)"
        )
    forward = road.lanes - road.oncoming_lanes
    args = [
        "--grid",
        "--grid.x-number", "2",
        "--grid.y-number", "1",
        "--grid.x-length", f"{x_end - x_start:.3f}",
        "--default.lanenumber", str(max(forward, road.oncoming_lanes)),
        "--default.lanewidth", f"{road.lane_width}",
        "--default.speed", f"{speed}",
        "--no-turnarounds", "true",
        "--no-internal-links", "true",
        "--offset.disable-normalization", "true",
        "--precision", "6",
        "--offset.x", f"{x_start:.3f}",
        "--offset.y", f"{forward * road.lane_width}",
        "--output-file", str(output),
    ]  # fmt: skip
    if not road.two_way:
        args += ["--remove-edges.explicit", ONCOMING_EDGE]
    return args


def write_network(
    road: Road, x_start: float, x_end: float, speed: float, folder: Path, binaries: Path
) -> Path:
    """Generate ``folder/road.net.xml`` for ``road`` (see :func:`netgenerate_args`) with the
    ``netgenerate`` (and, for a two-way road with unequal sides, ``netconvert``) found in
    ``binaries``.

    :raises RuntimeError: a SUMO tool failed (its message included)
    """
    net = Path(folder) / "road.net.xml"
    _tool(binaries / "netgenerate", netgenerate_args(road, x_start, x_end, speed, net))
    forward = road.lanes - road.oncoming_lanes
    if road.two_way and forward != road.oncoming_lanes:
        narrow, lanes = (
            (ONCOMING_EDGE, road.oncoming_lanes)
            if forward > road.oncoming_lanes
            else (FORWARD_EDGE, forward)
        )
        patch = Path(folder) / "lanes.edg.xml"
        patch.write_text(f'<edges>\n    <edge id="{narrow}" numLanes="{lanes}"/>\n</edges>\n')
        args = ["--sumo-net-file", str(net), "--edge-files", str(patch), "--output-file", str(net)]
        _tool(binaries / "netconvert", [*args, "--no-internal-links", "true", "--precision", "6"])
    return net


def _tool(binary: Path, args: list[str]) -> None:
    """Run a SUMO command-line tool quietly."""
    done = subprocess.run(
        [str(binary), *args, "--no-warnings", "true"], capture_output=True, text=True, check=False
    )
    if done.returncode != 0:
        raise RuntimeError(f"{binary.name} failed: {(done.stderr or done.stdout).strip()}")
