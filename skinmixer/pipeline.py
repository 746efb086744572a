"""``skinmixer.mix``: run every stage on a recipe and collect the report (contract 3)."""

from __future__ import annotations

import hashlib
import logging
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import __version__
from .animation import carry_morph_tracks, complete_animations, frame_times
from .model import Mesh, Model
from .plan import load_models, make_plan
from .recipe import Recipe, load_recipe, parse_recipe
from .report import mesh_metrics, weight_metrics
from .skinning import global_transforms, local_poses, poses
from .surface import fuse
from .surface import preview as surface_preview
from .transfer import transfer

log = logging.getLogger("skinmixer")
MEASURED = ("vertices", "faces", "junction_faces", "preserved_faces", "open_seam_edges", "junction_min_angle_deg",
            "junction_quad_ratio", "components")


@dataclass
class Result:
    """The mixed character and its quality report."""

    model: Model
    report: dict = field(default_factory=dict)


def _as_recipe(recipe) -> Recipe:
    if isinstance(recipe, Recipe):
        return recipe
    if isinstance(recipe, dict):
        return parse_recipe(recipe, Path.cwd(), "<recipe>")
    return load_recipe(recipe)


def _check_animations(rec: Recipe, models: dict):
    if isinstance(rec.animations, list):
        for k, (m, c) in enumerate(rec.animations):
            names = [x.name for x in models[m].clips]
            if c not in names:
                raise rec.error(f"animations[{k}]", f"{m} has no clip {c!r} (clips: {', '.join(names) or 'none'})")


def mix(recipe, stage=None, preview: bool = False, progress=None) -> Result:
    """Mix the models of a recipe into one rigged, skinned, animated character.

    Parameters
    ----------
    recipe : Recipe, a recipe dict, or the path of a ``*.mix.json``
    stage : optional callback ``stage(name, seconds)`` after each stage (progress display)
    progress : optional callback ``progress(step, done, total)`` inside long stages
    preview : skip the fusion: the inputs' faces with presence >= 1/2, skinned and animated
        on S_R (the paper's quick preview, for iterating on a recipe)

    Returns
    -------
    Result with the output Model and the report dict (contract 3).
    """
    rec = _as_recipe(recipe)
    timings: dict[str, float] = {}
    t_all = time.perf_counter()

    def done(name, t):
        timings[name] = round(time.perf_counter() - t, 4)
        if stage:
            stage(name, timings[name])

    t = time.perf_counter()
    raw = load_models(rec)
    _check_animations(rec, raw)
    done("load", t)
    t = time.perf_counter()
    plan = make_plan(rec, raw)
    done("plan", t)
    t = time.perf_counter()
    surf = surface_preview(plan) if preview else fuse(plan, progress)
    done("surface", t)
    t = time.perf_counter()
    tr = transfer(plan, surf)
    done("weights", t)
    t = time.perf_counter()
    clips = complete_animations(plan)
    carry_morph_tracks(clips, plan, tr.morph_index)
    done("animations", t)
    mesh = Mesh(surf.positions, surf.triangles, tr.face_material, tr.normals, tr.uvs, tr.colors, tr.morph_targets)
    model = Model(rec.name, mesh, plan.skeleton, tr.skin, clips, tr.materials)
    t = time.perf_counter()
    anim_report = [] if preview else _animation_report(plan, surf, model)
    done("report", t)
    timings["total"] = round(time.perf_counter() - t_all, 4)
    report = {
        "skinmixer_version": __version__,
        "name": rec.name,
        "inputs": {n: {"path": str(s.path), "sha256": hashlib.sha256(Path(s.path).read_bytes()).hexdigest()}
                   for n, s in rec.models.items()},
        "timings_s": timings,
        "skeleton": {"joints": plan.skeleton.n_joints, "roots": int((plan.skeleton.parents < 0).sum()),
                     "bone_map": {m: {plan.models[m].skeleton.names[j]: [plan.skeleton.names[int(tg[j])],
                                                                          round(float(cf[j]), 6)]
                                      for j in range(len(tg))} for m, (tg, cf) in plan.bone_maps.items()}},
        # Stage bookkeeping first, then what report.py measures on the output itself wins.
        "mesh": {**{k: v for k, v in surf.stats.items() if k != "timings_s"},
                 **({} if preview else {k: v for k, v in mesh_metrics(model).items() if k in MEASURED})},
        "surface_timings_s": surf.stats["timings_s"],
        "weights": {**tr.stats, **weight_metrics(model)},
        "animations": anim_report,
    }
    return Result(model, report)


def _animation_report(plan, surf, model: Model) -> list[dict]:
    """Frames, far-field error and jitter ratio of every output clip (contract 3)."""
    out = []
    diag = float(np.linalg.norm(np.ptp(model.mesh.positions, axis=0))) or 1.0
    cache: dict = {}
    for clip in model.clips:
        src_name, clip_name = clip.name.split(".", 1)
        src = plan.models[src_name]
        sclip = src.clip(clip_name)
        times = clip.tracks[0].times if clip.tracks else np.array([0.0])
        mi = surf.models.index(src_name)
        driven = np.array([d == src_name for d in plan.drivers])
        # Far field: preserved vertices of the clip's model weighted only to its own joints.
        verts = np.nonzero(surf.vertex_model == mi)[0]
        ok = driven[model.skin.joints[verts]] | (model.skin.weights[verts] == 0)
        verts = verts[ok.all(axis=1)]
        err = 0.0
        if len(verts):
            sampled = times[:: max(1, len(times) // 6)]
            A = poses(model, clip, sampled, vertices=verts)
            B = poses(src, sclip, sampled, vertices=surf.vertex_source[verts])
            for a, b in zip(A, B):
                # Compare in the frame of the part's top joint: remove each side's rigid offset.
                a_c, b_c = a - a.mean(0), b - b.mean(0)
                u, _, vt = np.linalg.svd(b_c.T @ a_c)
                rot = u @ vt
                if np.linalg.det(rot) < 0:
                    u[:, -1] *= -1
                    rot = u @ vt
                err = max(err, float(np.abs(b_c @ rot - a_c).max()) / diag)
        out.append({"name": clip.name, "source": src_name, "frames": int(len(times)),
                    "far_field_error": err, "jitter_ratio": _jitter_ratio(plan, model, clip, driven, diag, cache)})
    return out


def _jitter_ratio(plan, model, clip, driven, diag, cache: dict) -> float:
    """Mean second difference (30 fps, over the bbox diagonal) of the global positions of the
    joints completed from other models, in the output clip, over the same for those joints
    in all frames of their own models' clips."""
    others = np.nonzero(~driven)[0]
    if not len(others) or not clip.tracks:
        return 1.0
    times = clip.tracks[0].times
    T, R, S = local_poses(model.skeleton, clip, times)
    P = global_transforms(model.skeleton, T, R, S)[:, others][:, :, :3, 3]   # (frames, joints, 3)
    out = np.linalg.norm(np.diff(P, n=2, axis=0), axis=2).mean() / diag if len(times) > 2 else 0.0
    vals = []
    for k in others:
        for o in plan.origins[k]:
            m = plan.models[o.model]
            if o.model not in cache:
                cache[o.model] = []
                for c in m.clips:
                    tt = frame_times(c)
                    if len(tt) >= 3:
                        T2, R2, S2 = local_poses(m.skeleton, c, tt)
                        cache[o.model].append(global_transforms(m.skeleton, T2, R2, S2)[:, :, :3, 3])
            j = m.skeleton.index(o.joint)
            vals += [np.linalg.norm(np.diff(G[:, j], n=2, axis=0), axis=1).mean() / diag for G in cache[o.model]]
    ref = float(np.mean(vals)) if vals else 0.0
    if ref <= 1e-12:
        return 1.0 if out <= 1e-12 else float("inf")
    return float(out / ref)
