"""The disk of a surface that a loop faces: a hole to open so the loop can be lofted to it."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from .edges import edge_counts, face_edges, unique_ids, unique_pairs
from .loops import border_loops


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
    e = face_edges(F[idx], sort=True)
    _, inv = unique_pairs(e, return_inverse=True)
    inv = inv.reshape(-1)
    inc = sp.coo_matrix((np.ones(len(inv)), (np.repeat(np.arange(len(idx)), 3), inv)),
                        shape=(len(idx), inv.max() + 1)).tocsr()
    _, lab = connected_components(inc @ inc.T, directed=False)
    best = min(np.unique(lab), key=lambda k: (depth[lab == k].mean(), k))
    patch = none.copy()
    patch[idx[lab == best]] = True
    # Fill notches and pinholes: add faces sharing two or more edges with the patch.
    all_e = face_edges(F, sort=True)
    _, einv = unique_pairs(all_e, return_inverse=True)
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
    n_v = len(unique_ids(T))
    if n_v - len(edges) + len(T) != 1 or len(border_loops(T)) != 1 or (counts > 2).any():
        return none
    # The hole must not touch a border the surface already has (it would merge with it).
    full_edges, full_counts = edge_counts(F)
    if np.isin(edges[counts == 1], full_edges[full_counts == 1]).any():
        return none
    return patch
