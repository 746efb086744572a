"""Presence of every input vertex in the output, and which faces survive verbatim (paper section 6).

Presence is the sum of a vertex's skin weights to joints whose geometry the plan keeps,
snapped to 0 / 1 within 0.02 and smoothed by a few Laplacian steps that never move the
snapped values. Secondary components (props, armour plates, separate limb pieces) whose
presence is nearly constant are decided whole - kept or dropped - instead of blended.
Faces survive when their presence is 1; the junction stage then removes those the
blended surface does not pass through, and the selection is regularized by morphological
opening and closing on the face graph (Roessl et al. 2000).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from ..geometry.components import face_components
from ..geometry.edges import face_edges, mean_edge_length, unique_ids, unique_pairs, weld_by_position
from ..geometry.isoline import isoline_distance, vertex_edge_length
from ..model import Model
from ..options import FusionParams


MIN_REGION = 3      # faces snapped to the other side's presence that make a piece span the cut


@dataclass
class ModelPresence:
    """Per-model presence data, on the welded mesh.

    Attributes
    ----------
    canon : (V,) int, welded index of each vertex (UV seams merged)
    tris : (F, 3) welded triangles
    presence : (V,) float in [0, 1], on every vertex (copies of a welded vertex agree)
    component : (F,) int component label of each face
    decided : (F,) int, 1 = keep whole, 0 = drop whole, -1 = take part in the fusion
    """

    canon: np.ndarray
    tris: np.ndarray
    presence: np.ndarray
    component: np.ndarray
    decided: np.ndarray

    def face_presence(self) -> np.ndarray:
        """(F, 3) presence at the corners of each face."""
        return self.presence[self.tris]


def _vertex_adjacency(tris: np.ndarray, n: int) -> sp.csr_matrix:
    """(n, n) 1 where two vertices share an edge (libigl's adjacency_matrix needs every
    vertex below n referenced; welded meshes leave gaps)."""
    e = face_edges(tris)
    A = sp.coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n)).tocsr()
    return ((A + A.T) > 0).astype(np.float64)


def smooth_presence(p: np.ndarray, tris: np.ndarray, iterations: int = 3, snap: float = 0.02) -> np.ndarray:
    """(V,) presence snapped to 0 / 1 within ``snap``, then the fuzzy values only (snapped
    ones stay) Laplacian-smoothed ``iterations`` times over the welded triangles (F, 3)."""
    p = np.where(p < snap, 0.0, np.where(p > 1 - snap, 1.0, p))
    fixed = (p == 0.0) | (p == 1.0)
    A = _vertex_adjacency(tris, len(p))
    deg = np.asarray(A.sum(axis=1)).ravel()
    for _ in range(iterations):
        avg = np.where(deg > 0, (A @ p) / np.maximum(deg, 1), p)
        p = np.where(fixed, p, 0.5 * p + 0.5 * avg)
    return np.clip(p, 0.0, 1.0)


@dataclass
class PresenceBase:
    """What :func:`model_presence` computes before any decision, shared by its calls with and
    without the fusion region and by the report (issue 17: a dense mesh's weld, smoothing
    and components once per mix, not once per call).

    Attributes
    ----------
    canon : (V,) int welded index of each vertex; tris : (F, 3) welded triangles
    smoothed : (V,) the smoothed presence (copies of a welded vertex agree)
    component : (F,) int component label of each face
    narrowed : {width: (V,) :func:`narrow_presence` of ``smoothed``}, filled on demand
    """

    canon: np.ndarray
    tris: np.ndarray
    smoothed: np.ndarray
    component: np.ndarray
    narrowed: dict = field(default_factory=dict)

    def narrow(self, positions: np.ndarray, width: float) -> np.ndarray:
        """(V,) the narrowed presence (:func:`narrow_presence`) at ``width``, on every vertex."""
        if width not in self.narrowed:
            self.narrowed[width] = narrow_presence(self.smoothed, self.tris, positions, width)[self.canon]
        return self.narrowed[width]


def presence_base(model: Model, geometry: np.ndarray, params: FusionParams = FusionParams()) -> PresenceBase:
    """The decision-free part of :func:`model_presence`: weld, presence, smoothing, components."""
    canon = weld_by_position(model.mesh.positions)
    tris = canon[model.mesh.triangles]
    p = model.skin.weight_on(geometry)
    # Copies of a welded vertex can carry different weights in odd files: use their mean.
    sums = np.bincount(canon, weights=p, minlength=len(p))
    counts = np.bincount(canon, minlength=len(p))
    p = (sums / np.maximum(counts, 1))[canon]
    # Smoothing runs on the welded triangles: the copies take their welded vertex's value.
    p = smooth_presence(p, tris, params.presence_smoothing, params.presence_snap)[canon]
    return PresenceBase(canon, tris, p, face_components(tris, len(p)))


def model_presence(model: Model, geometry: np.ndarray, region: tuple[np.ndarray, np.ndarray] | None = None,
                   params: FusionParams = FusionParams(), base: PresenceBase | None = None) -> ModelPresence:
    """Presence, components and whole-component decisions of one input.

    Parameters
    ----------
    geometry : (J,) bool joints whose weighted geometry survives (from the plan)
    region : optional (lo, hi) box of the fusion; a constant-presence component that
        touches it still takes part (the receiver of an attach is all ones)
    params : snapping, smoothing and the secondary-part variance
    base : :func:`presence_base` of the same model, geometry and params, when already known
    """
    b = base if base is not None else presence_base(model, geometry, params)
    canon, tris, p, comp = b.canon, b.tris, b.smoothed, b.component
    decided = -np.ones(len(tris), dtype=np.int64)
    sizes = np.bincount(comp) if len(comp) else np.zeros(0, dtype=np.int64)
    pos = model.mesh.positions
    fp = p[tris]
    for c in range(len(sizes)):
        faces = comp == c
        pv = p[unique_ids(tris[faces])]
        if pv.var() >= params.secondary_variance:
            continue                      # spans the cut: blended
        # A region of the other side, snapped whole to it, is a part, not weight noise: an
        # alpaca's tail (36 of its 4,000 vertices at presence 1) varies less than a prop's
        # weights, and was dropped whole with the body it grows from.
        if int((fp[faces] == (1.0 if pv.mean() < 0.5 else 0.0)).all(axis=1).sum()) >= MIN_REGION:
            continue
        if pv.mean() < 0.5:
            decided[faces] = 0            # a removed piece goes whole
        elif sizes[c] < sizes.max() or region is None or not _touches(pos[model.mesh.triangles[faces]].reshape(-1, 3),
                                                                      region):
            decided[faces] = 1            # a kept prop / piece, or a body away from the fusion
    if params.junction_width > 0:
        blended = np.zeros(len(p), dtype=bool)
        blended[tris[decided < 0]] = True
        p = np.where(blended[canon], b.narrow(pos, params.junction_width), p)
    return ModelPresence(canon, tris, p, comp, decided)


def narrow_presence(p: np.ndarray, tris: np.ndarray, positions: np.ndarray, width: float) -> np.ndarray:
    """(V,) presence that goes from 1 to 0 within ``width`` local edge lengths of its 1/2 line.

    Game meshes blend skin weights over whole body regions, so the paper's fuzzy region
    (every face with presence strictly between 0 and 1) can be a whole skull or chest; the
    seam belongs where the presence crosses 1/2. Each vertex gets the ramp
    ``1/2 + d / (2 width l)`` (d its signed distance along the mesh to that line, positive
    on the kept side; l the mean edge length at the line where d is measured), clipped to [0, 1], or its own
    presence where that is already farther from 1/2: the band is never wider than before.
    Vertices of a piece that never crosses 1/2 go to the side they are on.

    Only the mesh near the line is searched (issue 17: the cost follows the cut, not the
    mesh): a path along the mesh is never shorter than the straight line, so no vertex
    farther than the widest ramp from every crossing point can be inside a ramp; those go
    to their side, as the ramp clipped to 0 or 1 puts them.

    Parameters
    ----------
    p : (V,) smoothed presence; tris : (F, 3) welded triangles; positions : (V, 3)
    width : band half-width in local edge lengths
    """
    kept = p >= 0.5
    out = np.where(kept, np.maximum(p, 1.0), np.minimum(p, 0.0))
    fp = p[tris]
    line = ((fp > 0.5).any(axis=1) & (fp < 0.5).any(axis=1)) | (fp == 0.5).any(axis=1)
    if not line.any() or not ((p > 0) & (p < 1)).any():
        return out
    # Every vertex of a face the line crosses (the ends of the crossing edges, where paths
    # enter the mesh) with all its faces, so its mean edge length is the whole mesh's.
    n = len(p)
    ends = np.zeros(n, dtype=bool)
    ends[tris[line]] = True
    near = ends[tris].any(axis=1)
    near_edges = unique_pairs(face_edges(tris[near], sort=True))
    limit = width * float(vertex_edge_length(positions, tris[near], near_edges)[ends].max())
    e = near_edges[ends[near_edges].all(axis=1)]
    a, b = p[e[:, 0]] - 0.5, p[e[:, 1]] - 0.5
    cross = a * b < 0
    t = (a[cross] / (a[cross] - b[cross]))[:, None]
    sources = np.vstack([positions[e[cross, 0]] + t * (positions[e[cross, 1]] - positions[e[cross, 0]]),
                         positions[np.nonzero(ends & (p == 0.5))[0]]])
    # The vertices within ``limit`` of the line, straight: a box first, then a tree.
    lo, hi = sources.min(axis=0) - limit, sources.max(axis=0) + limit
    cand = np.nonzero(((positions >= lo) & (positions <= hi)).all(axis=1))[0]
    from scipy.spatial import cKDTree
    d, _ = cKDTree(sources).query(positions[cand], distance_upper_bound=limit * (1 + 1e-9))
    region = ends.copy()
    region[cand[np.isfinite(d)]] = True
    sub = region[tris].any(axis=1)
    verts, local = np.unique(tris[sub], return_inverse=True)
    F = local.reshape(-1, 3)
    V, q = positions[verts], p[verts]
    edges = unique_pairs(face_edges(F, sort=True))
    scale = width * vertex_edge_length(V, F, edges)
    dist, entry = isoline_distance(V, F, q, 0.5, limit=limit, edges=edges)
    scale = scale[entry]              # the edge length where the path leaves the line
    inside = q >= 0.5
    with np.errstate(divide="ignore", invalid="ignore"):
        ramp = np.clip(0.5 + np.where(inside, 0.5, -0.5) * dist / scale, 0.0, 1.0)
    ramp = np.where(np.isfinite(dist) & (scale > 0), ramp, np.where(inside, 1.0, 0.0))
    out[verts] = np.where(inside, np.maximum(q, ramp), np.minimum(q, ramp))
    return out


def _touches(points: np.ndarray, region) -> bool:
    lo, hi = region
    return bool(((points >= lo) & (points <= hi)).all(axis=1).any())


def open_close(selected: np.ndarray, tris: np.ndarray, n_vertices: int, allowed: np.ndarray, steps: int = 1) -> np.ndarray:
    """Morphological opening then closing of a face selection on the vertex-sharing face graph.

    Erosion drops faces touching an unselected face; dilation adds faces touching a
    selected one, but only where ``allowed`` (a face the blended surface passes through).
    Opening removes thin peninsulas and specks; closing fills pinholes and never removes.
    Two faces touch when they share a (welded) vertex, so each step marks the vertices of
    the faces on one side and reads them back at every face: O(F), no faces x faces graph.
    """
    def touching(s):
        mark = np.zeros(n_vertices, dtype=bool)
        mark[tris[s].ravel()] = True
        return mark[tris].any(axis=1)

    def erode(s):
        return s & ~touching(~s)

    def dilate(s):
        return s | (touching(s) & allowed)

    s = selected.copy()
    for op in [erode] * steps + [dilate] * steps:        # open
        s = op(s)
    closed = s
    for op in [dilate] * steps + [erode] * steps:        # close
        closed = op(closed)
    # The dilation stops where faces are not allowed, so the erosion after it would eat a
    # ring off that border: closing only ever adds.
    return s | closed


def fuzzy_faces(p: ModelPresence) -> np.ndarray:
    """(F,) bool faces that take part in the fusion with presence neither all 0 nor all 1:
    the paper's blend region (section 6), the most a junction could have to replace."""
    fp = p.face_presence()
    return (p.decided < 0) & ~((fp == 1).all(1) | (fp == 0).all(1))


def fusion_region(models: list[Model], pres: list[ModelPresence], fused_points: np.ndarray,
                  params: FusionParams) -> tuple[tuple[np.ndarray, np.ndarray] | None, float]:
    """The box the fields are sampled in, and the voxel size h (paper section 6.1).

    The box covers every fuzzy face (presence neither all 0 nor all 1) with a margin; with
    none (rigidly weighted inputs) the fused joints ``fused_points`` (k, 3) are its centre.
    h is ``voxel_factor`` x the smaller mean edge length, but a coarse mesh (rigged_simple:
    2.2-unit edges around a radius-1 cylinder) would get a voxel too big to resolve the part
    at all: at least ``min_voxels_across`` voxels across the box's thinnest side, never less
    than ``min_voxel_fraction`` of the paper's voxel.

    Returns
    -------
    (lo (3,), hi (3,)), h; the region is None where there is nothing to fuse (a remove on a
    rigidly weighted, segmented character: every piece is kept or dropped whole)
    """
    pts = []
    for m, p in zip(models, pres):
        pts.append(m.mesh.positions[m.mesh.triangles[fuzzy_faces(p)]].reshape(-1, 3))
    pts = np.vstack(pts)
    if len(pts) == 0:
        pts = fused_points
    h = params.voxel_factor * min(mean_edge_length(m.mesh.positions, m.mesh.triangles) for m in models)
    if len(pts) == 0:
        return None, h          # nothing blends, nothing is fused: rigid pieces kept or dropped whole
    lo, hi = pts.min(0), pts.max(0)
    h = min(h, max(float((hi - lo).min()) / params.min_voxels_across, h * params.min_voxel_fraction))
    margin = max(params.region_margin * h, params.region_margin_diagonal * float(np.linalg.norm(hi - lo)))
    return (lo - margin, hi + margin), h
