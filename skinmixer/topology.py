"""Mesh connectivity helpers over (V, 3) positions and (F, 3) triangles.

Character meshes split vertices along UV and normal seams; topology questions
(components, open borders) are asked after welding vertices that share a position.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components


def weld_by_position(positions: np.ndarray) -> np.ndarray:
    """(V,) int64 canonical index per vertex: vertices with identical positions share one."""
    _, first, inverse = np.unique(positions, axis=0, return_index=True, return_inverse=True)
    return first[inverse.reshape(-1)].astype(np.int64)


def edge_counts(triangles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Undirected edges (E, 2), sorted, and how many triangles use each (E,)."""
    e = np.sort(triangles[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    edges, counts = np.unique(e, axis=0, return_counts=True)
    return edges, counts


def face_components(triangles: np.ndarray, n_vertices: int) -> np.ndarray:
    """(F,) int64 component label per face (faces sharing a vertex are connected)."""
    f = triangles.shape[0]
    if f == 0:
        return np.zeros(0, dtype=np.int64)
    rows = np.repeat(np.arange(f), 3)
    g = sp.coo_matrix((np.ones(3 * f), (rows, triangles.ravel())), shape=(f, n_vertices)).tocsr()
    _, labels = connected_components(g @ g.T, directed=False)
    return labels.astype(np.int64)


def boundary_loops(triangles: np.ndarray, n_vertices: int) -> int:
    """Number of open-border loops: connected sets of edges used by exactly one triangle."""
    edges, counts = edge_counts(triangles)
    border = edges[counts == 1]
    if border.size == 0:
        return 0
    used, inv = np.unique(border, return_inverse=True)
    inv = inv.reshape(-1, 2)
    g = sp.coo_matrix((np.ones(len(inv)), (inv[:, 0], inv[:, 1])), shape=(used.size, used.size))
    n, _ = connected_components(g, directed=False)
    return int(n)
