"""The report's ``warnings`` (contract 3): everything a user should look at before shipping.

Each warning is ``{"code", "message", ...figures}``; the thresholds are ratios (of heights,
areas, vertex counts, the bounding-box diagonal), never lengths. The clean mixes of the
tests give none; each code has a test with a recipe made to trigger it.
"""

from __future__ import annotations

import numpy as np

from ..geometry import native
from ..geometry.edges import unique_ids, weld_by_position
from ..geometry.normals import face_areas_normals
from ..model import Model
from ..normalize import height
from .mesh import face_provenance, junction_faces

SCALE_RATIO = 3.0          # grafted models whose heights differ more than 3x
BURIED_FRACTION = 0.75     # more of the junction's area than this inside another input
BURIED_WINDING = 0.75      # "inside": generalized winding number above this
LOST_FRACTION = 0.5        # a part keeping under half the vertices it should
FAR_FIELD = 1e-5           # of the diagonal
STRETCH_FLOOR = 1.1        # a clip's mesh_stretch above max(this, its source's + STRETCH_MARGIN)
STRETCH_MARGIN = 0.05
JUNCTION_RATIO = 10.0      # junction faces over the faces the inputs blend there
# Issue 16's bounds on completed motion: feet that slide in contact by more than 0.1
# diagonals per second and 20 % of the driver's own feet's ground speed, a foot more than
# 0.5 % of the diagonal below its rest height, one part's area more than 1 % inside another.
FOOT_SLIDE, FOOT_SLIDE_SHARE = 0.1, 0.2
FOOT_BELOW = 0.005
SELF_INTERSECTION = 0.01


def _warn(code: str, message: str, **figures) -> dict:
    return {"code": code, "message": message, **figures}


def scale_warnings(plan) -> list[dict]:
    """``scale_mismatch``: a graft between models whose rest heights differ by more than 3x,
    with the donor scale that would match them (not for a donor scaled ``"auto"``)."""
    out = []
    for a in plan.recipe.actions:
        if a.source is None:
            continue
        t, s = a.target.model, a.source.model
        if plan.recipe.models[s].scale == "auto":
            continue            # chosen by the tool: the heights, or a like part's size
        ht, hs = height(plan.models[t]), height(plan.models[s])
        if ht <= 0 or hs <= 0 or max(ht / hs, hs / ht) <= SCALE_RATIO:
            continue
        spec = plan.recipe.models[s].scale
        match = float(spec) * ht / hs
        r = hs / ht
        units = next((f" ({u}?)" for k, u in ((100, "centimetres against metres"), (0.01, "metres against "
                      "centimetres"), (1000, "millimetres against metres"), (2.54, "inches against centimetres"))
                      if abs(np.log(r / k)) < np.log(1.5) and max(r, 1 / r) > SCALE_RATIO), "")
        out.append(_warn("scale_mismatch", f"{s} is {r:.3g} x the height of {t} it is grafted on "
                         f"(actions[{a.index}]){units}; \"scale\": {match:.3g} on {s} (on the command line "
                         f"--scale {s}={match:.3g}, or --scale {s}=auto) would match them",
                         model=s, target=t, height_ratio=r, suggested_scale=match))
    return out


def contact_warnings(plan) -> list[dict]:
    """``auto_contact``: a grafted part that touched nothing of its target, moved onto it."""
    return [_warn("auto_contact", c.message(), model=c.donor, target=c.target, gap=c.gap,
                  gap_edges=c.gap / c.edge, translation=[float(v) for v in c.translation])
            for c in plan.contacts]


def mesh_warnings(plan, surf, model: Model, mesh: dict, provenance=None) -> list[dict]:
    """``floating_body``, ``fallback_cap``, ``junction_oversized``, ``grid_coarsened``,
    ``buried_junction`` and ``part_mostly_lost`` from the measured ``mesh`` section and the output model
    (``provenance``: :func:`.mesh.face_provenance` of it, computed when not given)."""
    out = []
    if mesh.get("bodies", 1) > 1:
        out.append(_warn("floating_body", f"{mesh['bodies'] - 1} piece(s) of {mesh['floating_faces']} faces do not "
                         "touch the character's body (a part placed away from its graft, or left after a remove)",
                         bodies=mesh["bodies"], floating_faces=mesh["floating_faces"]))
    if mesh.get("fallback_caps", 0):
        out.append(_warn("fallback_cap", f"{mesh['fallback_caps']} junction loop(s) found no partner and were "
                         "capped with a flat fan", caps=mesh["fallback_caps"]))
    out += junction_warnings(mesh)
    f = surf.facts
    if f.get("voxel_nominal") and f["voxel"] > 1.001 * f["voxel_nominal"]:
        out.append(_warn("grid_coarsened", f"the fusion grid was coarsened to its cell budget: voxel "
                         f"{f['voxel']:.4g} instead of {f['voxel_nominal']:.4g} (a large fusion region: check the "
                         "models' scales, or raise fusion.max_grid_cells)", voxel=f["voxel"],
                         nominal=f["voxel_nominal"]))
    if provenance is None:
        provenance = face_provenance(model.mesh.positions, model.mesh.triangles,
                                     [plan.models[n].mesh for n in surf.models])
    return out + _buried(plan, surf, model, provenance[0]) + _lost(plan, surf, model, *provenance)


def junction_warnings(mesh: dict) -> list[dict]:
    """``junction_oversized``: a junction of more than ``JUNCTION_RATIO`` x as many faces as
    the inputs' faces it blends (``fuzzy_faces``: presence neither 0 nor 1 in the seam band)
    - the fusion built far more surface than the seam needs (a junction swallowing half the
    character, a runaway isosurface)."""
    j, need = mesh.get("junction_faces", 0), max(mesh.get("fuzzy_faces", 0), 1)
    if j <= JUNCTION_RATIO * need:
        return []
    return [_warn("junction_oversized", f"the junction has {j} faces, {j / need:.3g} x the {need} faces the inputs "
                  f"blend there (of {mesh.get('faces', 0)} in all): check the joints, the placement "
                  "(an offset or pose) and the scales", junction_faces=j, fuzzy_faces=need, ratio=j / need)]


def _buried(plan, surf, model: Model, fm: np.ndarray) -> list[dict]:
    """``buried_junction``: most of the junction's area inside another input's kept surface."""
    V, T = model.mesh.positions, model.mesh.triangles
    J = junction_faces(model)
    if not J.any():
        return []
    c = np.ascontiguousarray(V[T[J]].mean(axis=1))
    area = 0.5 * np.linalg.norm(face_areas_normals(V, T[J]), axis=1)
    out = []
    for mi, n in enumerate(surf.models):
        F = T[fm == mi]
        if not len(F):
            continue
        w = native.fast_winding_number(np.ascontiguousarray(V, dtype=np.float64), np.ascontiguousarray(F), c)
        inside = float(area[w > BURIED_WINDING].sum() / max(area.sum(), 1e-30))
        if inside > BURIED_FRACTION:
            out.append(_warn("buried_junction", f"{inside:.0%} of the junction lies inside {n}: the seam is hidden "
                             "(a fused joint deep inside the body? move the donor with a pose, or graft elsewhere)",
                             model=n, inside_fraction=inside))
    return out


def _lost(plan, surf, model: Model, fm: np.ndarray, fs: np.ndarray) -> list[dict]:
    """``part_mostly_lost``: a model keeps under half of the vertices its kept joints weigh."""
    out = []
    for mi, n in enumerate(surf.models):
        m = plan.models[n]
        canon = weld_by_position(m.mesh.positions)
        expected = len(unique_ids(canon[m.skin.weight_on(plan.geometry[n]) >= 0.5]))
        kept = len(unique_ids(canon[m.mesh.triangles[fs[fm == mi]]]))
        if expected and kept < LOST_FRACTION * expected:
            what = (f"{n} keeps none of the {expected} vertices its kept joints weigh: the part is gone (placed "
                    "inside the other model's body, thinner than the voxel, or blended away; check the graft "
                    "joints, its scale, or move it with an \"offset\")") if not kept else \
                (f"{n} keeps {kept} of the {expected} vertices its kept joints weigh: most of the part was "
                 "blended away (check the graft joints)")
            out.append(_warn("part_mostly_lost", what, model=n, kept=kept, expected=expected))
    return out


def animation_warnings(animations: list[dict]) -> list[dict]:
    """``far_field``: clips whose own part does not move exactly as in its source;
    ``mesh_stretch``: clips that stretch the skin more than their source clip does (by more
    than ``STRETCH_MARGIN``, and beyond ``STRETCH_FLOOR``): limbs pulled apart, stilts;
    and issue 16's bounds, one warning each listing every clip over it: ``foot_slide``,
    ``foot_below_ground``, ``self_intersection``."""
    out = [_warn("far_field", f"{a['name']}: the clip's own part deviates from its source by "
                 f"{a['far_field_error']:.2g} of the diagonal", clip=a["name"], far_field_error=a["far_field_error"])
           for a in animations if a["far_field_error"] > FAR_FIELD]
    for a in animations:
        limit = max(STRETCH_FLOOR, a.get("source_mesh_stretch", 1.0) + STRETCH_MARGIN)
        if a.get("mesh_stretch", 1.0) > limit:
            out.append(_warn("mesh_stretch", f"{a['name']}: edges stretch to {a['mesh_stretch']:.3g} x their rest "
                             f"length (the source clip: {a['source_mesh_stretch']:.3g} x): a completed limb pulled "
                             "apart", clip=a["name"], mesh_stretch=a["mesh_stretch"],
                             source_mesh_stretch=a["source_mesh_stretch"]))
    return out + motion_warnings(animations)


def motion_warnings(animations: list[dict]) -> list[dict]:
    """Issue 16's bounds over every clip, one warning per code with the clips over it and the
    worst figure: completed feet that slide (or lag behind the body: the sign says which),
    go below the ground, or parts that pass through each other."""
    def slide(a):
        return abs(a.get("foot_slide", 0.0))
    # (code, the clip's figure, its bound, what it means, its unit)
    rules = [("foot_slide", slide, lambda a: max(FOOT_SLIDE, FOOT_SLIDE_SHARE * a.get("driver_foot_speed", 0.0)),
              "completed feet slide in contact by more than 0.1 diag/s and 20 % of the driver's ground speed", "diag/s"),
             ("foot_below_ground", lambda a: a.get("foot_below_ground", 0.0), lambda a: FOOT_BELOW,
              "a completed foot goes more than 0.5 % of the diagonal below its rest height", "of the diagonal"),
             ("self_intersection", lambda a: a.get("self_intersection", 0.0), lambda a: SELF_INTERSECTION,
              "over 1 % of a part's area passes into another part", "of its area")]
    out = []
    for code, figure, bound, what, unit in rules:
        clips = [a for a in animations if figure(a) > bound(a)]
        if clips:
            worst = max(clips, key=figure)
            out.append(_warn(code, f"{len(clips)} of {len(animations)} clips: {what} (worst: {worst['name']}, "
                             f"{figure(worst):.3g} {unit})", clips=[a["name"] for a in clips],
                             worst_clip=worst["name"], worst=figure(worst)))
    return out
