"""Triangle pairing into quads (skinmixer.geometry.quads)."""

import numpy as np
from shapes import quad_grid

from skinmixer.geometry.quads import pair_quads


def test_pair_quads_pairs_a_triangulated_grid():
    V, F = quad_grid(4)
    pairs = pair_quads(V, F)
    assert len(pairs) == 16
    assert len({f for p in pairs for f in p}) == 32           # each triangle in one pair


def test_skewed_pairs_are_refused():
    V = np.array([[0, 0, 0], [1, 0, 0], [5, 0.2, 0], [0.5, 1, 0]], float)
    F = np.array([[0, 1, 3], [1, 2, 3]])                      # a long sliver beside a good triangle
    assert pair_quads(V, F, max_corner_deviation=30) == []
