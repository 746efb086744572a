"""Stitching the trimmed isosurface to the preserved faces' cut loops (paper section 6.1).

No solver, no hole (see shared/reference/junction-notes.md): every preserved cut loop L is
matched with the nearest trimmed loop C and the two are joined by a least-area strip
(:func:`~skinmixer.geometry.loft.loft`), which always closes; L's vertices are the
preserved vertices themselves, shared, not duplicated. A loop left without a partner opens
a hole in the surface it faces (:func:`~skinmixer.geometry.shadow.shadow`) and is lofted to
that hole; one left without any is capped by a fan (counted in the facts and the report),
unless it is a pinhole of the junction itself (``pinhole`` h across), which is filled.
"""

from __future__ import annotations

import logging

import numpy as np

from ..geometry.components import face_components
from ..geometry.edges import edge_counts
from ..geometry.loft import fan, loft
from ..geometry.loops import border_loops, loop_area_vector, loop_width, pair_loops, simple_loops
from ..geometry.shadow import shadow
from ..geometry.trim import keep_near
from ..options import FusionParams
from .surface import Surface, assemble

log = logging.getLogger("skinmixer.fusion")


def cut_loops(models, pres, keep) -> list[tuple[int, np.ndarray]]:
    """(model index, welded vertex ids in winding order) of every border loop of the
    blended bodies' preserved faces that the fusion cut (input open borders excluded)."""
    out = []
    for mi, (m, p, k) in enumerate(zip(models, pres, keep)):
        full_edges, counts = edge_counts(p.tris)
        input_border = {tuple(e) for e in full_edges[counts == 1].tolist()}
        for loop in border_loops(p.tris[k & (p.decided < 0)]):
            edges = [tuple(sorted((int(loop[i]), int(loop[(i + 1) % len(loop)])))) for i in range(len(loop))]
            if not all(e in input_border for e in edges):     # an input open border (sleeve, skirt) stays open
                out += [(mi, x) for x in simple_loops(loop)]
    return out


def junction_loops(F: np.ndarray) -> list[np.ndarray]:
    """The trimmed isosurface's border loops, each passing every vertex once."""
    return [x for loop in border_loops(F) for x in simple_loops(loop)] if len(F) else []


def keep_reaching(models, pres, keep, cut, SV, SF, h, params: FusionParams):
    """Only the junction components that reach a cut loop (within ``keep_near`` h).

    With nothing of the blended bodies preserved - a part too coarse or too thin for any
    face to survive - the field's surface is all there is: it is kept whole.
    """
    if len(SF) and (cut or any((k & (p.decided < 0)).any() for k, p in zip(keep, pres))):
        anchors = [models[mi].mesh.positions[loop] for mi, loop in cut]
        SV, SF = keep_near(SV, SF, np.vstack(anchors) if anchors else np.zeros((0, 3)), params.keep_near * h)
    return SV, SF


def open_lone_loops(models, pres, keep, cut, SV, SF, h, params: FusionParams):
    """Open a hole for every loop that has no partner, where the surface it faces allows.

    A junction loop with no cut loop near it ends against a receiver that the attached
    part only touches (a tail on a back): the receiver's faces under it are removed. A cut
    loop with no junction loop faces a junction piece that ended short (a thin part lost
    between voxels): that piece's faces under it are removed. A junction piece joined to
    nothing is dropped. The stitch then pairs the new holes like any other. ``cut`` is
    :func:`cut_loops` of ``keep``.

    Returns
    -------
    the new keep masks, junction faces SF and the number of holes opened
    """
    L_pts = [models[mi].mesh.positions[loop] for mi, loop in cut]
    C_loops = junction_loops(SF)
    _, lone_l, lone_c = _pair(L_pts, [SV[c] for c in C_loops], h, params)
    pinholes = {j for j in lone_c if is_pinhole(SV[C_loops[j]], h, params)}     # filled by the stitch
    lone_c = [j for j in lone_c if j not in pinholes]
    keep = [k.copy() for k in keep]
    holes = 0
    opened: set[int] = set()
    for j in lone_c:
        best = None
        for mi, (m, p) in enumerate(zip(models, pres)):
            faces = np.nonzero(keep[mi] & (p.decided < 0))[0]
            patch = shadow(m.mesh.positions, p.tris[faces], SV[C_loops[j]], params.shadow_reach * h,
                           params.shadow_margin * h)
            if patch.any():
                d = float(np.linalg.norm(m.mesh.positions[p.tris[faces[patch]]].mean(axis=(0, 1)) - SV[C_loops[j]].mean(0)))
                if best is None or d < best[0]:
                    best = (d, mi, faces[patch])
        if best is not None:
            keep[best[1]][best[2]] = False
            holes += 1
            opened.add(j)
    # A junction piece none of whose loops has a partner or a hole (pinholes aside) is a
    # speck the trim left near a preserved surface: drop it rather than cap it.
    if len(SF):
        comp = face_components(SF, len(SV))
        vcomp = np.full(len(SV), -1)
        vcomp[SF.ravel()] = np.repeat(comp, 3)
        joined = {int(vcomp[C_loops[j][0]]) for j in range(len(C_loops))
                  if (j not in lone_c and j not in pinholes) or j in opened}
        loose = {int(vcomp[c[0]]) for c in C_loops} - joined
        if loose:
            SF = SF[~np.isin(comp, list(loose))]
    for i in lone_l:
        patch = shadow(SV, SF, L_pts[i], params.pair * h, params.shadow_margin * h)
        if patch.any():
            SF = SF[~patch]
            holes += 1
    return keep, SF, holes


def is_pinhole(points: np.ndarray, h: float, params: FusionParams) -> bool:
    """Whether a loop (k, 3) is no wider than ``pinhole`` h: a lone junction loop that small
    is a pinhole the marching cubes left in the junction, not an end to join."""
    return loop_width(points) <= params.pinhole * h


def _pair(L_pts, C_pts, h, params: FusionParams):
    return pair_loops(L_pts, C_pts, params.pair_step * h, params.pair * h, params.pair_ratio)


def stitch(names, models, pres, keep, SV, SF, h, params: FusionParams, holes: int = 0) -> Surface:
    """The preserved faces of every model and the junction (SV, SF) joined into one Surface:
    each cut loop lofted to its junction loop, lone loops fanned."""
    pos, tris, fmodel, fsrc, vmodel, vsrc, remaps = assemble(models, keep)
    welded_to_out: list[dict] = []
    for m, p, remap in zip(models, pres, remaps):
        w2o = {}
        for v in np.nonzero(remap >= 0)[0]:
            w2o.setdefault(int(p.canon[v]), int(remap[v]))
        welded_to_out.append(w2o)
    cut = cut_loops(models, pres, keep)
    L_loops = [np.array([welded_to_out[mi][int(v)] for v in loop]) for mi, loop in cut]
    L_pts = [models[mi].mesh.positions[loop] for mi, loop in cut]
    P = np.vstack(pos) if pos else np.zeros((0, 3))
    n_p = len(P)
    C_loops = [c + n_p for c in junction_loops(SF)]
    allV = np.vstack([P, SV]) if len(SV) else P
    pairs, lone_l, lone_c = _pair(L_pts, [allV[c] for c in C_loops], h, params)
    small = {j for j in lone_c if is_pinhole(allV[C_loops[j]], h, params)}
    pinholes = [C_loops[j] for j in sorted(small)]
    lone_c = [j for j in lone_c if j not in small]
    new_tris = [SF + n_p] if len(SF) else []
    flipped = 0
    for i, j in pairs:
        L, C = L_loops[i], C_loops[j]
        if loop_area_vector(allV[L]) @ loop_area_vector(allV[C]) > 0:      # same direction: the junction piece is inside out; keep P's winding
            C = C[::-1]
            flipped += 1
        new_tris.append(loft(L, C, allV[L], allV[C]))
    extra = []
    for loop in [L_loops[i] for i in lone_l] + [C_loops[j] for j in lone_c] + pinholes:
        new_tris.append(fan(loop, len(allV) + len(extra)))
        extra.append(allV[loop].mean(axis=0))
    if extra:
        allV = np.vstack([allV, np.array(extra)])
    junction_faces = np.vstack(new_tris) if new_tris else np.zeros((0, 3), dtype=np.int64)
    base_faces = np.vstack(tris) if tris else np.zeros((0, 3), dtype=np.int64)
    n_new = len(allV) - n_p
    s = Surface(allV, np.vstack([base_faces, junction_faces]).astype(np.int64), names,
                np.concatenate(fmodel + [np.full(len(junction_faces), -1)]),
                np.concatenate(fsrc + [np.full(len(junction_faces), -1)]),
                np.concatenate(vmodel + [np.full(n_new, -1)]).astype(np.int64),
                np.concatenate(vsrc + [np.full(n_new, -1)]).astype(np.int64), None)
    s.cut_loops = [(mi, pts) for (mi, _), pts in zip(cut, L_pts)]
    caps = len(lone_l) + len(lone_c)
    s.facts.update({"loops_cut": len(L_loops), "loops_junction": len(C_loops), "loops_paired": len(pairs),
                    "holes_opened": holes, "pinholes_filled": len(pinholes), "fallback_caps": caps,
                    "fallback_flipped": flipped})
    if caps or flipped:
        log.warning("junction: %d loops capped with a fan, %d strips flipped (see the report)", caps, flipped)
    return s
