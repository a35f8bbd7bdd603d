"""The separating planes of the fast path (:mod:`muacp.planning.sqp`), in closed form.

For a fixed plane, eq. (14)'s full-shape constraint is linear in the ego's corners: with the
unit normal ``n_jk`` from neighbour ``j`` towards the ego at step ``k`` and the neighbour's
support ``h_jk = max_{p in P_j} n_jk . p``, every ego corner ``c_i`` must satisfy
``n_jk . (p_k + R(phi_k) c_i) >= h_jk + d_jk``. This module builds, once per MPC spec, the
CasADi functions that give ``(n_jk, h_jk)`` for every (neighbour, step) pair: the
separating-axis test, and the direction between the two boxes' closest points, which proves
their true distance. :func:`muacp.planning.obca.separating_planes` is the NumPy reference.
"""

from __future__ import annotations

import casadi as ca

from muacp.planning.compiled import compiled
from muacp.planning.problem import MPCSpec

CORNER_SIGNS = ((1.0, 1.0), (1.0, -1.0), (-1.0, -1.0), (-1.0, 1.0))
"""Corners of a box as signs of its half length and half width."""


def _signed(value):
    """``+1`` where ``value >= 0``, else ``-1`` (CasADi's ``sign`` is 0 at 0)."""
    return ca.if_else(value >= 0, 1.0, -1.0)


def _best(candidates: list[tuple], better) -> tuple:
    """The candidate tuple that wins the pairwise test ``better(new, old)``, scanned in
    order (the first of equals wins)."""
    best = candidates[0]
    for cand in candidates[1:]:
        wins = better(cand, best)
        best = tuple(ca.if_else(wins, n, o) for n, o in zip(cand, best, strict=True))
    return best


def pair_function(exact: bool = True) -> ca.Function:
    """The separating plane of one (ego, neighbour) pair: ``(ego pose, neighbour pose,
    neighbour half extents, ego half extents) -> (unit normal from the neighbour towards the
    ego, the neighbour's support max_{q in nb} n . q)``; the same for every spec, so that a build
    serves every spec with the same pair count (:func:`plane_function`).

    The separating-axis test in closed form: along an edge normal ``a`` of either box the
    gap is ``|a . (p_ego - p_nb)|`` less both boxes' extents along ``a``; of the four edge
    normals the one with the largest gap (:func:`muacp.planning.obca.separating_axes`).
    With ``exact``, boxes that are apart take instead the direction between their two
    closest points, the plane that proves the true distance, so the fixed-plane
    constraint is no more conservative than the geometry: the closest points of two
    disjoint rectangles are a corner of one and the nearest point of the other, found by
    clamping the corner into the other box's frame (8 candidates).
    :func:`muacp.planning.obca.separating_planes` is the NumPy reference (corner-to-edge
    search)."""
    ego = ca.SX.sym("ego", 3)
    nb = ca.SX.sym("nb", 3)
    nb_half = ca.SX.sym("nb_half", 2)
    ego_half = ca.SX.sym("ego_half", 2)
    el, ew = ego_half[0], ego_half[1]
    bl, bw = nb_half[0], nb_half[1]
    ce, se = ca.cos(ego[2]), ca.sin(ego[2])
    cb, sb = ca.cos(nb[2]), ca.sin(nb[2])
    dx, dy = ego[0] - nb[0], ego[1] - nb[1]
    cos_d, sin_d = ca.fabs(ce * cb + se * sb), ca.fabs(se * cb - ce * sb)
    along = (  # (projection of the offset, axis x, axis y, own half extent, other's extent)
        (ce * dx + se * dy, ce, se, el, bl * cos_d + bw * sin_d),
        (-se * dx + ce * dy, -se, ce, ew, bl * sin_d + bw * cos_d),
        (cb * dx + sb * dy, cb, sb, bl, el * cos_d + ew * sin_d),
        (-sb * dx + cb * dy, -sb, cb, bw, el * sin_d + ew * cos_d),
    )
    sat = [
        (ca.fabs(p) - own - other, _signed(p) * ax, _signed(p) * ay)
        for p, ax, ay, own, other in along
    ]
    gap, nx, ny = _best(sat, lambda new, old: new[0] > old[0])
    if exact:
        near = []  # (squared distance, offset x, offset y), offset from the neighbour
        for (ox, oy, c, s), (qc, qs), (ha, hb), (qa, qb), sign in (
            ((dx, dy, ce, se), (cb, sb), (el, ew), (bl, bw), 1.0),  # ego corners, nb box
            ((-dx, -dy, cb, sb), (ce, se), (bl, bw), (el, ew), -1.0),  # nb corners, ego box
        ):
            for a, b in CORNER_SIGNS:
                wx = ox + c * a * ha - s * b * hb  # corner relative to the other box
                wy = oy + s * a * ha + c * b * hb
                lx, ly = qc * wx + qs * wy, -qs * wx + qc * wy  # in the other box's frame
                rx = lx - ca.fmin(ca.fmax(lx, -qa), qa)
                ry = ly - ca.fmin(ca.fmax(ly, -qb), qb)
                near.append(
                    (rx * rx + ry * ry, sign * (qc * rx - qs * ry), sign * (qs * rx + qc * ry))
                )
        d2, ox, oy = _best(near, lambda new, old: new[0] < old[0])
        dist = ca.sqrt(d2 + 1e-18)
        apart = ca.logic_and(gap > 1e-6, d2 > 1e-18)
        nx, ny = ca.if_else(apart, ox / dist, nx), ca.if_else(apart, oy / dist, ny)
    support = (
        nx * nb[0] + ny * nb[1] + bl * ca.fabs(nx * cb + ny * sb) + bw * ca.fabs(ny * cb - nx * sb)
    )
    return ca.Function(
        "muacp_plane" if exact else "muacp_axis",
        [ego, nb, nb_half, ego_half],
        [ca.vertcat(nx, ny), support],
    )


def plane_function(spec: MPCSpec, exact: bool = True) -> ca.Function:
    """The separating plane of every (neighbour, step) pair of ``spec``: inputs the ego
    poses ``(3, M N)``, the neighbour poses ``(3, M N)`` and half extents ``(2, M N)``
    (columns ``j N + k``) and the ego's half extents ``(2,)``; outputs the unit normals
    ``(2, M N)`` and supports ``(1, M N)``: :func:`pair_function` mapped over the ``M N``
    pairs, compiled where a C compiler is at hand (one build per pair count)."""
    pairs = spec.slots * spec.horizon
    name = f"{'fast_plane' if exact else 'fast_axis'}_{pairs}"  # one symbol per library
    return compiled(pair_function(exact).map(name, "serial", pairs, [3], []))
