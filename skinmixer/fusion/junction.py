"""Remeshing the junction to the inputs' resolution, then pairing it into quads (paper section 6.1).

The preserved faces and their border vertices never move; the junction's vertices are
remeshed with a target length that grades from one seam's edge length to the other's,
projected onto the blended shape, unfolded where a face folds back over a neighbour, and
its triangles paired into quads (consecutive in the face list, as the writer keeps them).
"""

from __future__ import annotations

import numpy as np

from ..geometry import native
from ..geometry.edges import face_edges, unique_ids, weld_by_position
from ..geometry.quads import pair_quads
from ..geometry.remesh import remesh
from ..geometry.sizing import border_sizing
from ..geometry.unfold import unfold
from ..options import FusionParams
from .surface import Surface


def junction_sizing(s: Surface, h: float, params: FusionParams):
    """The local input edge length around the junction of ``s``, as f(points (q, 3)) -> (q,)."""
    return border_sizing(s.positions, s.triangles[s.junction_faces], h / params.voxel_factor,
                         params.sizing_floor * h, params.sizing_softening * h)


def _forbidden_edges(s: Surface, local: np.ndarray) -> set[tuple[int, int]]:
    """Edges of the preserved mesh between two seam vertices, in junction-local ids, which
    the remesher must not create again - matched by position, since a preserved face may use
    a UV-seam copy of a seam vertex."""
    canon = weld_by_position(s.positions)
    copies: dict[int, list[int]] = {}
    for k, c in enumerate(canon[local].tolist()):
        copies.setdefault(c, []).append(k)
    pe = canon[face_edges(s.triangles[~s.junction_faces])]
    pe = pe[np.isin(pe, list(copies)).all(axis=1)]
    return {tuple(sorted((x, y))) for p, q in pe.tolist() for x in copies[p] for y in copies[q] if x != y}


def remesh_junction(s: Surface, MV: np.ndarray, MF: np.ndarray, h: float, params: FusionParams,
                    progress=None) -> None:
    """Remesh the junction faces of ``s`` in place (preserved vertices fixed), unfold them,
    pair them into quads; ``MV``, ``MF`` is the blended shape to project onto."""
    junction = s.junction_faces
    if not junction.any():
        s.facts["quad_pairs"] = 0
        return
    n_pres = int((s.vertex_model >= 0).sum())
    local, JF_local = np.unique(s.triangles[junction], return_inverse=True)
    JF_local = JF_local.reshape(-1, 3)
    reach2, frac = (params.project_reach * h) ** 2, params.project_fraction
    shape = native.distance_tree(MV, MF) if len(MF) else None

    def project(q):
        # Onto the blended shape; a cap far from it (an unpaired loop) just relaxes, or
        # everything there would land on one nearest point. Only part of the way: two
        # points whose nearest feature is the same mesh corner must not land on one position.
        d2, _, C = shape(q)
        return np.where((d2 < reach2)[:, None], q + frac * (C - q), q)

    RV, RF, _, info = remesh(s.positions[local], JF_local, local < n_pres, junction_sizing(s, h, params),
                             project if len(MF) else None, iterations=params.remesh_iterations,
                             max_iterations=params.remesh_max_iterations, forbidden=_forbidden_edges(s, local),
                             split=params.split, collapse=params.collapse,
                             progress=(lambda d, t: progress("remesh", d, t)) if progress else None)
    _replace_junction(s, RV, RF, local, info["used"], n_pres, params)
    s.facts["remesh_ops"] = {k: v for k, v in info.items() if k != "used"}


def _replace_junction(s: Surface, RV, RF, local, used, n_pres: int, params: FusionParams) -> None:
    """Put the remeshed junction in place of the old one, unfolded and quad-paired.

    RV (n, 3), RF (m, 3) is the remesher's output; ``used`` (n,) the remesher's id of each
    of its vertices (below ``len(local)``: the junction's old vertex ``local[used]``, which
    keeps its global id; beyond: a new vertex, appended).
    """
    junction = s.junction_faces
    old = used < len(local)
    glob = np.empty(len(used), dtype=np.int64)
    glob[old] = local[used[old]]
    n_new = int((~old).sum())
    glob[~old] = len(s.positions) + np.arange(n_new)
    positions = np.vstack([s.positions, RV[~old]])
    positions[glob[old]] = RV[old]          # junction vertices moved; preserved ones did not
    newF = glob[RF]
    free = np.zeros(len(positions), dtype=bool)
    free[glob] = True
    free[: n_pres] = False
    positions = unfold(positions, np.vstack([s.triangles[~junction], newF]), free, params.max_dihedral)
    pairs = pair_quads(positions, newF, params.quad_corner_deviation)
    paired = np.zeros(len(newF), dtype=bool)
    order = []
    for a, b in pairs:
        order += [a, b]
        paired[[a, b]] = True
    order += list(np.nonzero(~paired)[0])
    newF = newF[order]
    T = np.vstack([s.triangles[~junction], newF])
    s.face_model = np.concatenate([s.face_model[~junction], np.full(len(newF), -1)])
    s.face_source = np.concatenate([s.face_source[~junction], np.full(len(newF), -1)])
    # Drop vertices no face uses any more (collapsed junction vertices), keeping the others
    # in order (np.unique's numbering, without its sort of every corner).
    mark = np.zeros(len(positions), dtype=bool)
    mark[T] = True
    used_v = np.nonzero(mark)[0]
    s.triangles = (np.cumsum(mark) - 1)[T]
    vm = np.concatenate([s.vertex_model, np.full(n_new, -1)])
    vs = np.concatenate([s.vertex_source, np.full(n_new, -1)])
    s.positions, s.vertex_model, s.vertex_source = positions[used_v], vm[used_v], vs[used_v]
    s.facts["quad_pairs"] = len(pairs)


def split_seam(s: Surface) -> None:
    """Give the junction faces their own copies of the preserved seam vertices, in place.

    A seam vertex is shared by preserved and junction faces; one COLOR_0 cannot be both the
    preserved material's neutral white and the junction's baked colour, so the junction
    faded to white at every seam. The copies keep the preserved vertex's provenance (model,
    source vertex): they get its weights, normal and morph offsets exactly, so the seam
    stays closed under skinning, and transfer bakes their colour (paper section 7.2).
    """
    junction = s.junction_faces
    seam = unique_ids(s.triangles[junction])
    seam = seam[s.vertex_model[seam] >= 0]
    if not len(seam):
        s.facts["seam_vertices"] = 0
        return
    copy = -np.ones(len(s.positions), dtype=np.int64)
    copy[seam] = len(s.positions) + np.arange(len(seam))
    JF = s.triangles[junction]
    s.triangles[junction] = np.where(copy[JF] >= 0, copy[JF], JF)
    s.positions = np.vstack([s.positions, s.positions[seam]])
    s.vertex_model = np.concatenate([s.vertex_model, s.vertex_model[seam]])
    s.vertex_source = np.concatenate([s.vertex_source, s.vertex_source[seam]])
    s.facts["seam_vertices"] = int(len(seam))
