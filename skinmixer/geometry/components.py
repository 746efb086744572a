"""Connected pieces of a mesh: face components, and bodies of pieces that touch."""

from __future__ import annotations

from . import native
import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from .edges import weld_by_position


def face_components(triangles: np.ndarray, n_vertices: int) -> np.ndarray:
    """(F,) int64 component label per face (faces sharing a vertex are connected)."""
    f = triangles.shape[0]
    if f == 0:
        return np.zeros(0, dtype=np.int64)
    rows = np.repeat(np.arange(f), 3)
    g = sp.coo_matrix((np.ones(3 * f), (rows, triangles.ravel())), shape=(f, n_vertices)).tocsr()
    _, labels = connected_components(g @ g.T, directed=False)
    return labels.astype(np.int64)


def contact_bodies(positions: np.ndarray, triangles: np.ndarray, tol: float) -> np.ndarray:
    """(F,) int body label per face: mesh components (after welding) merged where one's
    vertices come within ``tol`` of another's surface.

    A segmented character (mannequiny is 60 pieces) is one body made of pieces that touch;
    a part left floating beside it is a body of its own.
    """
    comp = face_components(weld_by_position(positions)[triangles], len(positions))
    if not len(comp):
        return comp
    n = int(comp.max()) + 1
    parent = np.arange(n)

    def root(a):
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    corners = positions[triangles]                               # (F, 3, 3)
    lo = np.full((n, 3), np.inf)
    hi = np.full((n, 3), -np.inf)
    np.minimum.at(lo, comp, corners.min(axis=1))
    np.maximum.at(hi, comp, corners.max(axis=1))
    for c in range(n):
        # Only pieces whose boxes come within tol can touch this one.
        near = ((lo <= hi[c] + tol) & (hi >= lo[c] - tol)).all(axis=1)
        near[c] = False
        if not near.any():
            continue
        others = near[comp]
        verts = np.unique(triangles[comp == c])
        d2, idx, _ = native.point_mesh_squared_distance(positions[verts], positions, triangles[others])
        for o in np.unique(comp[others][idx[d2 <= tol * tol]]):
            parent[root(c)] = root(int(o))
    return np.array([root(c) for c in range(n)])[comp]
