"""``skinmixer.mix``: run every stage on a recipe and collect the report (contract 3)."""

from __future__ import annotations

import dataclasses
import logging
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .animation import carry_morph_tracks, check_budget, complete_animations
from .burial import RestBody
from .clearance import clear_intersections
from .errors import GltfError
from .outputs import stop_if_signalled
from .fusion import Surface, fuse
from .fusion import preview as surface_preview
from .gltf import read
from .limb_clearance import clear_limbs, limb_roots
from .model import Mesh, Model
from .placement import apart_grafts
from .plan import Plan, make_plan
from .recipe import Recipe, RecipeError, load_recipe, parse_recipe, suggest
from .memory import release
from .metrics.inputs import InputFigures
from .report import build_report, output_provenance
from .transfer import transfer

log = logging.getLogger("skinmixer")


@dataclass
class Result:
    """The mixed character, its quality report, and the plan and fused surface it came from."""

    model: Model
    report: dict = field(default_factory=dict)
    plan: Plan | None = None            # the stages' data, for callers that inspect a mix
    surface: Surface | None = None


def _as_recipe(recipe) -> Recipe:
    if isinstance(recipe, Recipe):
        return recipe
    if isinstance(recipe, dict):
        return parse_recipe(recipe, Path.cwd(), "<recipe>")
    return load_recipe(recipe)


def load_models(rec: Recipe) -> dict[str, Model]:
    """Read every model of the recipe; an unreadable file is an error naming its recipe field."""
    models = {}
    for name, spec in rec.models.items():
        try:
            models[name] = read(spec.path)
        except GltfError as e:
            raise RecipeError(rec.origin, f"models.{name}.path", str(e)) from None
    return models


def plan_recipe(recipe) -> Plan:
    """The plan of a recipe (a Recipe, a dict or a path): its models read, then planned."""
    rec = _as_recipe(recipe)
    raw = load_models(rec)
    _check_animations(rec, raw)          # what mix would refuse, plan refuses too
    return make_plan(rec, raw)


def _check_animations(rec: Recipe, models: dict):
    if isinstance(rec.animations, list):
        for k, (m, c) in enumerate(rec.animations):
            names = [x.name for x in models[m].clips]
            if c not in names:
                raise rec.error(f"animations[{k}]", f"{m} has no clip {c!r}{suggest(c, names)} "
                                                    f"(clips: {', '.join(names) or 'none'})")


def _join_apart_grafts(rec: Recipe, raw: dict, plan, surf, progress):
    """Fuse once more, with the moves of :func:`~skinmixer.placement.apart_grafts` added to
    the actions' offsets, where a graft's part ended a body of its own (once: a part that
    still does not join is reported as floating)."""
    moves = [(i, c) for i, c in apart_grafts(plan, surf) if rec.models[c.donor].contact]
    if not moves:
        return plan, surf
    actions = list(rec.actions)
    for i, c in moves:
        a = actions[i]
        actions[i] = dataclasses.replace(a, offset=tuple(float(v) for v in np.add(a.offset, c.translation)))
        log.info("%s", c.message())
    plan = make_plan(dataclasses.replace(rec, actions=actions), raw)
    plan.contacts += [c for _, c in moves]
    return plan, fuse(plan, progress)


def _parts_below(plan) -> dict[int, str]:
    """{fused joint: the model whose part hangs below it (its children's)} (clearance)."""
    out = {}
    for k, origins in enumerate(plan.origins):
        if len(origins) > 1:
            kids = [plan.origins[c][0].model for c in np.nonzero(plan.skeleton.parents == k)[0]
                    if len(plan.origins[c]) == 1]
            if kids:
                out[k] = max(set(kids), key=kids.count)
    return out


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
        stop_if_signalled()          # a SIGTERM lost inside a stage stops the mix here
        release()                    # the stage's freed arrays back to the system
        timings[name] = round(time.perf_counter() - t, 4)
        if stage:
            stage(name, timings[name])

    t = time.perf_counter()
    raw = load_models(rec)
    _check_animations(rec, raw)
    done("load", t)
    t = time.perf_counter()
    plan = make_plan(rec, raw)
    check_budget(plan)               # before the fusion: a clip too long for the budget fails fast
    done("plan", t)
    figures = None
    clips_wanted = rec.animations != "none"
    try:
        t = time.perf_counter()
        surf = surface_preview(plan) if preview else fuse(plan, progress)
        if not preview:
            # The report's figures of the inputs alone, found on a thread from here on.
            figures = InputFigures(plan, clips=clips_wanted)
            plan, surf = _join_apart_grafts(rec, raw, plan, surf, progress)
            if not figures.of(plan):     # a re-plan: its inputs were placed anew
                figures.close()
                figures = InputFigures(plan, clips=clips_wanted)
        del raw                      # the plan holds what it needs of the inputs (issue 17: memory)
        done("surface", t)
        t = time.perf_counter()
        tr = transfer(plan, surf)
        done("weights", t)
        t = time.perf_counter()
        mesh = Mesh(surf.positions, surf.triangles, tr.face_material, tr.normals, tr.uvs, tr.colors, tr.morph_targets)
        model = Model(rec.name, mesh, plan.skeleton, tr.skin, [], tr.materials)
        body = None
        if rec.completion.burial > 0 and not preview and clips_wanted:
            body = RestBody(model, surf.face_model, surf.models)
        clips = complete_animations(plan, body=body)
        carry_morph_tracks(clips, plan, tr.morph_index)
        model.clips = clips
        cleared, limbs, prov = {}, None, None
        if clips and not preview:
            cleared = clear_intersections(model, surf.face_model, _parts_below(plan), rec.completion.clearance)
            c = rec.completion
            if max(c.limb_clearance, c.own_limb_clearance) > 0:
                owner = np.array([surf.models.index(o[0].model) if len(o) == 1 else -1 for o in plan.origins])
                prov = output_provenance(plan, surf, model)
                limbs = clear_limbs(model, prov[0], limb_roots(model.skeleton, owner), plan.drivers,
                                    c.limb_clearance, c.own_limb_clearance)
        done("animations", t)
        t = time.perf_counter()
        report = build_report(plan, surf, tr, model, timings, cleared, figures, limbs, prov)
        for w in report["warnings"]:
            log.warning("%s: %s", w["code"], w["message"])
        done("report", t)
        timings["total"] = round(time.perf_counter() - t_all, 4)
        return Result(model, report, plan, surf)
    finally:
        if figures is not None:
            figures.close()
