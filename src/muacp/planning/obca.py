"""Full-shape collision avoidance in dual form (OBCA), eq. (13)-(14).

For two rectangles ``P_k = {p : A_k p <= b_k}`` and ``P_j = {p : A_j p <= b_j}`` the
distance of eq. (13) satisfies, for any ``gamma, mu >= 0`` with ``A_k^T gamma + s = 0``,
``A_j^T mu - s = 0`` and ``||s|| <= 1``:

    dist(P_k, P_j) >= -b_k^T gamma - b_j^T mu,

so the constraint ``b_k^T gamma + b_j^T mu <= -d`` (eq. 14a) guarantees a gap of at
least ``d``. With ``A = [RO^T; -RO^T]`` (eq. 4), ``A^T lam = RO (lam_{1:2} - lam_{3:4})``
and ``b^T lam = h^T lam + (A^T lam)^T p``: the expressions below use that form and
work on NumPy values (for checks) and CasADi symbols (in the MPC).

:func:`dual_guess` gives feasible duals in closed form from the separating-axis test, used
to start the MPC's dual variables.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from muacp.models.backend import ops
from muacp.models.footprint import corners_of


def _rotate(phi: Any, w0: Any, w1: Any) -> tuple[Any, Any]:
    m = ops(phi, w0, w1)
    c, s = m.cos(phi), m.sin(phi)
    return c * w0 - s * w1, s * w0 + c * w1


def obca_terms(
    ego_pose: Any, ego_half: Any, nb_pose: Any, nb_half: Any, gamma: Any, mu: Any
) -> tuple[Any, Any, Any, Any]:
    """The three parts of eq. (14) for one pair at one step.

    :param ego_pose: ``(x, y, phi)`` of the ego
    :param ego_half: ``(l/2, w/2)`` of the ego [m]
    :param nb_pose: ``(x, y, phi)`` of the neighbour
    :param nb_half: ``(l/2, w/2)`` of the neighbour [m]
    :param gamma: the ego's four duals
    :param mu: the neighbour's four duals
    :return: ``(b_k^T gamma + b_j^T mu, (A_k^T gamma + A_j^T mu)_x, (...)_y, ||A_j^T mu||^2)``
    """
    gx, gy = _rotate(ego_pose[2], gamma[0] - gamma[2], gamma[1] - gamma[3])
    mx, my = _rotate(nb_pose[2], mu[0] - mu[2], mu[1] - mu[3])
    b_gamma = ego_half[0] * (gamma[0] + gamma[2]) + ego_half[1] * (gamma[1] + gamma[3])
    b_gamma = b_gamma + gx * ego_pose[0] + gy * ego_pose[1]
    b_mu = nb_half[0] * (mu[0] + mu[2]) + nb_half[1] * (mu[1] + mu[3])
    b_mu = b_mu + mx * nb_pose[0] + my * nb_pose[1]
    norm_sq = (mu[0] - mu[2]) ** 2 + (mu[1] - mu[3]) ** 2
    return b_gamma + b_mu, gx + mx, gy + my, norm_sq


def _support(poses: np.ndarray, half: np.ndarray, n: np.ndarray) -> np.ndarray:
    """``max_{p in box} n . p`` for boxes ``poses (..., 3)``, half sizes ``(..., 2)``."""
    c, s = np.cos(poses[..., 2]), np.sin(poses[..., 2])
    along = n[..., 0] * c + n[..., 1] * s
    across = -n[..., 0] * s + n[..., 1] * c
    centre = n[..., 0] * poses[..., 0] + n[..., 1] * poses[..., 1]
    return centre + half[..., 0] * np.abs(along) + half[..., 1] * np.abs(across)


def separating_axes(
    ego_poses: np.ndarray, ego_half: np.ndarray, nb_poses: np.ndarray, nb_half: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The best separating axis of every pair from the separating-axis test.

    Of the four edge normals of the two boxes (both signs), the one with the largest gap
    ``g = min_{p in ego} n . p - max_{q in nb} n . q``; a lower bound on the distance, equal
    to it when the closest features are an edge and a face (e.g. parallel boxes).

    :param ego_poses: ``(N, 3)`` ego poses
    :param ego_half: ``(2,)`` ego half length and width [m]
    :param nb_poses: ``(M, N, 3)`` neighbour poses
    :param nb_half: ``(M, 2)`` neighbour half sizes [m]
    :return: unit normals ``(M, N, 2)`` from the neighbour towards the ego, gaps ``(M, N)``
        and the neighbour's support ``max_{q in nb} n . q`` ``(M, N)``
    """
    ego = np.broadcast_to(ego_poses[None], nb_poses.shape)  # (M, N, 3)
    eh = np.broadcast_to(ego_half, nb_poses.shape[:2] + (2,))
    nh = np.broadcast_to(nb_half[:, None, :], nb_poses.shape[:2] + (2,))
    axes = []
    for phi in (ego[..., 2], nb_poses[..., 2]):
        c, s = np.cos(phi), np.sin(phi)
        axes += [np.stack([c, s], -1), np.stack([-s, c], -1)]
    cand = np.stack([v for a in axes for v in (a, -a)])  # (8, M, N, 2), neighbour -> ego
    support = _support(nb_poses[None], nh[None], cand)
    gap = -_support(ego[None], eh[None], -cand) - support
    best = np.argmax(gap, axis=0)[None]  # the first of equal gaps, as a strict > scan
    best_gap = np.take_along_axis(gap, best, 0)[0]
    best_support = np.take_along_axis(support, best, 0)[0]
    best_n = np.take_along_axis(cand, best[..., None], 0)[0]
    return best_n, best_gap, best_support


def dual_guess(
    ego_poses: np.ndarray, ego_half: np.ndarray, nb_poses: np.ndarray, nb_half: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Duals ``gamma, mu`` that satisfy eq. (14b-d), from the best separating axis.

    With the unit direction ``s`` of :func:`separating_axes` (from the neighbour towards
    the ego), ``-b_k^T gamma - b_j^T mu = g``, a lower bound on the true distance (equal for
    parallel boxes).

    :return: ``gamma, mu`` of shape ``(N, M, 4)``
    """
    best_n, _, _ = separating_axes(ego_poses, ego_half, nb_poses, nb_half)
    ego_phi = np.broadcast_to(ego_poses[None, :, 2], nb_poses.shape[:2])
    gamma = _split(-best_n, ego_phi)
    mu = _split(best_n, nb_poses[..., 2])
    return gamma.transpose(1, 0, 2), mu.transpose(1, 0, 2)


def _split(s: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """Non-negative ``lam`` with ``A^T lam = s`` for ``A = [RO^T; -RO^T]``."""
    c, si = np.cos(phi), np.sin(phi)
    local = np.stack([c * s[..., 0] + si * s[..., 1], -si * s[..., 0] + c * s[..., 1]], -1)
    return np.concatenate([np.maximum(local, 0.0), np.maximum(-local, 0.0)], -1)


def _corner_to_edges(points: np.ndarray, boxes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Squared distances ``(..., 4, 4)`` and offsets ``(..., 4, 4, 2)`` from every corner in
    ``points (..., 4, 2)`` to the closest point of every edge of ``boxes (..., 4, 2)``."""
    a = boxes[..., None, :, :]
    e = np.roll(boxes, -1, axis=-2)[..., None, :, :] - a
    p = points[..., :, None, :]
    t = np.clip(np.sum((p - a) * e, -1) / np.sum(e * e, -1), 0.0, 1.0)
    offset = p - (a + t[..., None] * e)
    return np.sum(offset * offset, -1), offset


def separating_planes(
    ego_poses: np.ndarray, ego_half: np.ndarray, nb_poses: np.ndarray, nb_half: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The plane that proves the distance of every pair: unit normals ``(M, N, 2)`` from the
    neighbour towards the ego and the neighbour's support ``max_{q in nb} n . q`` ``(M, N)``.

    Apart, the normal is the direction between the two closest points (a corner of one box
    and an edge of the other): then ``min_{p in ego} n . p - support`` is the exact distance.
    Touching or overlapping, it is the best separating axis (:func:`separating_axes`).
    """
    sat_n, sat_gap, _ = separating_axes(ego_poses, ego_half, nb_poses, nb_half)
    m, n = nb_poses.shape[:2]
    ego_half = np.asarray(ego_half, float)
    ego = corners_of(np.tile(ego_poses, (m, 1)), 2 * ego_half[0], 2 * ego_half[1]).reshape(
        m, n, 4, 2
    )
    sizes = 2 * np.repeat(np.asarray(nb_half, float), n, axis=0)  # pair j N + k
    nb = corners_of(nb_poses.reshape(-1, 3), sizes[:, 0], sizes[:, 1]).reshape(m, n, 4, 2)
    d_ego, off_ego = _corner_to_edges(ego, nb)  # ego corner minus neighbour edge point
    d_nb, off_nb = _corner_to_edges(nb, ego)  # neighbour corner minus ego edge point
    d2 = np.concatenate(
        [d_ego.reshape(*d_ego.shape[:2], 16), d_nb.reshape(*d_nb.shape[:2], 16)], -1
    )
    off = np.concatenate(
        [off_ego.reshape(*off_ego.shape[:2], 16, 2), -off_nb.reshape(*off_nb.shape[:2], 16, 2)], -2
    )
    best = np.argmin(d2, axis=-1)
    direction = np.take_along_axis(off, best[..., None, None], -2)[..., 0, :]
    dist = np.sqrt(np.take_along_axis(d2, best[..., None], -1)[..., 0])
    apart = (sat_gap > 1e-6) & (dist > 1e-9)
    normal = np.where(apart[..., None], direction / np.maximum(dist, 1e-12)[..., None], sat_n)
    support = _support(
        nb_poses, np.broadcast_to(np.asarray(nb_half)[:, None], nb_poses.shape[:2] + (2,)), normal
    )
    return normal, support
