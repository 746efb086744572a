"""Mesh connectivity helpers over (V, 3) positions and (F, 3) triangles.

Character meshes split vertices along UV and normal seams; topology questions
(components, open borders) are asked after welding vertices that share a position.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components


def weld_by_position(positions: np.ndarray) -> np.ndarray:
    """(V,) int64 canonical index per vertex: vertices with identical positions share one."""
    _, first, inverse = np.unique(positions, axis=0, return_index=True, return_inverse=True)
    return first[inverse.reshape(-1)].astype(np.int64)


def edge_counts(triangles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Undirected edges (E, 2), sorted, and how many triangles use each (E,)."""
    e = np.sort(triangles[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    edges, counts = np.unique(e, axis=0, return_counts=True)
    return edges, counts


def face_components(triangles: np.ndarray, n_vertices: int) -> np.ndarray:
    """(F,) int64 component label per face (faces sharing a vertex are connected)."""
    f = triangles.shape[0]
    if f == 0:
        return np.zeros(0, dtype=np.int64)
    rows = np.repeat(np.arange(f), 3)
    g = sp.coo_matrix((np.ones(3 * f), (rows, triangles.ravel())), shape=(f, n_vertices)).tocsr()
    _, labels = connected_components(g @ g.T, directed=False)
    return labels.astype(np.int64)


def boundary_loops(triangles: np.ndarray, n_vertices: int) -> int:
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
    he = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
    face = np.tile(np.arange(len(t)), 3)
    nxt_in_face = {}
    for (a, b), f in zip(map(tuple, he.tolist()), face.tolist()):
        nxt_in_face[(a, b)] = f
    border = [(a, b) for (a, b) in nxt_in_face if (b, a) not in nxt_in_face]
    bset = set(border)
    if not border:
        return []
    tri = t.tolist()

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


def vertex_normals(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """(V, 3) unit area-weighted vertex normals of triangles F (zero-area fans give 0)."""
    fn = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    vn = np.zeros_like(V)
    for k in range(3):
        np.add.at(vn, F[:, k], fn)
    return vn / np.maximum(np.linalg.norm(vn, axis=1, keepdims=True), 1e-20)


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


def contact_bodies(positions: np.ndarray, triangles: np.ndarray, tol: float) -> np.ndarray:
    """(F,) int body label per face: mesh components (after welding) merged where one's
    vertices come within ``tol`` of another's surface.

    A segmented character (mannequiny is 60 pieces) is one body made of pieces that touch;
    a part left floating beside it is a body of its own.
    """
    import igl

    comp = face_components(weld_by_position(positions)[triangles], len(positions))
    if not len(comp):
        return comp
    n = int(comp.max()) + 1
    parent = np.arange(n)

    def root(a):
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    corners = positions[triangles]                               # (F, 3, 3)
    lo = np.full((n, 3), np.inf)
    hi = np.full((n, 3), -np.inf)
    np.minimum.at(lo, comp, corners.min(axis=1))
    np.maximum.at(hi, comp, corners.max(axis=1))
    for c in range(n):
        # Only pieces whose boxes come within tol can touch this one.
        near = ((lo <= hi[c] + tol) & (hi >= lo[c] - tol)).all(axis=1)
        near[c] = False
        if not near.any():
            continue
        others = near[comp]
        verts = np.unique(triangles[comp == c])
        d2, idx, _ = igl.point_mesh_squared_distance(positions[verts], positions, triangles[others])
        for o in np.unique(comp[others][idx[d2 <= tol * tol]]):
            parent[root(c)] = root(int(o))
    return np.array([root(c) for c in range(n)])[comp]
