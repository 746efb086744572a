"""Batched edge collapses: a dense mesh brought near its target edge length in a few
vectorized rounds, before the remesher's one-edge-at-a-time passes (issue 17).

The fusion's isosurface comes out at the voxel size, which follows the finest input (0.8 x
its edge length, paper section 6.1), while the junction's target grades to the coarsest
side: at 16x density the remesher collapsed 13,000 edges one by one in Python (6 s) to end
with 600 faces. Here each round collapses, at once, every short edge that is the shortest
(relative to its target) of all short edges around it: the faces around two chosen edges
never overlap, so their collapses are independent and are checked and applied together,
with the remesher's own rules (link condition, no preserved edge made again, no face turned
over or stretched past the split length).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .edges import edge_keys
from .vec3 import NEXT, cross, length

def coarsen(V: np.ndarray, F: np.ndarray, fixed: np.ndarray, target: np.ndarray, forbidden: set,
            collapse: float, split: float, max_rounds: int = 200) -> tuple[np.ndarray, np.ndarray, int]:
    """Collapse edges shorter than ``collapse`` x their target, in independent batches.

    Parameters
    ----------
    V : (n, 3); F : (m, 3) int; fixed : (n,) bool vertices that never move
    target : (n,) target edge length per vertex
    forbidden : edges (a, b), a < b, that must not be created
    collapse, split : the remesher's ratios (an edge shorter than ``collapse`` x the mean
        target of its ends collapses; no edge may come out longer than ``split`` x it)

    Returns
    -------
    V (n, 3) with merged vertices moved (ids kept: a collapsed-away vertex is just no
    longer used), F (m', 3) and the number of collapses. Border edges (one face), their
    vertices as the removed end, and non-manifold edges are never collapsed.
    """
    V = np.array(V, dtype=np.float64)
    F = np.array(F, dtype=np.int64)
    n = len(V)
    fkeys = np.array(sorted(a * n + b for a, b in forbidden), dtype=np.int64)
    failed = np.zeros(0, dtype=np.int64)
    total = 0
    for _ in range(max_rounds):
        done = _round(V, F, fixed, target, fkeys, failed, collapse, split)
        if done is None:
            break
        F, k, failed = done
        total += k
    return V, F, total


def _round(V, F, fixed, target, fkeys, failed, collapse, split):
    """One batch of independent collapses, applied to V in place: (F, count, the keys of
    every edge that failed a check so far), or None when no candidate is left. An edge that
    failed is not chosen again here (it would block its neighbours at every round); the
    remesher's passes look at it again."""
    n = len(V)
    keys = np.sort(edge_keys(F, n))
    start = np.flatnonzero(np.r_[True, keys[1:] != keys[:-1]])
    count = np.diff(np.r_[start, len(keys)])
    keys = keys[start]
    E = np.stack([keys // n, keys % n], axis=1)
    border = np.zeros(n, dtype=bool)
    border[E[count != 2]] = True            # border and non-manifold edges' vertices stay
    a, b = E[:, 0], E[:, 1]
    L = length(V[a] - V[b])
    t = 0.5 * (target[a] + target[b])
    # The remesher's choice of the end that goes: a fixed or border end stays.
    keep_a = fixed[a] | (border[a] & ~border[b])
    keep, gone = np.where(keep_a, a, b), np.where(keep_a, b, a)
    cand = (count == 2) & (L < collapse * t) & ~(fixed[a] & fixed[b]) & ~fixed[gone] & ~border[gone]
    cand &= ~np.isin(keys, failed)
    if not cand.any():
        return None
    # Independent edges: an edge's rank must be the smallest of all candidates' within two
    # steps (vertex - face - vertex) of both its ends, so chosen edges share no face; ranks
    # go by relative length, the shortest first, as in the remesher's passes.
    ci = np.nonzero(cand)[0]
    rank = np.full(len(E), np.iinfo(np.int64).max)
    rank[ci[np.argsort(L[ci] / t[ci], kind="stable")]] = np.arange(len(ci))
    vmin = np.full(n, np.iinfo(np.int64).max)
    np.minimum.at(vmin, a[ci], rank[ci])
    np.minimum.at(vmin, b[ci], rank[ci])
    fmin = vmin[F].min(axis=1)
    vmin2 = np.full(n, np.iinfo(np.int64).max)
    np.minimum.at(vmin2, F.ravel(), np.repeat(fmin, 3))
    sel = ci[(vmin2[a[ci]] == rank[ci]) & (vmin2[b[ci]] == rank[ci])]
    ka, kb, kk, kg = a[sel], b[sel], keep[sel], gone[sel]
    s = len(sel)
    # Link condition: the ends share exactly the two opposite vertices.
    # The vertex adjacency, made canonical (rows, then columns, sorted; no repeats) straight
    # from the sorted edge keys.
    both = np.sort(np.r_[keys, b * n + a])
    A = sp.csr_matrix((np.ones(len(both)), both % n, np.searchsorted(both, np.arange(n + 1) * n)), shape=(n, n))
    A.has_sorted_indices = True
    ok = np.asarray(A[ka].multiply(A[kb]).sum(axis=1)).ravel() == 2
    # No edge of the preserved mesh made again: (keep, x) for x around the removed end.
    if len(fkeys):
        G = A[kg].tocoo()
        x, k = G.col, kk[G.row]
        hit = np.isin(np.minimum(k, x) * n + np.maximum(k, x), fkeys) & (x != k)
        ok &= np.bincount(G.row[hit], minlength=s) == 0
    # Each face around a chosen edge belongs to that edge alone.
    owner_v = -np.ones(n, dtype=np.int64)
    owner_v[ka] = np.arange(s)
    owner_v[kb] = np.arange(s)
    owner = owner_v[F].max(axis=1)
    at = np.nonzero(owner >= 0)[0]
    o = owner[at]
    T = F[at]
    shared = ((T == ka[o, None]).any(axis=1)) & ((T == kb[o, None]).any(axis=1))
    ring, ro = T[~shared], o[~shared]
    P = V[ring]                                                   # (r, 3, 3)
    before = cross(P[:, 1] - P[:, 0], P[:, 2] - P[:, 0])
    small = 1e-12 * np.maximum(length(before), 1e-30)
    limit = split * np.maximum(target[ka], target[kb])
    longest = np.zeros(s)
    np.maximum.at(longest, ro, length(P - P[:, NEXT]).max(axis=1))
    limit = np.maximum(limit, longest)
    moved = ((ring == ka[ro, None]) | (ring == kb[ro, None]))[..., None]
    # The midpoint first, then either end; a fixed or border end stays where it is.
    still = fixed[kk] | border[kk]
    options = [np.where(still[:, None], V[kk], 0.5 * (V[ka] + V[kb])), np.where(still[:, None], V[kk], V[ka]),
               np.where(still[:, None], V[kk], V[kb])]
    pos = np.full((s, 3), np.nan)
    chosen = np.zeros(s, dtype=bool)
    for O in options:
        Q = np.where(moved, O[ro][:, None, :], P)
        after = cross(Q[:, 1] - Q[:, 0], Q[:, 2] - Q[:, 0])
        bad = ((before * after).sum(axis=-1) <= 0) | (length(after) < small)
        bad |= (length(Q - Q[:, NEXT]) > limit[ro, None]).any(axis=1)
        good = ok & ~chosen & (np.bincount(ro[bad], minlength=s) == 0)
        pos[good] = O[good]
        chosen |= good
    failed = np.union1d(failed, ka[~chosen] * n + kb[~chosen])
    V[kk[chosen]] = pos[chosen]
    remap = np.arange(n)
    remap[kg[chosen]] = kk[chosen]
    alive = np.ones(len(F), dtype=bool)
    alive[at[shared & chosen[o]]] = False
    return remap[F[alive]], int(chosen.sum()), failed
