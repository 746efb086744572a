"""Surface fusion: one mesh M_R from the plan's inputs (paper section 6).

:func:`fuse` is the chain of the section's steps, one module each: presence and the fusion
region (:mod:`.presence`), the inputs' signed fields and their blend (:mod:`.field`), the
preserved faces (:mod:`.preserve`), the isosurface cut off them (:mod:`.cut`), the stitch
of its loops to theirs (:mod:`.stitch`) and the junction's remesh (:mod:`.junction`). Every
threshold is a field of :class:`~skinmixer.options.FusionParams`, a multiple of the voxel h.
"""

from __future__ import annotations

import logging
import time

import numpy as np

from ..errors import SkinmixerError
from ..options import FusionParams
from .cut import cut_isosurface
from .field import Samples, blend, grid, model_fields, relations, sample
from .junction import remesh_junction, split_seam
from .presence import fusion_region, fuzzy_faces, model_presence, presence_base
from .preserve import half_lines, preserved_faces
from .preview import preview
from .stitch import cut_loops, keep_reaching, open_lone_loops, stitch
from .surface import Surface

__all__ = ["FusionParams", "Surface", "fuse", "preview"]
log = logging.getLogger("skinmixer.fusion")


def fuse(plan, progress=None, params: FusionParams | None = None) -> Surface:
    """Build M_R from a plan; ``progress(step, done, total)`` is called during the long
    steps; ``params`` default to the recipe's ``fusion`` options."""
    params = params or plan.recipe.fusion
    timings: dict[str, float] = {}
    t0 = t = time.perf_counter()

    def lap(step):
        nonlocal t
        now = time.perf_counter()
        timings[step] = now - t
        t = now

    names = list(plan.order)
    models = [plan.models[n] for n in names]
    # Presence, first without the region, to find the fuzzy faces that define it.
    bases = [presence_base(m, plan.geometry[n], params) for n, m in zip(names, models)]
    pres = [model_presence(m, plan.geometry[n], None, params, b) for n, m, b in zip(names, models, bases)]
    fused = np.array([plan.skeleton.bind_matrices[j, :3, 3] for j, o in enumerate(plan.origins) if len(o) > 1]).reshape(-1, 3)
    region, h = fusion_region(models, pres, fused, params)
    fuzzy = sum(int(fuzzy_faces(p).sum()) for p in pres)
    if region is None:
        return _whole_pieces(names, models, pres, h, params, timings, t0, bases)
    pres = [model_presence(m, plan.geometry[n], region, params, b) for n, m, b in zip(names, models, bases)]
    lap("presence")
    union, linked = relations(plan.recipe.actions, names)
    fields = model_fields(names, models, pres, union, linked)
    pts, dims, h_grid = grid(region[0], region[1], h, params.max_grid_cells)
    nominal = h
    if h_grid > h:
        # Every later threshold is relative to the voxel actually used, or trims and loop
        # pairing work at a scale the isosurface cannot resolve.
        log.info("fusion grid coarsened: voxel %.4g instead of %.4g", h_grid, h)
        h = h_grid
    delta = blend(sample(fields, pts, band=params.band * h, dims=dims), union, params.reach * h, linked)
    lap("field")
    lines = np.concatenate([half_lines(m, p) for m, p in zip(models, pres)])
    keep = [preserved_faces(i, models, pres, fields, union, linked, region, h, params, lines) for i in range(len(models))]
    lap("faces")
    MV, MF, SV, SF = cut_isosurface(delta, pts, dims, models, [k & (p.decided < 0) for k, p in zip(keep, pres)],
                                    h, params)
    lap("isosurface")
    cut = cut_loops(models, pres, keep)
    SV, SF = keep_reaching(models, pres, keep, cut, SV, SF, h, params)
    keep, SF, holes = open_lone_loops(models, pres, keep, cut, SV, SF, h, params)
    out = stitch(names, models, pres, keep, SV, SF, h, params, holes)
    if not len(out.triangles):
        raise SkinmixerError(f"{plan.recipe.name}: the mix keeps no geometry (every face of the kept parts was "
                             "blended away and the fused surface is empty); check the recipe's joints")
    lap("stitch")
    remesh_junction(out, MV, MF, h, params, progress)
    split_seam(out)
    lap("remesh")
    out.junction = _birth(fields, out)
    lap("birth")
    timings["total"] = time.perf_counter() - t0
    out.facts.update({"voxel": h, "voxel_nominal": nominal, "grid": list(dims), "fuzzy_faces": fuzzy,
                      "timings_s": {k: round(v, 4) for k, v in timings.items()}})
    out.presence = dict(zip(names, bases))
    return out


def _birth(fields, out: Surface) -> Samples:
    """The birth records (:class:`~.field.Samples`) of the junction's own vertices, the only
    ones the transfer blends (a preserved vertex, seam copies included, keeps its source's
    values): sampled there alone, the rest left empty (no source face)."""
    M, V = len(fields), len(out.positions)
    new = np.nonzero(out.vertex_model < 0)[0]
    s = sample(fields, out.positions[new])
    full = Samples(np.full((M, V), np.inf), np.zeros((M, V)), -np.ones((M, V), dtype=np.int64), np.zeros((M, V, 3)))
    full.dist[:, new], full.pres[:, new], full.face[:, new], full.bary[:, new] = s.dist, s.pres, s.face, s.bary
    return full


def _whole_pieces(names, models, pres, h, params, timings, t0, bases) -> Surface:
    """The surface when nothing blends: every piece was decided whole (kept or dropped), so
    the kept pieces are the output, closed where they were closed, with no junction."""
    keep = [p.decided == 1 for p in pres]
    out = stitch(names, models, pres, keep, np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64), h, params)
    if not len(out.triangles):
        raise SkinmixerError("the mix keeps no geometry (every piece of the inputs was removed); check the "
                             "recipe's joints")
    M, V = len(names), len(out.positions)
    out.junction = Samples(np.zeros((M, V)), np.zeros((M, V)), -np.ones((M, V), dtype=np.int64), np.zeros((M, V, 3)))
    timings["total"] = time.perf_counter() - t0
    out.facts.update({"voxel": h, "voxel_nominal": h, "grid": [0, 0, 0], "quad_pairs": 0,
                      "timings_s": {k: round(v, 4) for k, v in timings.items()}})
    out.presence = dict(zip(names, bases))
    return out
