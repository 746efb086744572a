"""Edges of a triangle mesh, and welding by position.

Character meshes split vertices along UV and normal seams; topology questions (borders,
components, the faces across an edge) are asked after :func:`weld_by_position`.
"""

from __future__ import annotations

import numpy as np


def face_edges(F: np.ndarray, sort: bool = False) -> np.ndarray:
    """(3F, 2) the edges (0, 1), (1, 2), (2, 0) of every face, face by face.

    With ``sort`` each row is (min, max): the undirected edge.
    """
    e = np.asarray(F)[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    return np.sort(e, axis=1) if sort else e


def edge_counts(F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Undirected edges (E, 2), sorted, and how many triangles use each (E,)."""
    edges, counts = np.unique(face_edges(F, sort=True), axis=0, return_counts=True)
    return edges, counts


def weld_by_position(V: np.ndarray) -> np.ndarray:
    """(V,) int64 canonical index per vertex: vertices with identical positions share the
    index of the first of them."""
    _, first, inverse = np.unique(V, axis=0, return_index=True, return_inverse=True)
    return first[inverse.reshape(-1)].astype(np.int64)


def face_pairs(V: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(E,), (E,) the two faces on each edge used by exactly two faces, after welding
    vertices by position (UV-seam copies of a vertex are one); non-manifold fans are left out."""
    e = face_edges(weld_by_position(V)[F], sort=True)
    f = np.repeat(np.arange(len(F)), 3)
    order = np.lexsort((e[:, 1], e[:, 0]))
    e, f = e[order], f[order]
    same = (e[1:] == e[:-1]).all(axis=1)
    two = same & ~np.r_[same[1:], False] & ~np.r_[False, same[:-1]]
    return f[:-1][two], f[1:][two]


def edge_faces(F: np.ndarray) -> dict[tuple[int, int], list[int]]:
    """{(a, b) with a < b: [faces using the edge]}, faces in increasing order.

    A plain dict, for the remesher's local edits, which change it one edge at a time.
    """
    ef: dict[tuple[int, int], list[int]] = {}
    for fi, (a, b, c) in enumerate(np.asarray(F).tolist()):
        for u, v in ((a, b), (b, c), (c, a)):
            ef.setdefault((u, v) if u < v else (v, u), []).append(fi)
    return ef


def mean_edge_length(V: np.ndarray, F: np.ndarray) -> float:
    """Mean length of the faces' edges (each interior edge counted twice), 0 without faces."""
    e = face_edges(F)
    return float(np.linalg.norm(V[e[:, 0]] - V[e[:, 1]], axis=1).mean()) if len(F) else 0.0
