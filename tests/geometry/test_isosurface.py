"""Marching cubes of a grid field (skinmixer.geometry.isosurface)."""

import numpy as np
from shapes import sphere

from skinmixer.geometry.edges import edge_counts


def test_isosurface_of_a_sphere_is_closed_welded_and_outward():
    V, F = sphere()
    _, counts = edge_counts(F)
    assert (counts == 2).all()                       # closed and welded: no duplicate vertices
    assert len(np.unique(V, axis=0)) == len(V)
    vol = np.einsum("ij,ij->i", V[F[:, 0]], np.cross(V[F[:, 1]], V[F[:, 2]])).sum() / 6
    assert abs(vol - 4 / 3 * np.pi) < 0.1            # positive volume: outward
