"""Footprint polytopes, eq. (3)-(5), against Shapely."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from shapely.geometry import Point

from muacp.models.footprint import corners, polygon, polytope


@pytest.mark.parametrize("pose", [(0.0, 0.0, 0.0), (10.0, -3.0, 0.7), (-5.0, 2.0, -2.5)])
def test_polytope_contains_same_points_as_shapely(pose, rng):
    x, y, phi = pose
    a_mat, b = polytope(x, y, phi, 4.5, 1.8)
    poly = polygon(x, y, phi, 4.5, 1.8)
    pts = rng.uniform([x - 4, y - 4], [x + 4, y + 4], size=(400, 2))
    inside_poly = np.all(pts @ a_mat.T <= b[None] + 1e-12, axis=1)
    inside_shapely = np.array([poly.contains(Point(p)) for p in pts])
    assert inside_poly.any() and (~inside_poly).any()
    assert np.array_equal(inside_poly, inside_shapely)


def test_corners_lie_on_two_faces():
    a_mat, b = polytope(1.0, 2.0, 0.3, 4.5, 1.8)
    for c in corners(1.0, 2.0, 0.3, 4.5, 1.8):
        slack = b - a_mat @ c
        assert np.sum(np.isclose(slack, 0.0, atol=1e-9)) == 2
        assert np.all(slack >= -1e-9)


def test_area_and_rows_orthonormal():
    a_mat, _ = polytope(0.0, 0.0, 1.1, 4.5, 1.8)
    assert polygon(0.0, 0.0, 1.1, 4.5, 1.8).area == pytest.approx(4.5 * 1.8)
    assert np.linalg.norm(a_mat, axis=1) == pytest.approx(np.ones(4))


def test_casadi_polytope_matches_numpy():
    x, y, phi = ca.SX.sym("x"), ca.SX.sym("y"), ca.SX.sym("phi")
    a_sym, b_sym = polytope(x, y, phi, 4.5, 1.8)
    f = ca.Function("f", [x, y, phi], [a_sym, b_sym])
    a_num, b_num = polytope(3.0, -1.0, 0.4, 4.5, 1.8)
    a_ca, b_ca = f(3.0, -1.0, 0.4)
    assert np.asarray(a_ca) == pytest.approx(a_num)
    assert np.asarray(b_ca).ravel() == pytest.approx(b_num)
