"""Signed fields of the inputs and their blend (paper section 6.1).

Each input contributes the signed distance to the part of its mesh that can appear in
the output (faces with some presence): distance by libigl's AABB tree, sign by the fast
generalized winding number, so the open cut where a subtree was removed is capped by
the winding number's 1/2 level instead of leaking. With the presence p_i at the closest
point, the per-point blend is the paper's Eq. 1 for replace operations and ``min`` for
attach / union, with the reference implementation's guards (one side fully present and
the other not: that side's distance exactly; both fully present: ``min``; both absent:
the mean). With more than two models, each point uses the rule of one pair: the most
present model within reach, and the most present of the models it is joined to (a model
kept whole far away - the fox's body at the composite's shoulder - has presence 1 there
too, and blending the donated arm with it instead of with the shoulder would cut the arm
off).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from ..geometry import native
from ..geometry.barycentric import barycentric
from ..geometry.edges import unique_ids
from ..recipe import GRAFTS
from .presence import ModelPresence

FULL, NONE = 0.999, 0.001


@dataclass
class ModelField:
    """The part of one input that takes part in the field.

    Attributes
    ----------
    name : model name
    V : (n, 3) welded positions; F : (m, 3) triangles (presence > 0, not decided whole)
    presence : (n,) per welded vertex
    source_faces : (m,) index of each triangle in the model's own triangle list
    """

    name: str
    V: np.ndarray
    F: np.ndarray
    presence: np.ndarray
    source_faces: np.ndarray


@dataclass
class Samples:
    """Per-model distances at query points: ``dist`` (M, Q) signed, ``pres`` (M, Q),
    ``face`` (M, Q) source face of the closest point, ``bary`` (M, Q, 3)."""

    dist: np.ndarray
    pres: np.ndarray
    face: np.ndarray
    bary: np.ndarray



def sample(fields: list[ModelField], Q: np.ndarray, band: float | None = None, dims=None) -> Samples:
    """Signed distance, presence, closest source face and barycentrics of every model at Q (n, 3).

    With ``band``, distances are exact only within ``band`` of each mesh (libigl stops its
    search there, 20-30x faster on a grid); farther points get ``±band`` with the winding
    number's sign and the presence of the nearest vertex - all a blend needs away from
    its zero set. With ``dims`` (Q is then :func:`grid`'s voxels), the sign of far voxels
    comes from a coarser lattice where it is certain (:func:`_far_inside`).
    """

    M, n = len(fields), len(Q)
    fars = []
    dist = np.full((M, n), np.inf)
    pres = np.zeros((M, n))
    face = -np.ones((M, n), dtype=np.int64)
    bary = np.zeros((M, n, 3))
    for i, f in enumerate(fields):
        if len(f.F) == 0:
            continue
        if band is None:
            S, I, C, _ = native.signed_distance(Q, f.V, f.F, native.SIGNED_DISTANCE_TYPE_FAST_WINDING_NUMBER)
            near = np.ones(n, dtype=bool)
        else:
            # Only the points of blocks that come within the band are asked: a block whose
            # centre is farther than the band plus its half-diagonal holds no point within
            # the band (those would come back unmatched anyway).
            ask = _within(Q, f.V, f.F, band, grid_dims=dims)
            S = np.full(n, np.nan)
            I = -np.ones(n, dtype=np.int64)
            C = np.zeros((n, 3))
            if len(ask):
                S[ask], I[ask], C[ask], _ = native.signed_distance(
                    Q[ask], f.V, f.F, native.SIGNED_DISTANCE_TYPE_FAST_WINDING_NUMBER, lower_bound=-band, upper_bound=band)
            near = np.isfinite(S) & (I >= 0) & (I < len(f.F))
        if near.any():
            tri = f.F[I[near]]
            bc = barycentric(C[near], f.V[tri[:, 0]], f.V[tri[:, 1]], f.V[tri[:, 2]])
            dist[i, near] = S[near]
            pres[i, near] = (f.presence[tri] * bc).sum(axis=1)
            face[i, near] = f.source_faces[I[near]]
            bary[i, near] = bc
        far = ~near
        if far.any():
            inside = (_far_inside(f.V, f.F, Q, far, dims, band) if dims is not None
                      else native.fast_winding_number(f.V, f.F, Q[far]) > 0.5)
            dist[i, far] = np.where(inside, -band, band)
            fars.append((i, far))
    # The nearest vertex's presence at far voxels, where the blend reads it (issue 17: most
    # far voxels of a dense grid do not need this query).
    need = presence_needed(dist, band) if band is not None else None
    for i, far in fars:
        ask = far if need is None else far & need[i]
        if ask.any():
            f = fields[i]
            used = unique_ids(f.F)
            _, k = cKDTree(f.V[used]).query(Q[ask], workers=-1)
            pres[i, ask] = f.presence[used[k]]
    return Samples(dist, pres, face, bary)


def presence_needed(dist: np.ndarray, band: float) -> np.ndarray:
    """(M, Q) bool: where :func:`blend` can depend on a model's presence, given the samples'
    distances ``dist`` (M, Q) (``±band`` at far points, infinite for a model with no faces).

    One model: the blend is its distance. Two: where both are far with one sign the blend
    is that ``±band`` whatever the presences; where one model has no faces the other's
    distance is the blend, unless the empty one comes first and the other's presence is 0
    (then its rank ties with the empty model's), so only that order needs it. Three or more:
    everywhere."""
    M, n = dist.shape
    if M == 1:
        return np.zeros((1, n), dtype=bool)
    if M > 2:
        return np.ones((M, n), dtype=bool)
    empty = ~np.isfinite(dist).any(axis=1)
    if empty.all():
        return np.zeros((2, n), dtype=bool)
    if empty.any():
        out = np.zeros((2, n), dtype=bool)
        if empty[0]:
            out[1] = True
        return out
    far = np.abs(dist) >= band
    settled = far.all(axis=0) & (np.sign(dist[0]) == np.sign(dist[1]))
    return np.broadcast_to(~settled, (2, n))


def _far_inside(V: np.ndarray, F: np.ndarray, Q: np.ndarray, far: np.ndarray, dims, band: float,
                step: int = 4, margin: float = 0.25, spread: float = 0.1) -> np.ndarray:
    """Whether each far voxel (``far`` (n,) bool over the grid's voxels Q (n, 3), x fastest,
    shape ``dims``) is inside the mesh: winding number > 1/2 (issue 17: computed at every far
    voxel, this was the field's largest cost on dense meshes).

    The winding number is taken on a lattice of every ``step``-th voxel. A far voxel takes
    the side of its lattice cell where all eight corners are far voxels (then no point of
    the cell is nearer the surface than ``band`` minus the cell's half-diagonal: the winding
    number is harmonic there), all are on one side of 1/2 by more than ``margin``, and
    they differ by less than ``spread``: the winding number varies fast only near an open
    rim (its gradient is of the order of 1 / r at a distance r from it: 1 / (2 pi r) beside
    a straight rim, 1 / (2 r) at the centre of a round hole), so a cell where it varies is
    computed exactly. So is every far voxel of any other cell. A heuristic, not a proof:
    checked against the exact sign on every tested mix and at every tested density.

    Returns
    -------
    (k,) bool, for the far voxels in index order.
    """
    idx = np.nonzero(far)[0]
    nx, ny, nz = dims
    lat = [np.unique(np.r_[np.arange(0, d, step), d - 1]) for d in dims]
    h = float(np.linalg.norm(Q[1] - Q[0])) if len(Q) > 1 else 0.0
    if len(idx) < 64 * step ** 3 or band <= step * np.sqrt(3.0) * h or min(len(a) for a in lat) < 2:
        return native.fast_winding_number(V, F, Q[idx]) > 0.5
    li, lj, lk = np.meshgrid(*lat, indexing="ij")
    corner = (li + nx * (lj + ny * lk)).ravel(order="F")           # x fastest, like the grid
    shape = tuple(len(a) for a in lat)
    winding = native.winding_tree(V, F)                             # the lattice, then the unsure voxels
    w = winding(Q[corner]).reshape(shape, order="F")
    ok = far[corner].reshape(shape, order="F") & (np.abs(w - 0.5) > margin)
    # Each far voxel's cell: the lattice index at or below it (the last cell ends at the
    # grid's last voxel).
    c = [np.minimum(np.searchsorted(a, v, side="right") - 1, len(a) - 2)
         for a, v in zip(lat, (idx % nx, (idx // nx) % ny, idx // (nx * ny)))]
    base = (c[0] * shape[1] + c[1]) * shape[2] + c[2]             # the cell's lowest corner, C order
    at = np.stack([base + ((a * shape[1] + b) * shape[2] + e)
                   for a in (0, 1) for b in (0, 1) for e in (0, 1)])          # (8, k) corners
    cw = w.ravel()[at]
    sure = ok.ravel()[at].all(axis=0) & (np.ptp(cw, axis=0) < spread)
    out = cw[0] > 0.5
    if (~sure).any():
        out[~sure] = winding(Q[idx[~sure]]) > 0.5
    return out


def _within(Q: np.ndarray, V: np.ndarray, F: np.ndarray, band: float, side: float = 0.25,
            grid_dims=None) -> np.ndarray:
    """(k,) indices of the points Q (n, 3) whose block (cubes of ``side`` x ``band``) comes
    within ``band`` of the mesh (V, F): the centre's unsigned distance, bounded, at most the
    band plus the block's half-diagonal. Every point within the band is among them. (Smaller
    blocks ask fewer points beyond the band, which come back unmatched: a quarter of the
    band asks 17 % fewer than half of it did on the 16x centaur, for the same samples.)
    ``grid_dims``: Q is :func:`grid`'s voxels of that shape (blocks found without a sort)."""
    s = side * band
    if grid_dims is not None:
        # Grid voxels (x fastest): each axis's block index from that axis's coordinates, the
        # same arithmetic per point as below, then every block is there (a block spans more
        # than a voxel) and a point's flat block index is its own inverse.
        nx, ny, nz = grid_dims
        axes = (Q[:nx, 0], Q[:nx * ny:nx, 1], Q[::nx * ny, 2])
        kx, ky, kz = (np.floor((a - a.min()) / s).astype(np.int64) for a in axes)
        dims = np.array([kx.max(), ky.max(), kz.max()]) + 1
        inverse = ((kx[None, None, :] * dims[1] + ky[None, :, None]) * dims[2] + kz[:, None, None]).ravel()
        blocks = np.arange(int(np.prod(dims)))
        lo = np.array([a.min() for a in axes])
    else:
        lo = Q.min(axis=0)
        key = np.floor((Q - lo) / s).astype(np.int64)
        dims = key.max(axis=0) + 1
        flat = (key[:, 0] * dims[1] + key[:, 1]) * dims[2] + key[:, 2]
        blocks, inverse = np.unique(flat, return_inverse=True)
    ijk = np.stack([blocks // (dims[1] * dims[2]), (blocks // dims[2]) % dims[1], blocks % dims[2]], axis=1)
    centres = lo + (ijk + 0.5) * s
    reach = band + 0.5 * s * np.sqrt(3.0)
    d = native.signed_distance(centres, V, F, native.SIGNED_DISTANCE_TYPE_UNSIGNED,
                               lower_bound=-reach, upper_bound=reach)[0]
    return np.nonzero(np.isfinite(d)[inverse.reshape(-1)])[0]


def blend(s: Samples, union: np.ndarray, reach: float = np.inf, linked: np.ndarray | None = None) -> np.ndarray:
    """Blended signed distance (Q,) from per-model samples.

    Parameters
    ----------
    s : Samples of M models
    union : (M, M) bool, True where the two models are joined by attach / union (``min``),
        False for replace (Eq. 1)
    reach : with more than two models, those farther than this from a point rank below
        every nearer one when the pair that blends there is chosen
    linked : (M, M) bool, True where two models are joined by an action; the second of
        the pair is chosen among the first one's partners (all models when None)
    """
    M, n = s.dist.shape
    if M == 1:
        return s.dist[0].copy()
    rank = s.pres - 2.0 * (np.abs(s.dist) >= reach)
    cols = np.arange(n)
    i = np.argmax(rank, axis=0)                                # the most present model within reach
    partner = np.ones((M, M), dtype=bool) if linked is None else linked.copy()
    partner[~partner.any(axis=1)] = True                       # a model joined to none: any partner
    np.fill_diagonal(partner, False)
    j = np.argmax(np.where(partner[i].T, rank, -np.inf), axis=0)   # its most present partner
    big = np.finfo(np.float64).max / 4      # a model with nothing near: far outside, finite
    d0, d1 = np.minimum(s.dist[i, cols], big), np.minimum(s.dist[j, cols], big)
    p0, p1 = s.pres[i, cols], s.pres[j, cols]
    eq1 = (p0 * d0 + p1 * d1) / np.maximum(p0 + p1, 1e-12)
    out = np.where((p0 >= FULL) & (p1 < FULL), d0,
          np.where((p1 >= FULL) & (p0 < FULL), d1,
          np.where((p0 >= FULL) & (p1 >= FULL), np.minimum(d0, d1),
          np.where((p0 <= NONE) & (p1 <= NONE), 0.5 * (d0 + d1), eq1))))
    out = np.where(union[i, j], np.minimum(d0, d1), out)
    # A model with no mesh at all (infinite distance) leaves the other's value.
    out = np.where(np.isfinite(s.dist[j, cols]), out, d0)
    return out


def grid(lo: np.ndarray, hi: np.ndarray, h: float, max_cells: int = 1_500_000):
    """Voxel centres covering [lo, hi] at spacing h (coarsened if it would exceed ``max_cells``).

    Returns
    -------
    points : (nx*ny*nz, 3) in x-fastest order (libigl's marching cubes layout), shape (nx, ny, nz), h
    """
    size = hi - lo
    dims = np.maximum(np.ceil(size / h).astype(int) + 1, 2)
    while np.prod(dims) > max_cells:
        h *= 1.25
        dims = np.maximum(np.ceil(size / h).astype(int) + 1, 2)
    xs = [lo[k] + h * np.arange(dims[k]) for k in range(3)]
    gx, gy, gz = np.meshgrid(*xs, indexing="ij")
    pts = np.stack([gx.ravel(order="F"), gy.ravel(order="F"), gz.ravel(order="F")], axis=1)
    return pts, tuple(int(d) for d in dims), h


def relations(actions, names: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """(M, M) bool ``union`` (joined by attach or a union replace: ``min``) and ``linked``
    (joined by any graft) between the models ``names``, from a recipe's actions."""
    idx = {n: i for i, n in enumerate(names)}
    U = np.zeros((len(names), len(names)), dtype=bool)
    L = np.zeros_like(U)
    for a in actions:
        if a.op in GRAFTS:
            i, j = idx[a.target.model], idx[a.source.model]
            L[i, j] = L[j, i] = True
            U[i, j] = U[j, i] = a.op == "attach" or a.blend == "union"
    return U, L


def model_fields(names: list[str], models: list, pres: list[ModelPresence], union: np.ndarray,
                 linked: np.ndarray) -> list[ModelField]:
    """The field of every model: its faces with some presence that are not decided whole.

    A model joined only by unions (an attached part) enters the min with the part it keeps
    (presence >= 1/2); a faint fringe would otherwise bulge out of the receiver.
    """
    out = []
    for i, (n, m, p) in enumerate(zip(names, models, pres)):
        only_union = linked[i].any() and not (linked[i] & ~union[i]).any()
        fmax = p.face_presence().max(axis=1)
        use = (p.decided < 0) & ((fmax >= 0.5) if only_union else (fmax > 0))
        out.append(ModelField(n, m.mesh.positions, p.tris[use], p.presence, np.nonzero(use)[0]))
    return out
