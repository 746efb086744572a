"""Vertex clustering: a coarse proxy of a triangle mesh made of its own vertices."""

from __future__ import annotations

import numpy as np

from .edges import unique_ids


def cluster_vertices(V: np.ndarray, F: np.ndarray, cell: float) -> np.ndarray:
    """(k, 3) the triangles F (m, 3) with their vertices clustered on a grid of ``cell``: each
    cell's lowest-index vertex stands for all of it; collapsed and repeated triangles dropped.
    A coarse proxy of a surface whose vertices are the surface's own (they pose as it does),
    for winding numbers against it at a few hundred faces instead of thousands."""
    if not len(F):
        return F
    used = unique_ids(F)
    cells = np.floor((V[used] - V[used].min(axis=0)) / cell).astype(np.int64)
    # One int64 key per cell, in the rows' lexicographic order (a 1-D unique: 10x faster
    # than over rows; the same first occurrences and inverse).
    n = cells.max(axis=0) + 1
    key = (cells[:, 0] * n[1] + cells[:, 1]) * n[2] + cells[:, 2]
    _, first, inv = np.unique(key, return_index=True, return_inverse=True)
    rep = np.zeros(len(V), dtype=np.int64)
    rep[used] = used[first][inv.ravel()]
    G = rep[F]
    keep = (G[:, 0] != G[:, 1]) & (G[:, 1] != G[:, 2]) & (G[:, 0] != G[:, 2])
    G = G[keep]
    _, uniq = np.unique(np.sort(G, axis=1), axis=0, return_index=True)
    return G[np.sort(uniq)]
