"""The junction: isosurface of the blended field, trimmed and stitched to the preserved borders.

No solver, no hole (see shared/reference/junction-notes.md):

1. :func:`isosurface` - marching cubes of the blended field;
2. :func:`trim` - cut the isosurface along a level set of its distance to the preserved
   faces (splitting triangles on it), so it ends in clean loops a fixed ~1.5 voxels away;
3. :func:`pair_loops` - match every preserved cut loop L with the nearest trimmed loop C;
4. :func:`loft` - join each pair with a triangle strip chosen by dynamic programming
   (least total area), which always closes; L's vertices are the preserved vertices
   themselves, shared, not duplicated;
5. :func:`shadow` - a loop left without a partner opens a hole in the surface it faces
   (the receiver of an attach that the part only touches, or a junction piece that ended
   short of a thin part) and is lofted to that hole;
6. :func:`fan` - a loop left without any partner is capped by a fan (counted in the report).
"""

from __future__ import annotations

import igl
import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from .topology import border_loops, edge_counts, face_components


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


def face_normals(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """(F, 3) unit face normals (zero for degenerate faces)."""
    n = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)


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


def _areas(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Areas of triangles (a, b, c), broadcasting over leading axes."""
    return 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=-1)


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
    cw = np.array([(j0 - k) % m for k in range(m + 1)])          # C walked backwards
    # Every step's triangle area, computed at once: advancing on L (i-1 -> i) at C's k, or
    # on C (k-1 -> k) at L's i.
    Li = PL[np.arange(n + 1) % n]
    step_l = np.full((n + 1, m + 1), np.inf)
    step_l[1:] = _areas(Li[1:, None], PL[np.arange(n)][:, None], PC[cw][None, :])
    step_c = np.full((n + 1, m + 1), np.inf)
    step_c[:, 1:] = _areas(PC[cw[:-1]][None, :], PC[cw[1:]][None, :], Li[:, None])
    INF = np.inf
    cl = [[INF] * (m + 1) for _ in range(n + 1)]       # least area so far (plain lists: fast loop)
    move = [[0] * (m + 1) for _ in range(n + 1)]
    cl[0][0] = 0.0
    sl, sc = step_l.tolist(), step_c.tolist()
    for i in range(n + 1):
        row, prev = cl[i], cl[i - 1] if i else None
        for k in range(m + 1):
            # (0, m) and (n, 0) are (0, 0) again - the loops' first vertices - so a path
            # through them would use the strip's seam edge four times (a non-manifold edge).
            if (i == 0 and k in (0, m)) or (i == n and k == 0):
                continue
            best, mv = INF, 0
            if i > 0 and prev[k] < INF:
                c = prev[k] + sl[i][k]
                if c < best:
                    best, mv = c, 1
            if k > 0 and row[k - 1] < INF:
                c = row[k - 1] + sc[i][k]
                if c < best:
                    best, mv = c, 2
            row[k] = best
            move[i][k] = mv
    tris = []
    i, k = n, m
    while i > 0 or k > 0:
        if move[i][k] == 1:
            tris.append([L[i % n], L[i - 1], C[cw[k]]])
            i -= 1
        else:
            tris.append([C[cw[k - 1]], C[cw[k]], L[i % n]])
            k -= 1
    return np.array(tris[::-1], dtype=np.int64)


def _inside_polygon(q: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """(Q,) bool 2-D points q (Q, 2) inside the closed polygon poly (k, 2) (crossing number)."""
    a, b = poly, np.roll(poly, -1, axis=0)
    y = q[:, 1:2]
    crosses = (a[None, :, 1] > y) != (b[None, :, 1] > y)
    t = (y - a[None, :, 1]) / np.where(b[:, 1] == a[:, 1], 1e-30, b[:, 1] - a[:, 1])[None]
    x = a[None, :, 0] + t * (b[None, :, 0] - a[None, :, 0])
    return ((crosses & (q[:, 0:1] < x)).sum(axis=1) % 2) == 1


def _polygon_distance(q: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """(Q,) distance of 2-D points to the polygon's edges."""
    a, b = poly[None], np.roll(poly, -1, axis=0)[None]
    ab = b - a
    t = np.clip(((q[:, None] - a) * ab).sum(2) / np.maximum((ab * ab).sum(2), 1e-30), 0, 1)
    return np.linalg.norm(q[:, None] - (a + t[..., None] * ab), axis=2).min(axis=1)


def shadow(V: np.ndarray, F: np.ndarray, loop: np.ndarray, reach: float, margin: float) -> np.ndarray:
    """The faces of a surface that a closed loop faces: a disk to remove so the loop can be
    lofted to the hole it leaves.

    A face is under the loop when its centroid, projected on the loop's plane, lies inside
    the loop (or within ``margin`` of it: a thin part's loop is narrower than the faces) and
    within ``reach`` of the plane; only the nearest sheet counts (within 2 ``margin`` of
    the nearest face's depth). Of those, the edge-connected patch nearest the plane is
    taken, notches filled; it must be a disk (one border loop, Euler characteristic 1) or
    nothing is returned.

    Parameters
    ----------
    V : (n, 3); F : (m, 3) the surface
    loop : (k, 3) the loop's points, in order

    Returns
    -------
    (m,) bool faces to remove (all False when there is no clean disk)
    """
    none = np.zeros(len(F), dtype=bool)
    if len(F) == 0 or len(loop) < 3:
        return none
    c = loop.mean(axis=0)
    normal = np.cross(loop - c, np.roll(loop, -1, axis=0) - c).sum(axis=0)
    if np.linalg.norm(normal) < 1e-30:
        return none
    normal /= np.linalg.norm(normal)
    e1 = np.cross(normal, [1.0, 0, 0] if abs(normal[0]) < 0.9 else [0, 1.0, 0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(normal, e1)
    G = V[F].mean(axis=1) - c
    radius = np.linalg.norm(loop - c, axis=1).max()
    cand = np.linalg.norm(G, axis=1) <= radius + reach + margin
    cand &= np.abs(G @ normal) <= reach
    idx = np.nonzero(cand)[0]
    if not len(idx):
        return none
    P2 = np.stack([(loop - c) @ e1, (loop - c) @ e2], axis=1)
    q = np.stack([G[idx] @ e1, G[idx] @ e2], axis=1)
    under = _inside_polygon(q, P2) | (_polygon_distance(q, P2) <= margin)
    idx = idx[under]
    if not len(idx):
        return none
    # Only the sheet nearest the loop: a small piece under it must not go whole.
    depth = np.abs(G[idx] @ normal)
    nearest = depth <= depth.min() + 2 * margin
    idx, depth = idx[nearest], depth[nearest]
    # Edge-connected patches of the faces under the loop; the nearest to its plane wins.
    e = np.sort(F[idx][:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    _, inv = np.unique(e, axis=0, return_inverse=True)
    inv = inv.reshape(-1)
    inc = sp.coo_matrix((np.ones(len(inv)), (np.repeat(np.arange(len(idx)), 3), inv)),
                        shape=(len(idx), inv.max() + 1)).tocsr()
    _, lab = connected_components(inc @ inc.T, directed=False)
    best = min(np.unique(lab), key=lambda k: (depth[lab == k].mean(), k))
    patch = none.copy()
    patch[idx[lab == best]] = True
    # Fill notches and pinholes: add faces sharing two or more edges with the patch.
    all_e = np.sort(F[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    _, einv = np.unique(all_e, axis=0, return_inverse=True)
    einv = einv.reshape(-1, 3)
    for _ in range(4):
        in_patch = np.zeros(einv.max() + 1, dtype=np.int64)
        np.add.at(in_patch, einv[patch].ravel(), 1)
        add = ~patch & ((in_patch[einv] > 0).sum(axis=1) >= 2)
        if not add.any():
            break
        patch |= add
    T = F[patch]
    edges, counts = edge_counts(T)
    n_v = len(np.unique(T))
    if n_v - len(edges) + len(T) != 1 or len(border_loops(T)) != 1 or (counts > 2).any():
        return none
    # The hole must not touch a border the surface already has (it would merge with it).
    full_edges, full_counts = edge_counts(F)
    if np.isin(edges[counts == 1], full_edges[full_counts == 1]).any():
        return none
    return patch


def fan(loop: np.ndarray, centre_id: int) -> np.ndarray:
    """Cap a border loop (in its surface's winding order) with triangles around one new vertex."""
    return np.stack([np.roll(loop, -1), loop, np.full(len(loop), centre_id)], axis=1)
