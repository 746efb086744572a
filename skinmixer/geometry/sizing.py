"""A sizing field that grades between the edge lengths of a patch's border loops."""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from .edges import edge_counts, unique_ids


def border_edge_lengths(V: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Border edges (E, 2) of the triangles F, their vertices (B,) and the mean length of
    the border edges at each of those vertices (B,)."""
    edges, counts = edge_counts(F)
    border = edges[counts == 1]
    length = np.linalg.norm(V[border[:, 0]] - V[border[:, 1]], axis=1)
    verts = unique_ids(border)
    acc = np.zeros(len(V))
    cnt = np.zeros(len(V))
    np.add.at(acc, border.ravel(), np.repeat(length, 2))
    np.add.at(cnt, border.ravel(), 1)
    return border, verts, acc[verts] / np.maximum(cnt[verts], 1)


def border_sizing(V: np.ndarray, F: np.ndarray, default: float, floor: float, softening: float):
    """The local edge length of the border of the patch F (k, 3) as a function of position.

    Every border loop carries the length of its edges near each point; the loops are
    blended by inverse squared distance, softened by ``softening`` (one weight per loop,
    not per vertex, or a finely tessellated loop would outvote a coarse one), so the target
    grades from one side's resolution to the other's; never under ``floor``. With no
    border, ``default`` everywhere.

    Returns
    -------
    f(points (q, 3)) -> (q,) lengths
    """
    border, bverts, blen = border_edge_lengths(V, F)
    if not len(bverts):
        return lambda q: np.full(len(q), default)
    idx = {v: k for k, v in enumerate(bverts)}
    a = np.array([idx[v] for v in border[:, 0]])
    b = np.array([idx[v] for v in border[:, 1]])
    _, label = connected_components(coo_matrix((np.ones(len(a)), (a, b)), shape=(len(bverts),) * 2), directed=False)
    loops = [(cKDTree(V[bverts[label == c]]), blen[label == c]) for c in np.unique(label)]

    def f(q):
        num = np.zeros(len(q))
        den = np.zeros(len(q))
        for tree, lengths in loops:
            d, i = tree.query(q)
            w = 1.0 / (d ** 2 + softening ** 2)
            num += w * lengths[i]
            den += w
        return np.clip(num / den, floor, None)
    return f
