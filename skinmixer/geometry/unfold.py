"""Fold repair: junction faces folded back over their neighbours are smoothed away."""

from __future__ import annotations

import numpy as np

from .edges import face_edges, face_pairs
from .normals import face_normals
from .vec3 import cross3, norm3


def unfold(V: np.ndarray, F: np.ndarray, free: np.ndarray, max_dihedral: float = 120.0,
           iterations: int = 20) -> np.ndarray:
    """Smooth away fold-overs: while two faces sharing an edge bend by more than
    ``max_dihedral`` degrees (a junction face folded back over its neighbour), mirror a
    seam face's free vertex to the far side of the seam edge, and move the free vertices of
    the faces and their one-ring halfway to the mean of their neighbours.

    Parameters
    ----------
    V : (n, 3); F : (m, 3) the whole mesh (edges are matched after welding by position)
    free : (n,) bool vertices that may move (junction vertices; preserved ones never do)

    Returns
    -------
    (n, 3) positions.
    """
    # Only the faces near the free vertices can take part (issue 17: the whole mesh is
    # passed, the junction is a small part of it): every face across an edge from a face
    # at a free vertex has its corners in the box of those faces' corners. The same faces,
    # in the same order, so the same result.
    touch = free[F].any(axis=1)
    if not touch.any():
        return np.array(V, dtype=np.float64, copy=True)
    corners = V[F[touch]].reshape(-1, 3)
    inbox = ((V >= corners.min(axis=0)) & (V <= corners.max(axis=0))).all(axis=1)
    near = inbox[F].any(axis=1)
    if not near.all():
        used = np.zeros(len(V), dtype=bool)
        used[F[near]] = True
        verts = np.nonzero(used)[0]
        local = np.cumsum(used) - 1
        out = np.array(V, dtype=np.float64, copy=True)
        out[verts] = unfold(V[verts], local[F[near]], free[verts], max_dihedral, iterations)
        return out
    V = V.copy()
    fa, fb = face_pairs(V, F)
    touches = free[F[fa]].any(axis=1) | free[F[fb]].any(axis=1)
    fa, fb = fa[touches], fb[touches]
    if not len(fa):
        return V
    und = face_edges(F)
    und = np.vstack([und, und[:, ::-1]])
    deg = np.bincount(und[:, 0], minlength=len(V))[:, None]
    limit = np.cos(np.radians(max_dihedral))
    for _ in range(iterations):
        n = face_normals(V, F)
        bad = (n[fa] * n[fb]).sum(axis=1) < limit
        if not bad.any():
            break
        # A junction face folded back over the preserved face across a seam edge: mirror
        # its one free vertex to the far side of the edge, where the surface continues.
        mirrored = np.zeros(len(V), dtype=bool)
        for x, y in zip(fa[bad], fb[bad]):
            fx, fy = free[F[x]].sum(), free[F[y]].sum()
            if {int(fx), int(fy)} != {0, 1}:
                continue
            kept, jf = (x, y) if fx == 0 else (y, x)
            v = F[jf][free[F[jf]]][0]
            a, b = V[F[jf][~free[F[jf]]]]
            u = cross3(n[kept], b - a)
            u /= max(norm3(u), 1e-30)
            c = V[F[kept]].mean(axis=0)
            if ((V[v] - a) @ u) * ((c - a) @ u) > 0 and not mirrored[v]:
                V[v] = V[v] - 2 * ((V[v] - a) @ u) * u
                mirrored[v] = True
        move = np.zeros(len(V), dtype=bool)
        move[F[fa[bad]].ravel()] = True
        move[F[fb[bad]].ravel()] = True
        # With their one-ring: a fold held by unmoving neighbours only oscillates.
        move[und[move[und[:, 0]], 1]] = True
        move &= free & ~mirrored
        if not move.any() and not mirrored.any():
            break
        mean = np.zeros_like(V)
        np.add.at(mean, und[:, 0], V[und[:, 1]])
        mean /= np.maximum(deg, 1)
        V[move] += 0.5 * (mean[move] - V[move])
    return V
