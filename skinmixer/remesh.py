"""Junction remeshing with a sizing field, then triangle pairing into quads (paper section 6.1).

A small isotropic remesher (Botsch and Kobbelt 2004) whose target edge length varies
over the surface: split edges longer than 1.4 x the local target, collapse edges
shorter than 0.8 x it, flip edges towards valence 6 (4 on the border), relax
tangentially and project back onto the junction's shape. Vertices on the preserved
borders never move and border edges are never touched, so the seam stays closed and the
preserved faces stay verbatim. The sizing field grades from one side's edge length to
the other's (the centaur's fox edges are ~9 cm, the humanoid's ~1 cm): a single target
leaves slivers at the coarse side.

:func:`pair_quads` then pairs triangles into quads greedily, best-shaped pair first.
"""

from __future__ import annotations

from collections import defaultdict

import math

import numpy as np

SPLIT = 1.4       # split edges longer than 1.4 x the local target
COLLAPSE = 0.8    # collapse edges shorter than 0.8 x the local target


def _cross(a, b):
    """Cross product of two 3-vectors (np.cross costs ~30 us per call on single vectors)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _len(v) -> float:
    return math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])


def _normals(V, F):
    n = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    return n


def _edge_faces(F):
    ef = defaultdict(list)
    for fi, (a, b, c) in enumerate(F.tolist()):
        for u, v in ((a, b), (b, c), (c, a)):
            ef[(u, v) if u < v else (v, u)].append(fi)
    return ef


def _split(V, F, fixed, target, boundary_edges):
    ef = _edge_faces(F)
    cand = []
    for e, fs in ef.items():
        if e in boundary_edges:
            continue
        L = _len(V[e[0]] - V[e[1]])
        t = 0.5 * (target[e[0]] + target[e[1]])
        if L > SPLIT * t:
            cand.append((-L / t, e, fs))
    cand.sort()
    touched = np.zeros(len(F), dtype=bool)
    newV, newT, newF = [], [], []
    F = F.copy()
    n = len(V)
    for _, (a, b), fs in cand:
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

    ``ring`` (k, 3) are the triangles around the edge other than the two it removes.
    """
    R = np.asarray(ring)
    P = V[R]                                              # (k, 3, 3)
    before = np.cross(P[:, 1] - P[:, 0], P[:, 2] - P[:, 0])
    small = 1e-12 * np.maximum(np.linalg.norm(before, axis=1), 1e-30)
    limit = max(limit, float(np.linalg.norm(P - np.roll(P, -1, axis=1), axis=2).max()))
    moved = ((R == keep) | (R == gone))[..., None]
    for pos in options:
        Q = np.where(moved, pos, P)
        after = np.cross(Q[:, 1] - Q[:, 0], Q[:, 2] - Q[:, 0])
        if ((before * after).sum(axis=1) <= 0).any() or (np.linalg.norm(after, axis=1) < small).any():
            continue
        if (np.linalg.norm(Q - np.roll(Q, -1, axis=1), axis=2) > limit).any():
            continue
        return pos
    return None


def _collapse(V, F, fixed, target, boundary_verts, forbidden):
    ef = _edge_faces(F)
    vf = defaultdict(set)
    for fi, tri in enumerate(F.tolist()):
        for v in tri:
            vf[v].add(fi)
    alive = np.ones(len(F), dtype=bool)
    V = V.copy()
    F = F.copy()
    locked = np.zeros(len(V), dtype=bool)
    count = 0
    cand = []
    for e, fs in ef.items():
        a, b = e
        L = _len(V[a] - V[b])
        t = 0.5 * (target[a] + target[b])
        if L < COLLAPSE * t and len(fs) == 2 and not (fixed[a] and fixed[b]):
            cand.append((L / t, a, b))
    cand.sort()
    for _, a, b in cand:
        if locked[a] or locked[b]:
            continue
        # Topology (F, vf) is kept current, so only the merged vertex is locked for this
        # pass; the edge may have grown through an earlier collapse: check it again.
        if _len(V[a] - V[b]) >= COLLAPSE * 0.5 * (target[a] + target[b]):
            continue
        if fixed[a] or (a in boundary_verts and b not in boundary_verts):
            keep, gone = a, b
        else:
            keep, gone = b, a
        if fixed[gone] or (gone in boundary_verts):
            continue
        fa = {f for f in vf[a] if alive[f]}
        fb = {f for f in vf[b] if alive[f]}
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
        pos = _collapse_position(V, ring, keep, gone, options, SPLIT * max(target[a], target[b])) if ring else options[0]
        if pos is None:
            continue
        for f in shared:
            alive[f] = False
        for f in fb | fa:
            if alive[f]:
                F[f][F[f] == gone] = keep
                vf[keep].add(f)
        V[keep] = pos
        locked[keep] = locked[gone] = True
        count += 1
    F = F[alive]
    return V, F, count


def _flip(V, F, boundary_edges, boundary_verts, forbidden):
    ef = _edge_faces(F)
    val = np.bincount(F.ravel(), minlength=len(V)).astype(np.int64)
    # Valence in edges = faces for interior vertices, faces + 1 on the border.
    bv = np.zeros(len(V), dtype=bool)
    bv[list(boundary_verts)] = True
    val = val + bv
    goal = np.where(bv, 4, 6)
    touched = np.zeros(len(F), dtype=bool)
    F = F.copy()
    count = 0
    created: set[tuple[int, int]] = set()
    for (a, b), fs in ef.items():
        if len(fs) != 2 or (a, b) in boundary_edges or touched[fs].any():
            continue
        f0, f1 = fs
        t0, t1 = F[f0].tolist(), F[f1].tolist()
        c = [v for v in t0 if v not in (a, b)][0]
        d = [v for v in t1 if v not in (a, b)][0]
        if c == d:
            continue
        before = sum((val[x] - goal[x]) ** 2 for x in (a, b, c, d))
        after = sum((val[x] + dv - goal[x]) ** 2 for x, dv in ((a, -1), (b, -1), (c, 1), (d, 1)))
        if after >= before:
            continue
        # The new edge (c, d) must not exist and both new triangles must keep their orientation.
        if tuple(sorted((c, d))) in ef or tuple(sorted((c, d))) in created or tuple(sorted((c, d))) in forbidden:
            continue
        k = t0.index(c)
        u, w = t0[(k + 1) % 3], t0[(k + 2) % 3]          # face 0 is (c, u, w) with edge u-w = a-b
        n0 = _cross(V[u] - V[c], V[w] - V[c])
        n1 = _cross(V[d] - V[c], V[w] - V[c])
        n2 = _cross(V[u] - V[c], V[d] - V[c])
        if n1 @ n0 <= 0 or n2 @ n0 <= 0:
            continue
        F[f0] = [c, u, d]
        F[f1] = [c, d, w]
        touched[fs] = True
        created.add(tuple(sorted((c, d))))
        for x, dv in ((a, -1), (b, -1), (c, 1), (d, 1)):
            val[x] += dv
        count += 1
    return F, count


def _relax(V, F, fixed, project, strength=0.5):
    n = len(V)
    e = F[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    e = np.vstack([e, e[:, ::-1]])
    nb_sum = np.zeros_like(V)
    np.add.at(nb_sum, e[:, 0], V[e[:, 1]])
    deg = np.bincount(e[:, 0], minlength=n)[:, None]
    centroid = nb_sum / np.maximum(deg, 1)
    fn = _normals(V, F)
    vn = np.zeros_like(V)
    for k in range(3):
        np.add.at(vn, F[:, k], fn)
    vn /= np.maximum(np.linalg.norm(vn, axis=1, keepdims=True), 1e-30)
    d = centroid - V
    d -= (d * vn).sum(1, keepdims=True) * vn
    moved = V + strength * d
    free = ~fixed & (deg[:, 0] > 0)
    out = V.copy()
    out[free] = project(moved[free]) if project is not None else moved[free]
    return out


def remesh(V: np.ndarray, F: np.ndarray, fixed: np.ndarray, target, project=None,
           iterations: int = 6, max_iterations: int = 15, forbidden: set | None = None, progress=None) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict]:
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
    for it in range(max_iterations):
        if it >= iterations and last < 0.01 * len(F):
            break                 # converged: fewer than 1 % of the faces still change
        counts["iterations"] += 1
        before = counts["split"] + counts["collapse"]
        if sizing and it:
            target = np.asarray(sizing(V), dtype=np.float64)
        ef = _edge_faces(F)
        boundary_edges = {e for e, fs in ef.items() if len(fs) == 1}
        boundary_verts = {v for e in boundary_edges for v in e}
        V, F, fixed, target, k = _split(V, F, fixed, target, boundary_edges)
        counts["split"] += k
        V, F, k = _collapse(V, F, fixed, target, boundary_verts, forbidden)
        counts["collapse"] += k
        ef = _edge_faces(F)
        boundary_edges = {e for e, fs in ef.items() if len(fs) == 1}
        boundary_verts = {v for e in boundary_edges for v in e}
        F, k = _flip(V, F, boundary_edges, boundary_verts, forbidden)
        counts["flip"] += k
        bfix = fixed.copy()
        bfix[list(boundary_verts)] = True
        V = _relax(V, F, bfix, project)
        last = counts["split"] + counts["collapse"] - before
        if progress:
            progress(it + 1, max_iterations)
    used, F2 = np.unique(F, return_inverse=True)
    return V[used], F2.reshape(-1, 3), target[used], {"used": used, **counts}


def face_pairs(V: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(E,), (E,) the two faces on each edge used by exactly two faces, after welding
    vertices by position (UV-seam copies of a vertex are one)."""
    from .topology import weld_by_position

    W = weld_by_position(V)[F]
    e = np.sort(W[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    f = np.repeat(np.arange(len(F)), 3)
    order = np.lexsort((e[:, 1], e[:, 0]))
    e, f = e[order], f[order]
    same = (e[1:] == e[:-1]).all(axis=1)
    two = same & ~np.r_[same[1:], False] & ~np.r_[False, same[:-1]]     # not a non-manifold fan
    return f[:-1][two], f[1:][two]


def folded_edges(V: np.ndarray, F: np.ndarray, faces: np.ndarray, max_dihedral: float = 120.0) -> int:
    """How many edges touching ``faces`` (F,) bool bend by more than ``max_dihedral``
    degrees between their two faces: fold-overs a render shows as a crease."""
    fa, fb = face_pairs(V, F)
    n = _normals(V, F)
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)
    bent = (n[fa] * n[fb]).sum(axis=1) < np.cos(np.radians(max_dihedral))
    return int((bent & (faces[fa] | faces[fb])).sum())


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
    V = V.copy()
    fa, fb = face_pairs(V, F)
    touches = free[F[fa]].any(axis=1) | free[F[fb]].any(axis=1)
    fa, fb = fa[touches], fb[touches]
    if not len(fa):
        return V
    und = F[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    und = np.vstack([und, und[:, ::-1]])
    deg = np.bincount(und[:, 0], minlength=len(V))[:, None]
    limit = np.cos(np.radians(max_dihedral))
    for _ in range(iterations):
        n = _normals(V, F)
        n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)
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
            u = _cross(n[kept], b - a)
            u /= max(_len(u), 1e-30)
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


def pair_quads(V: np.ndarray, F: np.ndarray, max_corner_deviation: float = 60.0) -> list[tuple[int, int]]:
    """Pairs of triangles (sharing an edge) that make good quads, best first.

    A pair is accepted when every corner of the quad lies within ``max_corner_deviation``
    degrees of 90 and the quad is convex; each triangle is in at most one pair.
    """
    ef = _edge_faces(F)
    cand = []
    for (a, b), fs in ef.items():
        if len(fs) != 2:
            continue
        t0, t1 = F[fs[0]].tolist(), F[fs[1]].tolist()
        c = [v for v in t0 if v not in (a, b)][0]
        d = [v for v in t1 if v not in (a, b)][0]
        k = t0.index(c)
        quad = [c, t0[(k + 1) % 3], d, t0[(k + 2) % 3]]   # c, u, d, w around
        P = V[quad]
        dev = 0.0
        convex = True
        nrm = None
        for i in range(4):
            p0, p1, p2 = P[i - 1], P[i], P[(i + 1) % 4]
            u, w = p0 - p1, p2 - p1
            cosang = u @ w / max(_len(u) * _len(w), 1e-30)
            dev = max(dev, abs(np.degrees(np.arccos(np.clip(cosang, -1, 1))) - 90))
            cr = _cross(w, u)
            if nrm is None:
                nrm = cr
            elif cr @ nrm <= 0:
                convex = False
        if convex and dev <= max_corner_deviation:
            cand.append((dev, fs[0], fs[1]))
    cand.sort()
    used = np.zeros(len(F), dtype=bool)
    pairs = []
    for _, f0, f1 in cand:
        if used[f0] or used[f1]:
            continue
        used[f0] = used[f1] = True
        pairs.append((f0, f1))
    return pairs
