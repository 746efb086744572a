"""Cutting a mesh along a level set, and keeping the components near some points."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from .components import face_components
from .loops import border_loops


def trim(V: np.ndarray, F: np.ndarray, f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Keep the part of a mesh where the scalar ``f`` (per vertex) is positive, cutting on f = 0.

    Triangles crossing the zero set are split at the interpolated crossings (shared by
    neighbouring triangles), so the cut is a clean, manifold polyline.
    """
    f = np.where(np.abs(f) < 1e-12, 1e-12, f)     # no vertex exactly on the cut
    pos = f[F] > 0
    n_pos = pos.sum(axis=1)
    keep = F[n_pos == 3]
    cross = F[(n_pos == 1) | (n_pos == 2)]
    new_pts: list[np.ndarray] = []
    edge_vertex: dict[tuple[int, int], int] = {}

    def crossing(a, b):
        key = (a, b) if a < b else (b, a)
        if key not in edge_vertex:
            t = f[a] / (f[a] - f[b])
            new_pts.append(V[a] + t * (V[b] - V[a]))
            edge_vertex[key] = len(V) + len(new_pts) - 1
        return edge_vertex[key]

    out = [keep]
    tris = []
    for tri in cross.tolist():
        s = [f[v] > 0 for v in tri]
        # Rotate so that the odd one out is first, keeping the winding.
        for r in range(3):
            if s[r] != s[(r + 1) % 3] and s[r] != s[(r + 2) % 3]:
                break
        a, b, c = tri[r], tri[(r + 1) % 3], tri[(r + 2) % 3]
        ab, ac = crossing(a, b), crossing(a, c)
        if s[r]:           # a inside the kept side alone
            tris.append([a, ab, ac])
        else:              # b and c kept
            tris += [[ab, b, c], [ab, c, ac]]
    if tris:
        out.append(np.array(tris, dtype=np.int64))
    V2 = np.vstack([V] + ([np.array(new_pts)] if new_pts else []))
    F2 = np.vstack(out) if out else np.zeros((0, 3), dtype=np.int64)
    used, F2 = np.unique(F2, return_inverse=True)
    return V2[used], F2.reshape(-1, 3)


def keep_near(V: np.ndarray, F: np.ndarray, anchors: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Drop the components of a mesh whose border never comes within ``radius`` of ``anchors``."""
    if len(F) == 0 or len(anchors) == 0:
        return V, F[:0]
    comp = face_components(F, len(V))
    tree = cKDTree(anchors)
    keep = np.zeros(len(F), dtype=bool)
    loops = border_loops(F)
    near_verts = set()
    for loop in loops:
        if tree.query(V[loop])[0].min() <= radius:
            near_verts.update(loop.tolist())
    for c in np.unique(comp):
        faces = comp == c
        if near_verts.intersection(np.unique(F[faces]).tolist()):
            keep |= faces
    used, F2 = np.unique(F[keep], return_inverse=True)
    return V[used], F2.reshape(-1, 3)
