"""Connected pieces of a mesh: face components, and bodies of pieces that touch."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from .edges import unique_ids, weld_by_position

SUNK_SAMPLE = 256    # vertices of a body tried for lying inside another
SUNK_BODIES = 64     # bodies beyond this many are not tried (a cloud of separate pieces)


def face_components(triangles: np.ndarray, n_vertices: int) -> np.ndarray:
    """(F,) int64 component label per face (faces sharing a vertex are connected)."""
    f = triangles.shape[0]
    if f == 0:
        return np.zeros(0, dtype=np.int64)
    # Components of the vertex graph (two edges per face: O(F), not the faces x faces
    # product), read at each face's first corner, numbered by their first face.
    t = np.asarray(triangles, dtype=np.int64)
    rows, cols = np.concatenate([t[:, 0], t[:, 0]]), np.concatenate([t[:, 1], t[:, 2]])
    g = sp.coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n_vertices, n_vertices)).tocsr()
    _, vertex_label = connected_components(g, directed=False)
    labels = vertex_label[t[:, 0]]
    _, first = np.unique(labels, return_index=True)
    rank = np.empty(int(labels.max()) + 1, dtype=np.int64)
    rank[labels[np.sort(first)]] = np.arange(len(first))
    return rank[labels]


def contact_bodies(positions: np.ndarray, triangles: np.ndarray, tol: float) -> np.ndarray:
    """(F,) int body label per face: mesh components (after welding) merged where one's
    vertices come within ``tol`` of another's surface.

    A segmented character (mannequiny is 60 pieces) is one body made of pieces that touch,
    or that start inside another (:func:`_merge_sunk`); a part left floating beside it is a
    body of its own.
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
    fmin, fmax = corners.min(axis=1), corners.max(axis=1)          # (F, 3) each face's box
    del corners
    order = np.argsort(comp, kind="stable")                     # faces grouped by piece
    start = np.searchsorted(comp[order], np.arange(n + 1))
    lo = np.minimum.reduceat(fmin[order], start[:-1])           # (n, 3) each piece's box
    hi = np.maximum.reduceat(fmax[order], start[:-1])
    # Faces sorted by their boxes' lower corner along each axis: the faces that can reach a
    # box are a slab of one of these orders (a face spans at most ``extent`` along the
    # axis), so no query scans every face of a dense mesh.
    by_axis = [np.argsort(fmin[:, a], kind="stable") for a in range(3)]
    lows = [fmin[by_axis[a], a] for a in range(3)]
    extent = (fmax - fmin).max(axis=0)
    for c in range(n):
        # Only pieces whose boxes come within tol can touch this one; of those, only the
        # faces whose boxes come within tol of this piece's box, and only this piece's
        # vertices within tol of those faces' box: the same contacts, far fewer distances
        # on a dense mesh.
        near = ((lo <= hi[c] + tol) & (hi >= lo[c] - tol)).all(axis=1)
        # Pieces already in this one's body need no test: a contact would join nothing new.
        here = root(c)
        near &= np.array([root(o) != here for o in range(n)])
        if not near.any():
            continue
        span = [(np.searchsorted(lows[a], lo[c, a] - tol - extent[a], side="left"),
                 np.searchsorted(lows[a], hi[c, a] + tol, side="right")) for a in range(3)]
        a = int(np.argmin([j - i for i, j in span]))
        faces = by_axis[a][span[a][0]:span[a][1]]
        faces = faces[near[comp[faces]]]
        faces = np.sort(faces[(fmin[faces] <= hi[c] + tol).all(axis=1) & (fmax[faces] >= lo[c] - tol).all(axis=1)])
        if not len(faces):
            continue
        p = positions[unique_ids(triangles[order[start[c]:start[c + 1]]])]
        box_lo, box_hi = fmin[faces].min(axis=0) - tol, fmax[faces].max(axis=0) + tol
        p = p[((p >= box_lo) & (p <= box_hi)).all(axis=1)]
        if not len(p):
            continue
        d2, idx, _ = _native().point_mesh_squared_distance(p, positions, triangles[faces])
        for o in np.unique(comp[faces][idx[d2 <= tol * tol]]):
            parent[root(c)] = root(int(o))
    _merge_sunk(positions, triangles, comp, parent, root)
    return np.array([root(c) for c in range(n)])[comp]


def _merge_sunk(positions: np.ndarray, triangles: np.ndarray, comp: np.ndarray, parent: np.ndarray, root) -> None:
    """Join a body that starts inside another (a wasp's wing with its root sunk in a chest:
    none of its vertices near the chest's surface, some of them inside its volume) to it:
    it is attached, not floating. Up to ``SUNK_SAMPLE`` vertices of each body are tried by
    winding number (> 1/2) against the faces of the rest, then of each other body."""
    label = np.array([root(c) for c in range(len(parent))])[comp]          # (F,) body per face
    bodies = unique_ids(label)
    if not 1 < len(bodies) <= SUNK_BODIES:
        return
    wn = _native().fast_winding_number
    for b in bodies:
        mine = label == b
        v = unique_ids(triangles[mine])
        p = positions[v[::-(-len(v) // SUNK_SAMPLE)]]
        if not (wn(positions, triangles[~mine], p) > 0.5).any():
            continue
        for o in bodies:
            if o != b and root(int(o)) != root(int(b)) and (wn(positions, triangles[label == o], p) > 0.5).any():
                parent[root(int(b))] = root(int(o))


def _native():
    """libigl, imported when first needed: ``skinmixer info`` counts components without it."""
    from . import native
    return native
