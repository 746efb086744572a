"""Isotropic remeshing with a sizing field (paper section 6.1).

A small isotropic remesher (Botsch and Kobbelt 2004) whose target edge length varies
over the surface: split edges longer than 1.4 x the local target, collapse edges
shorter than 0.8 x it, flip edges towards valence 6 (4 on the border), relax
tangentially and project back onto the junction's shape. Vertices on the preserved
borders never move and border edges are never touched, so the seam stays closed and the
preserved faces stay verbatim. The sizing field grades from one side's edge length to
the other's (the centaur's fox edges are ~9 cm, the humanoid's ~1 cm): a single target
leaves slivers at the coarse side.

A dense start (more than ``COARSEN_FACES`` faces: the isosurface of a dense input) is
first brought near the target by :func:`~.coarsen.coarsen`'s batched collapses, so the
one-edge-at-a-time passes work on a mesh of about the output's size (issue 17).

Hand-written: libigl has no isotropic remesher (only decimation, which moves the border),
and pymeshlab's keeps a border fixed but not a per-vertex target length.
"""

from __future__ import annotations

import numpy as np

from .coarsen import coarsen
from .edges import edge_keys, face_edges, sorted_member
from .normals import scatter_add, vertex_normals
from .vec3 import NEXT, cross, cross3, length, norm3

SPLIT = 1.4       # split edges longer than 1.4 x the local target
COLLAPSE = 0.8    # collapse edges shorter than 0.8 x the local target
COARSEN = 0.45    # batched collapses first (geometry.coarsen), of edges under 0.45 x the collapse length,
COARSEN_FACES = 4000   # on a start of more faces than this


class _Edges:
    """The undirected edges of F (m, 3) at once, vectorized (issue 17: the passes used to
    build a Python dict of every edge's faces four times per pass).

    ``a``, ``b`` (E,) their ends, a < b, sorted by (a, b); ``count`` (E,) faces per edge;
    ``first`` (E,) where each edge first appears among the faces' edges (face by face, the
    order of :func:`~.edges.edge_faces`); ``faces(e)`` the faces of edge e, in increasing
    order; ``key`` (E,) ``a * n + b`` with ``n`` the vertex bound."""

    def __init__(self, F: np.ndarray, n: int):
        self.n = n
        keys = edge_keys(F, n)
        order = np.argsort(keys, kind="stable")
        sk = keys[order]
        start = np.flatnonzero(np.r_[True, sk[1:] != sk[:-1]])
        self.key = sk[start]
        self.a, self.b = self.key // n, self.key % n
        self.ptr = np.r_[start, len(sk)]
        self.count = np.diff(self.ptr)
        self.first = order[start]                  # stable: the smallest position of the edge
        self.slot_face = order // 3         # the face of each edge slot, slots grouped by edge (ptr)

    def faces(self, e: int) -> list[int]:
        return self.slot_face[self.ptr[e]:self.ptr[e + 1]].tolist()

    def border(self) -> tuple[set, set]:
        """Border edges (one face) as {(a, b)} and their vertices."""
        one = self.count == 1
        edges = set(zip(self.a[one].tolist(), self.b[one].tolist()))
        return edges, {v for e in edges for v in e}


def _split(V, F, fixed, target, split, E):
    # Candidates at once: the same lengths (sqrt of x*x + y*y + z*z, in that order) and
    # the same order (longest relative to its target first, ties by edge) as one by one.
    inner = np.flatnonzero(E.count != 1)
    a, b = E.a[inner], E.b[inner]
    L = length(V[a] - V[b])
    t = 0.5 * (target[a] + target[b])
    long = L > split * t
    inner, a, b, r = inner[long], a[long], b[long], -L[long] / t[long]
    touched = np.zeros(len(F), dtype=bool)
    newV, newT, newF = [], [], []
    F = F.copy()
    n = len(V)
    for e in inner[np.lexsort((b, a, r))].tolist():
        a, b, fs = int(E.a[e]), int(E.b[e]), E.faces(e)
        if touched[fs].any():
            continue
        touched[fs] = True
        m = n + len(newV)
        newV.append(0.5 * (V[a] + V[b]))
        newT.append(0.5 * (target[a] + target[b]))
        for fi in fs:
            tri = F[fi].tolist()
            k = [i for i in range(3) if tri[i] not in (a, b)][0]
            c = tri[k]
            u, w = tri[(k + 1) % 3], tri[(k + 2) % 3]     # the split edge in this face's order
            F[fi] = [c, u, m]
            newF.append([c, m, w])
    if not newV:
        return V, F, fixed, target, 0
    V = np.vstack([V, np.array(newV)])
    F = np.vstack([F, np.array(newF, dtype=np.int64)])
    fixed = np.concatenate([fixed, np.zeros(len(newV), dtype=bool)])
    target = np.concatenate([target, np.array(newT)])
    return V, F, fixed, target, len(newV)


def _collapse_position(V, ring, keep, gone, options, limit):
    """The first of ``options`` (positions for the merged vertex) that keeps every ring
    triangle's orientation and leaves no edge longer than ``limit`` or than the ring's
    longest edge already is (or a split would undo it); None if there is none.

    ``ring`` (k, 3) are the triangles around the edge other than the two it removes. All
    options are tested at once, with the products written out: this runs once per
    collapse, on a handful of triangles, where numpy's general routines cost more than the
    arithmetic (the same operations, so the same bits).
    """
    R = np.asarray(ring)
    P = V[R]                                              # (k, 3, 3)
    before = cross(P[:, 1] - P[:, 0], P[:, 2] - P[:, 0])
    small = 1e-12 * np.maximum(length(before), 1e-30)
    limit = max(limit, float(length(P - P[:, NEXT]).max()))
    moved = ((R == keep) | (R == gone))[..., None]
    O = np.asarray(options, dtype=np.float64)             # (o, 3)
    Q = np.where(moved[None], O[:, None, None, :], P[None])   # (o, k, 3, 3)
    after = cross(Q[:, :, 1] - Q[:, :, 0], Q[:, :, 2] - Q[:, :, 0])
    ok = ~(((before * after).sum(axis=-1) <= 0).any(axis=1) | (length(after) < small).any(axis=1))
    ok &= ~(length(Q - Q[:, :, NEXT]) > limit).any(axis=(1, 2))
    first = np.flatnonzero(ok)
    return options[int(first[0])] if len(first) else None


def _collapse(V, F, fixed, target, boundary_verts, forbidden, collapse, split, E):
    # Each vertex's faces, as sets made when first asked (the pass touches a few of them).
    vorder = np.argsort(F.ravel(), kind="stable")
    vptr = np.searchsorted(F.ravel()[vorder], np.arange(len(V) + 1))
    vface = (vorder // 3).tolist()
    vf: dict[int, set] = {}

    def faces_of(v):
        s = vf.get(v)
        if s is None:
            s = vf[v] = set(vface[vptr[v]:vptr[v + 1]])
        return s
    alive = np.ones(len(F), dtype=bool)
    V = V.copy()
    F = F.copy()
    locked = np.zeros(len(V), dtype=bool)
    count = 0
    # Candidates at once, shortest relative to its target first (see _split).
    two = np.flatnonzero(E.count == 2)
    a, b = E.a[two], E.b[two]
    L = length(V[a] - V[b])
    t = 0.5 * (target[a] + target[b])
    ok = (L < collapse * t) & ~(fixed[a] & fixed[b])
    a, b, r = a[ok], b[ok], L[ok] / t[ok]
    order = np.lexsort((b, a, r))
    for a, b in zip(a[order].tolist(), b[order].tolist()):
        if locked[a] or locked[b]:
            continue
        # Topology (F, vf) is kept current, so only the merged vertex is locked for this
        # pass; the edge may have grown through an earlier collapse: check it again.
        if norm3(V[a] - V[b]) >= collapse * 0.5 * (target[a] + target[b]):
            continue
        if fixed[a] or (a in boundary_verts and b not in boundary_verts):
            keep, gone = a, b
        else:
            keep, gone = b, a
        if fixed[gone] or (gone in boundary_verts):
            continue
        fa = {f for f in faces_of(a) if alive[f]}
        fb = {f for f in faces_of(b) if alive[f]}
        shared = fa & fb
        if len(shared) != 2:
            continue
        na = {v for f in fa for v in F[f]} - {a}
        nb = {v for f in fb for v in F[f]} - {b}
        opp = {v for f in shared for v in F[f]} - {a, b}
        if (na & nb) != opp:
            continue                          # link condition: collapsing would pinch the surface
        if any(tuple(sorted((keep, x))) in forbidden for x in (na | nb) - {keep}):
            continue                          # would duplicate an edge of the preserved mesh
        ring = [F[f] for f in (fa | fb) - shared]
        # The midpoint first, then either end: a needle's short edge often collapses only
        # onto one of its ends without stretching a neighbour past the split length.
        if fixed[keep] or keep in boundary_verts:
            options = [V[keep]]
        else:
            options = [0.5 * (V[a] + V[b]), V[a].copy(), V[b].copy()]
        pos = _collapse_position(V, ring, keep, gone, options, split * max(target[a], target[b])) if ring else options[0]
        if pos is None:
            continue
        for f in shared:
            alive[f] = False
        for f in fb | fa:
            if alive[f]:
                F[f][F[f] == gone] = keep
                faces_of(keep).add(f)
        V[keep] = pos
        locked[keep] = locked[gone] = True
        count += 1
    F = F[alive]
    return V, F, count


def _flip(V, F, boundary_verts, forbidden, E):
    val = np.bincount(F.ravel(), minlength=len(V)).astype(np.int64)
    # Valence in edges = faces for interior vertices, faces + 1 on the border.
    bv = np.zeros(len(V), dtype=bool)
    bv[list(boundary_verts)] = True
    val = (val + bv).tolist()
    goal = np.where(bv, 4, 6).tolist()
    # What does not change during the pass, for every interior edge at once (a flipped
    # face is never looked at again, so the others keep their corners): the opposite
    # corners c, d, the new edge (c, d) not already there nor preserved, both new
    # triangles keeping their orientation. Edges in the order of their first face.
    e = np.flatnonzero(E.count == 2)
    e = e[np.argsort(E.first[e], kind="stable")]
    a, b = E.a[e], E.b[e]
    f0, f1 = E.slot_face[E.ptr[e]], E.slot_face[E.ptr[e] + 1]
    t0, t1 = F[f0], F[f1]
    k0 = np.argmax((t0 != a[:, None]) & (t0 != b[:, None]), axis=1)
    k1 = np.argmax((t1 != a[:, None]) & (t1 != b[:, None]), axis=1)
    rows = np.arange(len(e))
    c, d = t0[rows, k0], t1[rows, k1]
    u, w = t0[rows, (k0 + 1) % 3], t0[rows, (k0 + 2) % 3]      # face 0 is (c, u, w), edge u-w = a-b
    cd = np.minimum(c, d) * E.n + np.maximum(c, d)
    fkeys = np.array(sorted(x * E.n + y for x, y in forbidden), dtype=np.int64)
    ok = (c != d) & ~sorted_member(E.key, cd) & ~sorted_member(fkeys, cd)
    n0 = cross(V[u] - V[c], V[w] - V[c])
    n1 = cross(V[d] - V[c], V[w] - V[c])
    n2 = cross(V[u] - V[c], V[d] - V[c])
    d1, d2 = (n1 * n0).sum(axis=1), (n2 * n0).sum(axis=1)
    # A dot within rounding of 0 is taken again as the scalar product one edge at a time
    # gave it (its last bits may differ from the sum's).
    tiny = 1e-9 * length(n0) * np.maximum(length(n1), length(n2))
    unsure = (np.abs(d1) <= tiny) | (np.abs(d2) <= tiny)
    ok &= unsure | ((d1 > 0) & (d2 > 0))
    touched = np.zeros(len(F), dtype=bool)
    F = F.copy()
    count = 0
    created: set[int] = set()
    for i in np.flatnonzero(ok).tolist():
        g0, g1 = int(f0[i]), int(f1[i])
        if touched[g0] or touched[g1]:
            continue
        ai, bi, ci, di = int(a[i]), int(b[i]), int(c[i]), int(d[i])
        before = sum((val[x] - goal[x]) ** 2 for x in (ai, bi, ci, di))
        after = sum((val[x] + dv - goal[x]) ** 2 for x, dv in ((ai, -1), (bi, -1), (ci, 1), (di, 1)))
        if after >= before or int(cd[i]) in created:
            continue
        if unsure[i]:
            ui, wi = int(u[i]), int(w[i])
            m0 = cross3(V[ui] - V[ci], V[wi] - V[ci])
            if cross3(V[di] - V[ci], V[wi] - V[ci]) @ m0 <= 0 or cross3(V[ui] - V[ci], V[di] - V[ci]) @ m0 <= 0:
                continue
        F[g0] = [ci, int(u[i]), di]
        F[g1] = [ci, di, int(w[i])]
        touched[g0] = touched[g1] = True
        created.add(int(cd[i]))
        for x, dv in ((ai, -1), (bi, -1), (ci, 1), (di, 1)):
            val[x] += dv
        count += 1
    return F, count


def _relax(V, F, fixed, project, strength=0.5):
    n = len(V)
    e = face_edges(F)
    e = np.vstack([e, e[:, ::-1]])
    nb_sum = scatter_add(e[:, 0], V[e[:, 1]], n)
    deg = np.bincount(e[:, 0], minlength=n)[:, None]
    centroid = nb_sum / np.maximum(deg, 1)
    vn = vertex_normals(V, F)
    d = centroid - V
    d -= (d * vn).sum(1, keepdims=True) * vn
    moved = V + strength * d
    free = ~fixed & (deg[:, 0] > 0)
    out = V.copy()
    out[free] = project(moved[free]) if project is not None else moved[free]
    return out


def remesh(V: np.ndarray, F: np.ndarray, fixed: np.ndarray, target, project=None,
           iterations: int = 6, max_iterations: int = 15, forbidden: set | None = None,
           split: float = SPLIT, collapse: float = COLLAPSE, progress=None) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict]:
    """Remesh a triangle mesh with a per-vertex target edge length.

    Parameters
    ----------
    V : (n, 3); F : (m, 3)
    fixed : (n,) bool vertices that never move (the preserved borders)
    target : (n,) target edge length per vertex (new vertices interpolate it), or a sizing
        function f(points (k, 3)) -> (k,) evaluated again at every pass, so the target
        follows the vertices as they move, split and collapse
    project : f(points (k, 3)) -> (k, 3) onto the surface's shape, or None
    iterations, max_iterations : at least / at most this many passes (it stops once
        fewer than 1 % of the faces are split or collapsed in a pass)
    forbidden : edges (a, b), a < b, that must not be created (edges of the surrounding
        preserved mesh between two fixed vertices)
    split, collapse : edges longer than ``split`` x the local target are split, shorter
        than ``collapse`` x it collapsed
    progress : optional callback ``progress(done, total)`` after each pass

    Returns
    -------
    V, F, target (per final vertex) and operation counts. Border edges (used by one
    face) are never split, collapsed or flipped.
    """
    V = np.asarray(V, dtype=np.float64).copy()
    F = np.asarray(F, dtype=np.int64).copy()
    fixed = np.asarray(fixed, dtype=bool).copy()
    sizing = target if callable(target) else None
    target = np.asarray(sizing(V) if sizing else target, dtype=np.float64).copy()
    last = len(F)
    forbidden = forbidden or set()
    counts = {"split": 0, "collapse": 0, "flip": 0, "iterations": 0}
    if collapse > 0 and len(F) > COARSEN_FACES:
        # A dense start (the isosurface at the finest input's voxel) comes near the target
        # in batches first; the passes below then refine a mesh of about the output's size.
        # A small one is left to the passes alone: they take well under a second there,
        # and their one-at-a-time order grades the junction a little more evenly (median
        # edge over target 1.07 against 1.08-1.15 after batches on the arm swap).
        V, F, counts["coarsen"] = coarsen(V, F, fixed, target, forbidden, COARSEN * collapse, split)
    for it in range(max_iterations):
        if it >= iterations and last < 0.01 * len(F):
            break                 # converged: fewer than 1 % of the faces still change
        counts["iterations"] += 1
        before = counts["split"] + counts["collapse"]
        if sizing and it:
            target = np.asarray(sizing(V), dtype=np.float64)
        E = _Edges(F, len(V))
        _, boundary_verts = E.border()
        V, F, fixed, target, k = _split(V, F, fixed, target, split, E)
        counts["split"] += k
        V, F, k = _collapse(V, F, fixed, target, boundary_verts, forbidden, collapse, split, _Edges(F, len(V)))
        counts["collapse"] += k
        E = _Edges(F, len(V))
        _, boundary_verts = E.border()
        F, k = _flip(V, F, boundary_verts, forbidden, E)
        counts["flip"] += k
        bfix = fixed.copy()
        bfix[list(boundary_verts)] = True
        V = _relax(V, F, bfix, project)
        last = counts["split"] + counts["collapse"] - before
        if progress:
            progress(it + 1, max_iterations)
    used, F2 = np.unique(F, return_inverse=True)
    return V[used], F2.reshape(-1, 3), target[used], {"used": used, **counts}
