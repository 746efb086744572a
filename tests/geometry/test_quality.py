"""Corner angles, dihedral angles and fold-overs (skinmixer.geometry.quality)."""

import numpy as np
from shapes import quad_grid

from skinmixer.geometry.edges import face_pairs
from skinmixer.geometry.quality import dihedral_angles, folded_edges, min_angles


def test_min_angles_of_known_triangles():
    eq = np.array([[[0, 0, 0], [1, 0, 0], [0.5, np.sqrt(3) / 2, 0]]])
    right = np.array([[[0, 0, 0], [1, 0, 0], [0, 1, 0]]], float)
    assert np.allclose(min_angles(np.concatenate([eq, right])), [60, 45])


def test_flat_grid_has_no_dihedral_and_a_fold_is_counted():
    V, F = quad_grid(2)
    fa, fb = face_pairs(V, F)
    assert np.allclose(dihedral_angles(V, F, fa, fb), 0, atol=1e-6)
    assert folded_edges(V, F, np.ones(len(F), dtype=bool)) == 0
    V2 = V.copy()
    V2[4] = [2.5, 1.0, 0.2]                    # the centre vertex pulled past its neighbour
    assert folded_edges(V2, F, np.ones(len(F), dtype=bool)) > 0
    assert folded_edges(V2, F, np.zeros(len(F), dtype=bool)) == 0     # only edges touching the faces asked
