"""A level set of a per-vertex scalar on a triangle mesh, and the distance to it along the mesh.

The fusion's seam band (paper section 6, narrowed: issue 14) is measured from the
presence = 1/2 line of each input; game meshes blend weights over whole body regions, so
the line, not the set of fuzzy faces, is where the cut is.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

from .edges import face_edges, unique_ids, unique_pairs


def _edges(F: np.ndarray) -> np.ndarray:
    return unique_pairs(face_edges(F, sort=True))


def isoline_points(V: np.ndarray, F: np.ndarray, f: np.ndarray, level: float = 0.5) -> np.ndarray:
    """(k, 3) points where the linear interpolation of ``f`` (n,) along the edges of ``F``
    (m, 3) crosses ``level``, plus the vertices exactly at it."""
    # Only the faces with corners on both sides hold crossing edges (the same edges in the
    # same order as over the whole mesh, at a fraction of the cost on a dense one).
    fF = f[F]
    e = _edges(F[(fF > level).any(axis=1) & (fF < level).any(axis=1)])
    a, b = f[e[:, 0]] - level, f[e[:, 1]] - level
    cross = a * b < 0
    t = a[cross] / (a[cross] - b[cross])
    pts = V[e[cross, 0]] + t[:, None] * (V[e[cross, 1]] - V[e[cross, 0]])
    on = unique_ids(F[f[F] == level])
    return np.vstack([pts, V[on]])


def vertex_edge_length(V: np.ndarray, F: np.ndarray, edges: np.ndarray | None = None,
                       at: np.ndarray | None = None) -> np.ndarray:
    """(n,) mean length of the edges at each vertex of ``F`` (0 where none); ``edges``: the
    unique edges of F when already known; ``at`` (k,): only these vertices are asked (the
    others come out 0), and only the faces around them are read."""
    if at is not None and edges is None:
        mark = np.zeros(len(V), dtype=bool)
        mark[at] = True
        F = F[mark[F].any(axis=1)]
    e = _edges(F) if edges is None else edges
    length = np.linalg.norm(V[e[:, 0]] - V[e[:, 1]], axis=1)
    n = len(V)
    total = np.bincount(e.ravel(), weights=np.repeat(length, 2), minlength=n)
    count = np.bincount(e.ravel(), minlength=n)
    return np.where(count > 0, total / np.maximum(count, 1), 0.0)


def isoline_distance(V: np.ndarray, F: np.ndarray, f: np.ndarray, level: float = 0.5,
                     limit: float = np.inf, edges: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Distance from every vertex to the ``level`` line of ``f`` (n,), along the edges of
    ``F`` (m, 3): Dijkstra from the crossing points, each entering the graph at its edge's
    two ends with the part of the edge between.

    Returns
    -------
    (n,) distance, ``inf`` beyond ``limit`` and where the line is not reachable (a piece
    that never crosses the level); (n,) int the vertex where each one's shortest path
    enters the graph (an end of a crossing edge; the vertex itself where unreached).
    ``edges``: the unique edges of F when already known.
    """
    n = len(V)
    e = _edges(F) if edges is None else edges
    length = np.linalg.norm(V[e[:, 0]] - V[e[:, 1]], axis=1)
    a, b = f[e[:, 0]] - level, f[e[:, 1]] - level
    cross = a * b < 0
    t = a[cross] / (a[cross] - b[cross])
    # A super-source (node n) linked to both ends of every crossing edge and to the vertices
    # exactly on the level; csgraph drops explicit zeros, so those links get a tiny length.
    on = unique_ids(F)[f[unique_ids(F)] == level]
    tiny = 1e-12 * (length.max() if len(length) else 1.0)
    src = np.concatenate([e[cross, 0], e[cross, 1], on])
    w = np.maximum(np.concatenate([t * length[cross], (1 - t) * length[cross], np.zeros(len(on))]), tiny)
    if not len(src):
        return np.full(n, np.inf), np.arange(n)
    # Duplicate entries would be summed by the sparse constructor: the mesh edges are unique
    # already (both directions of each), only the super-source's links can repeat (a vertex
    # at the end of two crossing edges); keep the shortest of those.
    order = np.lexsort((w, src))
    src, w = src[order], w[order]
    first = np.r_[True, src[1:] != src[:-1]]
    rows = np.concatenate([e[:, 0], e[:, 1], np.full(int(first.sum()), n)])
    cols = np.concatenate([e[:, 1], e[:, 0], src[first]])
    data = np.concatenate([np.maximum(length, tiny), np.maximum(length, tiny), w[first]])
    G = sp.csr_matrix((data, (rows, cols)), shape=(n + 1, n + 1))
    d, pred = dijkstra(G, directed=True, indices=n, limit=limit, return_predecessors=True)
    pred = pred[:n]
    entry = np.where((pred < 0) | (pred == n), np.arange(n), pred)
    while True:                        # pointer jumping: log(path length) passes
        nxt = entry[entry]
        if (nxt == entry).all():
            return d[:n], entry
        entry = nxt
