"""Border loops of a triangle mesh, and the pairing of loops between two surfaces.

:func:`border_loops` is hand-written rather than libigl's ``boundary_loop_all``: that one
needs a manifold border and merges loops that touch at a pinch vertex (two sleeves sharing
a vertex), which character meshes have; this one turns around the pinch through its faces.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from .edges import edge_counts


def count_border_loops(triangles: np.ndarray) -> int:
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


def border_loops(triangles: np.ndarray) -> list[np.ndarray]:
    """Closed loops of border half-edges, each (k,) vertex ids in the faces' winding order.

    A border half-edge (a, b) is a triangle edge whose reverse (b, a) belongs to no
    triangle. At a pinch vertex (two loops touching), the next half-edge is found by
    turning around the vertex through its faces, so touching loops stay separate.
    Open chains (non-manifold input) are returned as they are.
    """
    t = np.asarray(triangles, dtype=np.int64)
    if not len(t):
        return []
    # Half-edge h = (src[h], dst[h]) is edge h // F of face h % F: all first edges, then
    # all second ones, then all third ones.
    src, dst = t.T.ravel(), t[:, [1, 2, 0]].T.ravel()
    # Which half-edges have no twin, on int64 keys over the whole mesh at once (the twins
    # looked up in blocks: issue 17's memory); only the faces touching a border vertex (all
    # that the walk below can visit) go into Python.
    n = int(t.max()) + 1
    keys = np.sort(src * n + dst)
    is_border = np.empty(len(src), dtype=bool)
    for a in range(0, len(src), _BLOCK):
        twin = dst[a:a + _BLOCK] * n + src[a:a + _BLOCK]
        is_border[a:a + _BLOCK] = keys[np.minimum(np.searchsorted(keys, twin), len(keys) - 1)] != twin
    del keys
    if not is_border.any():
        return []
    on_border = np.zeros(n, dtype=bool)
    on_border[src[is_border]] = True
    on_border[dst[is_border]] = True
    near = on_border[t].any(axis=1)
    rows = np.nonzero(np.tile(near, 3))[0]
    nxt_in_face = {}
    for a, b, f in zip(src[rows].tolist(), dst[rows].tolist(), (rows % len(t)).tolist()):
        nxt_in_face[(a, b)] = f
    border = list(dict.fromkeys(zip(src[is_border].tolist(), dst[is_border].tolist())))  # in half-edge order, once each
    bset = set(border)
    tri = dict(zip(np.nonzero(near)[0].tolist(), t[near].tolist()))

    def leaving(f, v):
        """The half-edge of face f that leaves vertex v."""
        x = tri[f]
        k = x.index(v)
        return x[k], x[(k + 1) % 3]

    out_border: dict[int, list[tuple[int, int]]] = {}
    for a, b in border:
        out_border.setdefault(a, []).append((a, b))
    used = set()
    loops = []
    for start in border:
        if start in used:
            continue
        loop, cur = [], start
        while cur not in used:
            used.add(cur)
            loop.append(cur[0])
            a, b = cur
            # Turn around b, starting from the face of (a, b): the half-edge leaving b in that
            # face is (b, c); its twin (c, b) lies in the next face of the fan, and so on.
            f = nxt_in_face[(a, b)]
            nxt = None
            for _ in range(64):
                e = leaving(f, b)
                twin = (e[1], e[0])
                if twin not in nxt_in_face:
                    nxt = e
                    break
                f = nxt_in_face[twin]
            if nxt is None or nxt not in bset:
                cands = [e for e in out_border.get(b, []) if e not in used]
                if not cands:
                    break
                nxt = cands[0]
            cur = nxt
        loops.append(np.array(loop, dtype=np.int64))
    return loops


_BLOCK = 1 << 20          # half-edges per twin lookup in border_loops


def simple_loops(loop: np.ndarray) -> list[np.ndarray]:
    """Split a closed loop that passes a vertex twice (a figure of eight through a pinch
    vertex) into loops that pass each vertex once, in the same order."""
    out, stack, where = [], [], {}
    for v in loop.tolist():
        if v in where:                      # close the sub-loop that began at v
            k = where[v]
            out.append(np.array(stack[k:], dtype=np.int64))
            for u in stack[k + 1:]:
                del where[u]
            del stack[k + 1:]
        else:
            where[v] = len(stack)
            stack.append(v)
    if stack:
        out.append(np.array(stack, dtype=np.int64))
    return [x for x in out if len(x) >= 3]


def resample_loop(points: np.ndarray, step: float) -> np.ndarray:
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
    from scipy.spatial import cKDTree      # here: ``skinmixer info`` counts loops without it
    return 0.5 * (cKDTree(b).query(a)[0].mean() + cKDTree(a).query(b)[0].mean())


def loop_width(points: np.ndarray) -> float:
    """The diagonal of a loop's (k, 3) bounding box."""
    return float(np.linalg.norm(np.ptp(points, axis=0))) if len(points) else 0.0


def pair_loops(L: list[np.ndarray], C: list[np.ndarray], step: float, max_distance: float,
               max_ratio: float = np.inf):
    """Match preserved loops L (point arrays) with junction loops C, greedily one to one by
    increasing distance up to ``max_distance``, never two loops whose widths differ by more
    than ``max_ratio`` (a pinhole beside a limb's cut is no partner of it). Returns pairs
    (l, c) and the unpaired of each."""
    rl = [resample_loop(x, step) for x in L]
    rc = [resample_loop(x, step) for x in C]
    wl, wc = [loop_width(x) for x in L], [loop_width(x) for x in C]
    cands = sorted((loop_distance(a, b), i, j) for i, a in enumerate(rl) for j, b in enumerate(rc)
                   if max(wl[i], wc[j]) <= max_ratio * max(min(wl[i], wc[j]), 1e-300))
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


def loop_area_vector(points: np.ndarray) -> np.ndarray:
    """(3,) twice the vector area of a closed polyline (k, 3): its normal, scaled by its
    area, pointing the way the loop winds counter-clockwise."""
    return np.cross(points, np.roll(points, -1, axis=0)).sum(axis=0)
