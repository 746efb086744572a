"""The report of a mix (contract 3): what the stages did, and every figure measured on the
output model by :mod:`skinmixer.metrics`."""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np

from . import __version__
from .metrics import far_field_error, jitter_ratio, junction_faces, model_mesh_metrics, seam_band, weight_metrics
from .metrics.animation import (clip_stretches, foot_figures, frozen_fraction, mesh_stretch, part_motion,
                                pose_clip, source_frozen_fraction, stretch_edges)
from .memory import release
from .limb_clearance import Cleared
from .metrics.inputs import InputFigures
from .metrics.intersection import intersection_parts, self_intersection
from .metrics.guards import animation_warnings, contact_warnings, mesh_warnings, scale_warnings
from .metrics.mesh import face_provenance
from .transfer import weight_map
from .model import Model

# What the fusion stage did (its facts), reported beside the measured figures.
FUSION_FACTS = ("voxel", "voxel_nominal", "grid", "loops_cut", "loops_junction", "loops_paired", "holes_opened",
                "pinholes_filled", "fallback_caps", "fallback_flipped", "quad_pairs", "remesh_ops", "seam_vertices",
                "fuzzy_faces")


def skeleton_section(plan) -> dict:
    """Joint and root counts, every model's bone map {joint: [output joint, confidence]}, and
    per model a summary of the confidences of the joints the map had to guess (not copied or
    fused): {"guessed", "mean", "min"} (issue 15's ``bone_map_confidence``; 1 where none is)."""
    sk = plan.skeleton
    summary = {}
    for m, (tg, cf) in plan.bone_maps.items():
        kept = plan.kept[m]
        guessed = np.asarray(cf)[~kept] if len(cf) else np.zeros(0)
        summary[m] = {"guessed": int(len(guessed)), "mean": round(float(guessed.mean()), 4) if len(guessed) else 1.0,
                      "min": round(float(guessed.min()), 4) if len(guessed) else 1.0}
    return {"joints": sk.n_joints, "roots": int((sk.parents < 0).sum()),
            "bone_map": {m: {plan.models[m].skeleton.names[j]: [sk.names[int(tg[j])], round(float(cf[j]), 6)]
                             for j in range(len(tg))} for m, (tg, cf) in plan.bone_maps.items()},
            "bone_map_confidence": summary}


def mesh_section(plan, surf, model: Model, provenance=None, figures: InputFigures | None = None) -> dict:
    """The stage's facts and the mesh metrics of the output (contract 3's ``mesh``);
    ``figures``: the inputs' own, when already started (:class:`~.metrics.inputs.InputFigures`)."""
    if surf.facts.get("preview"):
        return {"preview": True, "vertices": model.mesh.n_vertices, "faces": model.mesh.n_faces,
                "preserved_faces": model.mesh.n_faces, "junction_faces": 0, "open_seam_edges": None}
    facts = {k: surf.facts[k] for k in FUSION_FACTS if k in surf.facts}
    inputs = {n: plan.models[n].mesh for n in surf.models}
    provenance = provenance if provenance is not None else output_provenance(plan, surf, model)
    topo = figures.topology(list(inputs)) if figures is not None else None
    return {**facts, **model_mesh_metrics(model, inputs, surf.facts["voxel"], plan.recipe.fusion, provenance,
                                          _bodies(surf, model), topo),
            **seam_band(plan, model, junction_faces(model), provenance, list(surf.models), surf.presence)}


def _bodies(surf, model: Model):
    """The placement check's contact bodies where they were found on this very mesh."""
    if surf.bodies is None:
        return None
    V, T, tol, body = surf.bodies
    same = (V.shape == model.mesh.positions.shape and T.shape == model.mesh.triangles.shape
            and tol == surf.facts["voxel"] and np.array_equal(T, model.mesh.triangles)
            and np.array_equal(V, model.mesh.positions))
    return body if same else None


def animation_section(plan, surf, model: Model, provenance=None, cleared: dict | None = None,
                      figures: InputFigures | None = None, stretch: bool = True,
                      limbs: Cleared | None = None) -> list[dict]:
    """Frames, far-field error and jitter ratio of every output clip (contract 3); ``figures``:
    the inputs' own, when already started (:class:`~.metrics.inputs.InputFigures`); without
    ``stretch``, ``mesh_stretch`` is left None for the caller (:func:`clip_stretches`);
    ``limbs``: the limb clearance's turns (whose joints the far field leaves out) and its
    measure of each clip's ``self_intersection``, taken as it is."""
    out = []
    figures = figures if figures is not None else InputFigures(plan, background=False)
    diag = float(np.linalg.norm(np.ptp(model.mesh.positions, axis=0))) or 1.0
    names = list(surf.models)
    fm, fs = provenance if provenance is not None else output_provenance(plan, surf, model)
    cache: dict = {}
    frozen_cache: dict = {}
    motion_cache: dict = {}
    copied: dict = {}
    out_edges = stretch_edges(model) if stretch else None
    limbs = limbs if limbs is not None else Cleared()
    parts = limbs.parts if limbs.parts is not None else (intersection_parts(model, fm) if model.clips else None)
    for clip in model.clips:
        src_name, clip_name = clip.name.split(".", 1)
        src = plan.models[src_name]
        if src_name not in copied:
            copied[src_name] = _copied_vertices(plan, model, src_name, names.index(src_name), fm, fs)
        verts, src_verts = copied[src_name]
        source_joint = -np.ones(plan.skeleton.n_joints, dtype=np.int64)
        index = {n: j for j, n in enumerate(src.skeleton.names)}
        for k, origins in enumerate(plan.origins):
            mine = [o for o in origins if o.model == src_name]
            if plan.drivers[k] == src_name and mine:
                source_joint[k] = index[mine[0].joint]
        times = clip.tracks[0].times if clip.tracks else np.array([0.0])
        driven = source_joint >= 0
        posed: dict = {}          # this clip's poses, shared by its figures
        turned = limbs.turns.get(clip.name, {"deg": 0.0, "joints": []})
        # A joint the limb clearance turned no longer takes its rotation from the clip:
        # contract 3's far field is over the joints that do.
        own = source_joint.copy()
        own[[model.skeleton.names.index(n) for n in turned["joints"]]] = -1
        out.append({"name": clip.name, "source": src_name, "frames": int(len(times)),
                    "far_field_error": far_field_error(model, clip, src, src.clip(clip_name), own, verts,
                                                       src_verts, diag),
                    "jitter_ratio": jitter_ratio(plan, model, clip, driven, diag, cache, posed),
                    **part_motion(plan, model, clip, driven, diag, motion_cache, posed),
                    **foot_figures(plan, model, clip, driven, diag, motion_cache, posed),
                    "self_intersection": limbs.shares[clip.name] if clip.name in limbs.shares else
                    self_intersection(model, clip, parts, pose_clip(model.skeleton, clip, times, posed)[3]),
                    "clearance_deg": (cleared or {}).get(clip.name, 0.0),
                    "limb_clearance_deg": turned["deg"], "cleared_joints": list(turned["joints"]),
                    "mesh_stretch": mesh_stretch(model, clip, edges=out_edges) if stretch else None,
                    "source_mesh_stretch": _source_stretch(figures, names, src_name, clip_name),
                    "frozen_fraction": frozen_fraction(model, clip, np.nonzero(~driven)[0], posed=posed),
                    "source_frozen_fraction": source_frozen_fraction(plan, np.nonzero(~driven)[0], frozen_cache)})
    return out


def _copied_vertices(plan, model: Model, name: str, mi: int, fm: np.ndarray, fs: np.ndarray):
    """(k,) output vertices copied verbatim from model ``name`` (index ``mi``) and (k,) their
    source vertices, once per model (every clip of that model asks)."""
    src = plan.models[name]
    faces = np.nonzero(fm == mi)[0]
    verts, first = np.unique(model.mesh.triangles[faces].ravel(), return_index=True)
    src_verts = src.mesh.triangles[fs[faces]].ravel()[first]
    # A vertex whose artist weights reach a joint the mix removed (kept beside the seam
    # band) had that weight remapped: it cannot move as in its source, and is left out.
    sw, sj = src.skin.weights[src_verts], src.skin.joints[src_verts]
    whole = ((sw <= 0) | plan.kept[name][sj]).all(axis=1)
    return verts[whole], src_verts[whole]


def _source_stretch(figures: InputFigures, names: list[str], src_name: str, clip_name: str) -> float:
    """What the inputs themselves stretch: the clip's model in its own clip, and every other
    model in the most stretching of its own clips (its completed part plays their frames)."""
    out = figures.stretch(src_name, clip_name)
    for m in names:
        most = figures.most_stretch(m) if m != src_name else None
        if most is not None:
            out = max(out, most)
    return out


def output_provenance(plan, surf, model: Model):
    """Input model and source face of every output face (the verbatim ones), found once."""
    return face_provenance(model.mesh.positions, model.mesh.triangles, [plan.models[n].mesh for n in surf.models])


def build_report(plan, surf, transferred, model: Model, timings: dict, cleared: dict | None = None,
                 figures: InputFigures | None = None, limbs: Cleared | None = None, provenance=None) -> dict:
    """The whole report of a mix; ``timings`` are the pipeline's per-stage seconds, ``cleared``
    the clearance stage's {clip: degrees} (:mod:`skinmixer.clearance`), ``figures`` the
    inputs' own, when started early (:class:`~.metrics.inputs.InputFigures`), ``limbs`` what
    the limb clearance did and measured (:mod:`skinmixer.limb_clearance`), ``provenance``
    the output faces' (:func:`face_provenance`), when already found."""
    rec = plan.recipe
    preview = bool(surf.facts.get("preview"))
    inputs = {n: plan.models[n] for n in surf.models}
    maps = {n: weight_map(plan, n) for n in surf.models}
    prov = provenance if provenance is not None else output_provenance(plan, surf, model)
    if preview:
        mesh, animations = mesh_section(plan, surf, model, prov), []
    else:
        figures = figures if figures is not None and figures.of(plan) else InputFigures(plan, bool(model.clips), False)
        # The two sections share nothing they change: the clips' figures on a second thread
        # while this one measures the mesh, then the clips' stretch (numpy's sorts release the
        # interpreter, so two cores share the report's costs). Both sections' arrays are alive
        # at once: the whole-mesh passes work in blocks and on int64 keys to keep that under
        # issue 17's 1 KB per input triangle (the 922k-triangle centaur: 841 MiB).
        from concurrent.futures import ThreadPoolExecutor
        with ThreadPoolExecutor(max_workers=1) as pool:
            clips = pool.submit(animation_section, plan, surf, model, prov, cleared or {}, figures, False, limbs)
            mesh = mesh_section(plan, surf, model, prov, figures)
            stretches = clip_stretches(model)
            animations = clips.result()
        for a in animations:
            a["mesh_stretch"] = stretches[a["name"]]
        figures.close()
        release()                    # the two threads' freed arrays, before the warnings' checks
    warnings = scale_warnings(plan) + contact_warnings(plan)
    if not preview:
        warnings += mesh_warnings(plan, surf, model, mesh, prov) + animation_warnings(animations)
    return {
        "skinmixer_version": __version__,
        "name": rec.name,
        "inputs": {n: {"path": str(s.path), "sha256": hashlib.sha256(Path(s.path).read_bytes()).hexdigest()}
                   for n, s in rec.models.items()},
        "timings_s": timings,
        "skeleton": skeleton_section(plan),
        "mesh": mesh,
        "surface_timings_s": surf.facts["timings_s"],
        "weights": {**weight_metrics(model, inputs, maps, prov),
                    "fallback_vertices": transferred.stats["fallback_vertices"]},
        "animations": animations,
        "warnings": warnings,
    }
