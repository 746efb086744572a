"""Vertex clustering (skinmixer.geometry.cluster)."""

import numpy as np
from shapes import sphere

from skinmixer.geometry.cluster import cluster_vertices


def test_cluster_keys_cells_as_rows_would():
    """The proxy's clusters by one int64 key per cell are the clusters by rows of cells."""
    V, F = sphere(0.05)
    cell = 0.3
    got = cluster_vertices(V, F, cell)
    used = np.unique(F)
    key = np.floor((V[used] - V[used].min(axis=0)) / cell).astype(np.int64)
    _, first, inv = np.unique(key, axis=0, return_index=True, return_inverse=True)
    rep = np.zeros(len(V), dtype=np.int64)
    rep[used] = used[first][inv.ravel()]
    G = rep[F]
    G = G[(G[:, 0] != G[:, 1]) & (G[:, 1] != G[:, 2]) & (G[:, 0] != G[:, 2])]
    _, uniq = np.unique(np.sort(G, axis=1), axis=0, return_index=True)
    assert len(got) > 20 and np.array_equal(got, G[np.sort(uniq)])
