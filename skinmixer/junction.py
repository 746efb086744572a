"""The junction: isosurface of the blended field, trimmed and stitched to the preserved borders.

No solver, no hole (see shared/reference/junction-notes.md):

1. :func:`isosurface` - marching cubes of the blended field;
2. :func:`trim` - cut the isosurface along a level set of its distance to the preserved
   faces (splitting triangles on it), so it ends in clean loops a fixed ~1.5 voxels away;
3. :func:`pair_loops` - match every preserved cut loop L with the nearest trimmed loop C;
4. :func:`loft` - join each pair with a triangle strip chosen by dynamic programming
   (least total area), which always closes; L's vertices are the preserved vertices
   themselves, shared, not duplicated;
5. :func:`fan` - a loop left without a partner is capped by a fan (counted in the report).
"""

from __future__ import annotations

import igl
import numpy as np
from scipy.spatial import cKDTree

from .topology import border_loops, face_components


def isosurface(values: np.ndarray, points: np.ndarray, dims: tuple[int, int, int]) -> tuple[np.ndarray, np.ndarray]:
    """Zero set of a grid field (negative inside) as an outward-oriented triangle mesh."""
    V, F, _ = igl.marching_cubes(values, points, dims[0], dims[1], dims[2], 0.0)
    if len(F) == 0:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
    # Merge the duplicate vertices marching cubes emits on shared cube edges.
    key = np.round(V / max(np.abs(V).max(), 1e-12) * 2**40).astype(np.int64)
    _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    V = V[first]
    F = inverse.reshape(-1)[F]
    F = F[(F[:, 0] != F[:, 1]) & (F[:, 1] != F[:, 2]) & (F[:, 0] != F[:, 2])]
    used, F = np.unique(F, return_inverse=True)
    return V[used], F.reshape(-1, 3)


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


def resample(points: np.ndarray, step: float) -> np.ndarray:
    """Points along a closed polyline every ``step`` (at least its vertices' count / 4)."""
    closed = np.vstack([points, points[:1]])
    seg = np.linalg.norm(np.diff(closed, axis=0), axis=1)
    total = seg.sum()
    n = max(int(np.ceil(total / max(step, 1e-12))), max(len(points) // 4, 3))
    s = np.concatenate([[0], np.cumsum(seg)])
    u = np.linspace(0, total, n, endpoint=False)
    return np.stack([np.interp(u, s, closed[:, k]) for k in range(3)], axis=1)


def loop_distance(a: np.ndarray, b: np.ndarray) -> float:
    """Symmetric mean nearest distance between two resampled loops."""
    return 0.5 * (cKDTree(b).query(a)[0].mean() + cKDTree(a).query(b)[0].mean())


def pair_loops(L: list[np.ndarray], C: list[np.ndarray], step: float, max_distance: float):
    """Match preserved loops L (point arrays) with junction loops C, greedily one to one by
    increasing distance up to ``max_distance``. Returns pairs (l, c) and the unpaired of each."""
    rl = [resample(x, step) for x in L]
    rc = [resample(x, step) for x in C]
    cands = sorted((loop_distance(a, b), i, j) for i, a in enumerate(rl) for j, b in enumerate(rc))
    used_l, used_c, pairs = set(), set(), []
    for d, i, j in cands:
        if d > max_distance:
            break
        if i in used_l or j in used_c:
            continue
        used_l.add(i)
        used_c.add(j)
        pairs.append((i, j))
    return pairs, [i for i in range(len(L)) if i not in used_l], [j for j in range(len(C)) if j not in used_c]


def _area(a, b, c):
    return 0.5 * np.linalg.norm(np.cross(b - a, c - a))


def loft(L: np.ndarray, C: np.ndarray, PL: np.ndarray, PC: np.ndarray) -> np.ndarray:
    """Triangle strip between two closed loops of opposite direction, least total area.

    Parameters
    ----------
    L, C : (n,), (m,) vertex ids, each in its own surface's winding order
    PL, PC : (n, 3), (m, 3) their positions

    Returns
    -------
    (n + m, 3) triangles using each L and C edge once, reversed, so that the strip is
    oriented consistently with both surfaces.
    """
    n, m = len(L), len(C)
    j0 = int(cKDTree(PC).query(PL[0])[1])
    cw = [(j0 - k) % m for k in range(m + 1)]          # C walked backwards
    INF = np.inf
    cost = np.full((n + 1, m + 1), INF)
    move = np.zeros((n + 1, m + 1), dtype=np.int8)
    cost[0, 0] = 0.0
    for i in range(n + 1):
        for k in range(m + 1):
            if i == 0 and k == 0:
                continue
            best, mv = INF, 0
            if i > 0 and cost[i - 1, k] < INF:
                c = cost[i - 1, k] + _area(PL[i % n], PL[i - 1], PC[cw[k]])
                if c < best:
                    best, mv = c, 1
            if k > 0 and cost[i, k - 1] < INF:
                c = cost[i, k - 1] + _area(PC[cw[k - 1]], PC[cw[k]], PL[i % n])
                if c < best:
                    best, mv = c, 2
            cost[i, k], move[i, k] = best, mv
    tris = []
    i, k = n, m
    while i > 0 or k > 0:
        if move[i, k] == 1:
            tris.append([L[i % n], L[i - 1], C[cw[k]]])
            i -= 1
        else:
            tris.append([C[cw[k - 1]], C[cw[k]], L[i % n]])
            k -= 1
    return np.array(tris[::-1], dtype=np.int64)


def fan(loop: np.ndarray, centre_id: int) -> np.ndarray:
    """Cap a border loop (in its surface's winding order) with triangles around one new vertex."""
    return np.stack([np.roll(loop, -1), loop, np.full(len(loop), centre_id)], axis=1)
