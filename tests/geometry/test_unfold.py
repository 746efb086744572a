"""Fold repair (skinmixer.geometry.unfold)."""

import numpy as np
from shapes import quad_grid

from skinmixer.geometry.unfold import unfold


def _worst(P, F):
    n = np.cross(P[F[:, 1]] - P[F[:, 0]], P[F[:, 2]] - P[F[:, 0]])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    return np.degrees(np.arccos(np.clip(n @ n.T, -1, 1))).max()


def test_unfold_smooths_a_fold_over_and_moves_only_free_vertices():
    V, F = quad_grid(4)
    V[12] = [3.6, 2.0, 0.3]                   # the centre pulled beyond its neighbour at (3, 2)
    free = np.zeros(len(V), dtype=bool)
    free[12] = True
    assert _worst(V, F) > 120
    out = unfold(V, F, free)
    assert _worst(out, F) < 120
    assert np.array_equal(out[~free], V[~free])


def test_unfold_mirrors_a_seam_face_folded_back_over_the_preserved_one():
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0.2, 0.2, 0.01]], dtype=float)
    F = np.array([[0, 1, 2], [2, 1, 3]])           # the junction face lies folded over the first
    free = np.array([False, False, False, True])
    assert _worst(V, F) > 170
    out = unfold(V, F, free)
    assert _worst(out, F) < 30 and np.array_equal(out[:3], V[:3])
