"""OBCA dual constraints, eq. (14), against Shapely distances."""

from __future__ import annotations

import numpy as np
import pytest

from muacp.models.footprint import polygon
from muacp.planning.obca import dual_guess, obca_terms

HALF = np.array([2.25, 0.9])


def _dual_distance(ego, nb, gamma, mu):
    margin, ex, ey, norm = obca_terms(ego, HALF, nb, HALF, gamma, mu)
    return -margin, ex, ey, norm


def test_dual_guess_is_feasible_and_a_lower_bound(rng):
    ego = np.column_stack(
        [rng.uniform(-5, 5, 40), rng.uniform(-3, 3, 40), rng.uniform(-0.5, 0.5, 40)]
    )
    nb = np.column_stack(
        [rng.uniform(-15, 15, 40), rng.uniform(-8, 8, 40), rng.uniform(-3, 3, 40)]
    )[None]
    gamma, mu = dual_guess(ego, HALF, nb, HALF[None])
    for s in range(40):
        g, m = gamma[s, 0], mu[s, 0]
        dist, ex, ey, norm = _dual_distance(ego[s], nb[0, s], g, m)
        true = polygon(*ego[s], 4.5, 1.8).distance(polygon(*nb[0, s], 4.5, 1.8))
        assert np.all(g >= 0) and np.all(m >= 0)
        assert ex == pytest.approx(0.0, abs=1e-12) and ey == pytest.approx(0.0, abs=1e-12)
        assert norm == pytest.approx(1.0)
        assert dist <= true + 1e-9


def test_dual_guess_is_exact_for_parallel_boxes():
    ego = np.array([[0.0, 0.0, 0.0]])
    for nb_pose, expected in (((10.0, 0.0, 0.0), 10.0 - 4.5), ((1.0, 3.7, 0.0), 3.7 - 1.8)):
        nb = np.array([[nb_pose]])
        gamma, mu = dual_guess(ego, HALF, nb, HALF[None])
        dist, *_ = _dual_distance(ego[0], nb[0, 0], gamma[0, 0], mu[0, 0])
        assert dist == pytest.approx(expected)
        assert polygon(0, 0, 0, 4.5, 1.8).distance(polygon(*nb_pose, 4.5, 1.8)) == (
            pytest.approx(expected)
        )


def test_weak_duality_for_any_feasible_duals(rng):
    """Any duals meeting eq. (14b-d) certify a gap no larger than the true distance."""
    ego, nb = np.array([0.0, 0.0, 0.3]), np.array([7.0, 2.0, -0.4])
    true = polygon(*ego, 4.5, 1.8).distance(polygon(*nb, 4.5, 1.8))
    for _ in range(200):
        direction = rng.normal(size=2)
        direction /= np.linalg.norm(direction) * rng.uniform(1.0, 3.0)
        c, s = np.cos(nb[2]), np.sin(nb[2])
        local = np.array(
            [c * direction[0] + s * direction[1], -s * direction[0] + c * direction[1]]
        )
        mu = np.concatenate([np.maximum(local, 0), np.maximum(-local, 0)])
        c, s = np.cos(ego[2]), np.sin(ego[2])
        local = -np.array(
            [c * direction[0] + s * direction[1], -s * direction[0] + c * direction[1]]
        )
        gamma = np.concatenate([np.maximum(local, 0), np.maximum(-local, 0)])
        dist, ex, ey, norm = _dual_distance(ego, nb, gamma, mu)
        assert norm <= 1.0 + 1e-12 and abs(ex) < 1e-12 and abs(ey) < 1e-12
        assert dist <= true + 1e-9
