"""Preserved faces: the input faces the output keeps verbatim (paper section 6).

A face is preserved when its presence is 1 at every corner and the blended surface passes
through it (within ``agree`` h at its corners, edge midpoints and centroid); the selection
is regularized by morphological opening and closing, and the small pieces a cut leaves
behind are dropped. Whole-decided components (props, separate pieces) are kept as decided.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from ..geometry import native
from ..geometry.components import face_components
from ..geometry.isoline import isoline_points
from ..model import Model
from ..options import FusionParams
from .field import ModelField, blend, sample
from .presence import ModelPresence, open_close


def preserved_faces(mi: int, models: list[Model], pres: list[ModelPresence], fields: list[ModelField],
                    union: np.ndarray, linked: np.ndarray, region, h: float, params: FusionParams,
                    lines: np.ndarray | None = None) -> np.ndarray:
    """(F,) bool faces of model ``models[mi]`` kept verbatim.

    Besides presence and agreement with the blended surface, a face within ``meet`` h of
    the kept side of a model it is joined to is left to the junction: where two kept parts
    meet (a tail's base on a back), both must stop short of the crease, or the trimmed
    isosurface has nothing left between them to join. Only near the graft, though: a face
    farther than ``meet`` + ``keep_near`` h from every model's presence = 1/2 line
    (``lines``) stays, touching or not (a T-rex skull resting against a coat's collar
    was all junction, its ears and eyes remeshed away; issue 14).

    Parameters
    ----------
    pres : every model's presence; fields : every model's field; union, linked : (M, M)
        bool model relations (see :func:`.field.relations`); region : (lo, hi) fusion box
    lines : (k, 3) points of every model's presence = 1/2 line (:func:`half_lines`); None:
        the meet test holds everywhere
    """
    m, p = models[mi], pres[mi]
    fp = p.face_presence()
    whole = p.decided == 1
    cand = (p.decided < 0) & (fp >= 1.0).all(axis=1)
    V = m.mesh.positions
    tri = m.mesh.triangles
    inside = ((V[tri] >= region[0]) & (V[tri] <= region[1])).all(axis=2).any(axis=1)
    test = cand & inside
    ok = cand.copy()
    near = cand.copy()
    if test.any():
        idx = np.nonzero(test)[0]
        a, b, c = V[tri[idx, 0]], V[tri[idx, 1]], V[tri[idx, 2]]
        q = np.concatenate([a, b, c, (a + b) / 2, (b + c) / 2, (c + a) / 2, (a + b + c) / 3])
        d = np.abs(blend(sample(fields, q), union, params.reach * h, linked)).reshape(7, -1).max(axis=0)
        ok[idx] = d <= params.agree * h
        near[idx] = d <= params.near * h
        graft = np.ones(len(idx), dtype=bool)
        if lines is not None:
            r = (params.meet + params.keep_near) * h
            dl = cKDTree(lines).query(V[tri[idx]].reshape(-1, 3), distance_upper_bound=r)[0] if len(lines) else \
                np.full(3 * len(idx), np.inf)
            graft = np.isfinite(dl).reshape(-1, 3).any(axis=1)
        corners = V[tri[idx[graft]]].reshape(-1, 3)
        for j in np.nonzero(linked[mi])[0]:
            other = _kept_side(pres[j])
            if len(other) and len(corners):
                d2, _, _ = native.point_mesh_squared_distance(corners, models[j].mesh.positions, other)
                ok[idx[graft]] &= (d2.reshape(-1, 3) > (params.meet * h) ** 2).all(axis=1)
    sel = open_close(ok, p.tris, len(p.canon), near) & cand
    return drop_stubs(sel, p, params.stub) | whole


def half_lines(model: Model, p: ModelPresence) -> np.ndarray:
    """(k, 3) where the presence of the blended faces crosses 1/2 (:func:`isoline_points`)."""
    tris = p.tris[p.decided < 0]
    return isoline_points(model.mesh.positions, tris, p.presence) if len(tris) else np.zeros((0, 3))


def _kept_side(p: ModelPresence) -> np.ndarray:
    """(k, 3) welded triangles of a model's blended kept side (presence >= 1/2 at every corner)."""
    return p.tris[(p.decided < 0) & (p.face_presence() >= 0.5).all(axis=1)]


def drop_stubs(sel: np.ndarray, p: ModelPresence, stub: float) -> np.ndarray:
    """Drop the small pieces a cut leaves behind: a fin tip whose root was blended away
    would float beside the junction. Pieces of the selection (F,) bool under ``stub`` x the
    largest piece's face count go; separate input components are not pieces of one another."""
    if not sel.any():
        return sel
    comp = face_components(p.tris[sel], len(p.canon))
    idx = np.nonzero(sel)[0]
    out = sel.copy()
    for c in np.unique(p.component[idx]):          # per input component
        in_c = p.component[idx] == c
        sizes = np.bincount(comp[in_c])
        small = sizes < stub * sizes.max()
        out[idx[in_c][small[comp[in_c]]]] = False
    return out


def preserved_soup(models: list[Model], keep: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """All models' positions stacked (n, 3) and their ``keep`` faces (k, 3) indexing them."""
    V, F, off = [], [], 0
    for m, k in zip(models, keep):
        V.append(m.mesh.positions)
        F.append(m.mesh.triangles[k] + off)
        off += len(m.mesh.positions)
    return np.vstack(V), np.vstack(F).astype(np.int64)
