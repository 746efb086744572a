"""Barycentric coordinates (skinmixer.geometry.barycentric)."""

import numpy as np

from skinmixer.geometry.barycentric import barycentric


def test_barycentric_reproduces_points_and_clamps():
    rng = np.random.default_rng(0)
    a, b, c = rng.normal(size=(3, 50, 3))
    w = rng.dirichlet([1, 1, 1], 50)
    p = w[:, :1] * a + w[:, 1:2] * b + w[:, 2:] * c
    assert np.allclose(barycentric(p, a, b, c), w)
    out = barycentric(a + 2 * (b - a), a, b, c)                # beyond corner b: clamped onto it
    assert np.allclose(out, [0, 1, 0])
    z = np.zeros((1, 3))
    assert np.allclose(barycentric(z, z, z, z), [[1, 0, 0]])   # degenerate: finite, first corner
