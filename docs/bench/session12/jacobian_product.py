"""The plane rows' Jacobian of the fast path (``sqp.FastMPC._plane_rows``), as it was built
before session 12 (broadcast sums) and as it is now (one batched product), for K = 40
(neighbour, step) pairs at N = 30: the largest difference and the time a call [us].

    python docs/bench/session12/jacobian_product.py
"""

from __future__ import annotations

import timeit

import numpy as np

K, N = 40, 30
rng = np.random.default_rng(0)
nx, ny = rng.normal(size=(K, 1)), rng.normal(size=(K, 1))
dphi, sk = rng.normal(size=(K, 4)), rng.normal(size=(K, 4, 2 * N))


def before() -> np.ndarray:
    return (nx * sk[:, 0] + ny * sk[:, 1])[:, None] + dphi[:, :, None] * sk[:, None, 2]


def now() -> np.ndarray:
    coef = np.empty((K, 4, 3))
    coef[..., 0], coef[..., 1], coef[..., 2] = nx, ny, dphi
    return coef @ sk[:, :3]


print(f"largest difference {np.abs(before() - now()).max():.1e}")
for fn in (before, now, before, now):
    best = min(timeit.repeat(fn, number=2000, repeat=5)) / 2000
    print(f"{fn.__name__:6s} {best * 1e6:6.1f} us")
