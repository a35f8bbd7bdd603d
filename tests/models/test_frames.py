"""The driving frame: one float or one state gives bit for bit what an array of them gives."""

from __future__ import annotations

import numpy as np

from muacp.models.frames import to_global, to_local, wrap_angle


def test_wrap_angle_of_a_float_equals_the_array_formula():
    rng = np.random.default_rng(3)
    phi = np.concatenate(
        [rng.normal(0.0, 10.0, 5000), [0.0, -0.0, np.pi, -np.pi, 3 * np.pi, -3 * np.pi, 2 * np.pi]]
    )
    want = (phi + np.pi) % (2 * np.pi) - np.pi
    got = np.array([wrap_angle(float(p)) for p in phi])
    assert np.array_equal(got, want)
    assert np.array_equal(np.signbit(got), np.signbit(want))
    assert isinstance(wrap_angle(1.0), np.float64)
    assert np.array_equal(wrap_angle(phi), want)


def test_one_state_goes_to_the_driving_frame_as_a_batch_does():
    rng = np.random.default_rng(4)
    states = np.column_stack(
        [
            rng.uniform(-50, 50, 200),
            rng.uniform(-8, 8, 200),
            rng.normal(0, 4, 200),
            rng.uniform(0, 30, 200),
        ]
    )
    for direction in (1, -1):
        batch = to_local(states, direction)
        one = np.array([to_local(s, direction) for s in states])
        assert np.array_equal(one, batch)
        assert np.allclose(to_global(batch, direction)[:, :2], states[:, :2])
