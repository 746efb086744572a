"""Recipes: which models to mix and how (contract 1 of ARCHITECTURE.md), parsed and checked.

A recipe is checked in two passes: :func:`parse_recipe` checks its shape (types, known
operations, model names), :func:`check_recipe` checks it against the loaded skeletons
(joints exist - with the closest names suggested -, no action inside a subtree an earlier
action removed, no cycle, no action on a root that would leave nothing). Every error is a
:class:`RecipeError` naming the recipe file and field, e.g. ``actions[1].target``.
"""

from __future__ import annotations

import difflib
import json
import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

from .errors import SkinmixerError
from .options import BoneMapOptions, Completion, FusionParams, parse_options

OPS = ("replace", "attach", "remove", "detach")
GRAFTS = ("replace", "attach")


class RecipeError(SkinmixerError):
    """A recipe is malformed or does not fit its models."""

    def __init__(self, where: str, field_: str, message: str):
        self._args = (where, field_, message)
        self.field = field_
        super().__init__(f"{where}: {field_}: {message}" if field_ else f"{where}: {message}")


@dataclass(frozen=True)
class JointRef:
    model: str
    joint: str

    def __str__(self):
        return f"{self.model}:{self.joint}"


@dataclass
class ModelSpec:
    """One input: its file, a scale (a number, or ``"auto"`` for the first model's height),
    an optional pose (per-joint rest rotations as XYZ Euler degrees, x applied first) and an
    optional offset: a translation of a grafted model from where its fused joint lands, in the
    receiver's units (to pull a part out of a body, or onto it); ``contact`` (default true)
    moves a grafted part that touches nothing onto what it is grafted on (see
    :mod:`skinmixer.contact`)."""

    name: str
    path: Path
    scale: float | str = 1.0
    pose: dict[str, tuple[float, float, float]] = field(default_factory=dict)
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    contact: bool = True


@dataclass
class Action:
    """One skeleton edit. ``source`` is None for remove / detach."""

    op: str
    target: JointRef
    source: JointRef | None = None
    include_parent: bool = False
    blend: str = "blend"       # replace only: "blend" (paper Eq. 1) or "union" (min)
    index: int = 0             # position in the recipe, for messages
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)   # replace / attach: moves this graft's part


@dataclass
class Recipe:
    name: str
    models: dict[str, ModelSpec]
    actions: list[Action]
    animations: str | list[tuple[str, str]] = "all"
    origin: str = "<recipe>"
    completion: Completion = field(default_factory=Completion)
    fusion: FusionParams = field(default_factory=FusionParams)
    bone_map: BoneMapOptions = field(default_factory=BoneMapOptions)
    data: dict | None = field(default=None, repr=False, compare=False)   # the JSON it was parsed from

    def error(self, field_: str, message: str) -> RecipeError:
        return RecipeError(self.origin, field_, message)


def _joint_ref(rec: str, text, where: str, models, kind: str = "joint") -> JointRef:
    """``model:name`` (a joint, or a clip with ``kind="clip"``, which also takes the output's
    spelling ``model.clip``)."""
    if kind == "clip" and isinstance(text, str) and ":" not in text and text.split(".", 1)[0] in models:
        text = text.replace(".", ":", 1)
    if not isinstance(text, str) or text.count(":") < 1:
        raise RecipeError(rec, where, f"{json.dumps(text)} must look like \"model:{kind}\"")
    model, joint = text.split(":", 1)
    if model not in models:
        raise RecipeError(rec, where, f"unknown model {model!r} (models: {', '.join(models)})")
    if not joint:
        raise RecipeError(rec, where, f"the {kind} name is empty")
    return JointRef(model, joint)


def _number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def parse_recipe(data, base: Path, origin: str = "<recipe>") -> Recipe:
    """Check the shape of a recipe dict and build a :class:`Recipe`.

    Parameters
    ----------
    data : the decoded JSON
    base : folder that relative model paths are relative to
    origin : how errors name the recipe (its file name)
    """
    if not isinstance(data, dict):
        raise RecipeError(origin, "", "a recipe must be a JSON object")
    known = {"models", "actions", "animations", "completion", "fusion", "bone_map", "name"}
    for key in data:
        if key not in known:
            raise RecipeError(origin, key, f"unknown field (expected {', '.join(sorted(known))})")
    raw_models = data.get("models")
    if not isinstance(raw_models, dict) or not raw_models:
        raise RecipeError(origin, "models", "must be an object with at least one model")
    models = {name: _model_spec(origin, name, spec, base) for name, spec in raw_models.items()}
    raw_actions = data.get("actions", [])
    if not isinstance(raw_actions, list):
        raise RecipeError(origin, "actions", "must be an array")
    actions = [_action(origin, i, a, models) for i, a in enumerate(raw_actions)]
    if not actions:
        raise RecipeError(origin, "actions", "is empty: nothing to mix")
    anims = data.get("animations", "all")
    if anims in ("all", "none"):
        animations = anims
    elif isinstance(anims, list):
        animations = []
        for k, item in enumerate(anims):
            ref = _joint_ref(origin, item, f"animations[{k}]", models, "clip")
            animations.append((ref.model, ref.joint))
    else:
        raise RecipeError(origin, "animations", "must be \"all\", \"none\" or a list of \"model:clip\"")
    name = data.get("name", "mix")
    if not isinstance(name, str) or not name:
        raise RecipeError(origin, "name", "must be a non-empty string")
    opts = {key: _options(origin, cls, data.get(key, {}), key)
            for key, cls in (("completion", Completion), ("fusion", FusionParams), ("bone_map", BoneMapOptions))}
    rec = Recipe(name, models, actions, animations, origin, **opts, data=json.loads(json.dumps(data)))
    _check_graph(rec)
    return rec


def _model_spec(origin: str, name: str, spec, base: Path) -> ModelSpec:
    """One entry of ``models``: a path, or an object with path, scale, pose, offset, contact."""
    where = f"models.{name}"
    if not name or ":" in name:
        raise RecipeError(origin, where, "model names must be non-empty and contain no ':'")
    if isinstance(spec, str):
        spec = {"path": spec}
    if not isinstance(spec, dict):
        raise RecipeError(origin, where, "must be an object with a path")
    for key in spec:
        if key not in ("path", "scale", "pose", "offset", "contact"):
            raise RecipeError(origin, f"{where}.{key}", "unknown field (expected path, scale, pose, offset, contact)")
    path = spec.get("path")
    if not isinstance(path, str) or not path:
        raise RecipeError(origin, f"{where}.path", "is required (a glb / gltf file)")
    # "$SKINMIXER_ASSETS/fox.glb": shared recipes name asset folders by environment variable.
    expanded = os.path.expandvars(path)
    unset = re.search(r"\$\{?([A-Za-z_][A-Za-z0-9_]*)", expanded)
    if unset:
        raise RecipeError(origin, f"{where}.path", f"${unset.group(1)} is not set (it names the folder of {path!r})")
    path = expanded
    scale = spec.get("scale", 1.0)
    if not (scale == "auto" or (_number(scale) and 1e-6 <= scale <= 1e6)):
        raise RecipeError(origin, f"{where}.scale", f"{json.dumps(scale)} must be a number in [1e-6, 1e6] or \"auto\"")
    pose = spec.get("pose", {})
    if not isinstance(pose, dict):
        raise RecipeError(origin, f"{where}.pose", "must map joint names to [x, y, z] degrees")
    for joint, rot in pose.items():
        if not (isinstance(rot, list) and len(rot) == 3 and all(_number(v) for v in rot)):
            raise RecipeError(origin, f"{where}.pose.{joint}", "must be [x, y, z] Euler angles in degrees")
    offset = spec.get("offset", [0.0, 0.0, 0.0])
    if not (isinstance(offset, list) and len(offset) == 3 and all(_number(v) for v in offset)):
        raise RecipeError(origin, f"{where}.offset", "must be [x, y, z], a translation in the receiver's units")
    touch = spec.get("contact", True)
    if not isinstance(touch, bool):
        raise RecipeError(origin, f"{where}.contact", "must be true or false")
    p = Path(path)
    return ModelSpec(name, p if p.is_absolute() else base / p, scale,
                     {j: tuple(float(v) for v in r) for j, r in pose.items()}, tuple(float(v) for v in offset), touch)


def _action(origin: str, i: int, a, models: dict[str, ModelSpec]) -> Action:
    """``actions[i]``: op, target, source, include_parent, blend, offset."""
    where = f"actions[{i}]"
    if not isinstance(a, dict):
        raise RecipeError(origin, where, "must be an object")
    for key in a:
        if key not in ("op", "target", "source", "include_parent", "blend", "offset"):
            raise RecipeError(origin, f"{where}.{key}",
                              "unknown field (expected op, target, source, include_parent, blend, offset)")
    op = a.get("op")
    if op not in OPS:
        raise RecipeError(origin, f"{where}.op", f"{json.dumps(op)} is not one of {', '.join(OPS)}")
    target = _joint_ref(origin, a.get("target"), f"{where}.target", models)
    source = None
    if op in GRAFTS:
        if "source" not in a:
            raise RecipeError(origin, f"{where}.source", f"is required for {op}")
        source = _joint_ref(origin, a["source"], f"{where}.source", models)
        if source.model == target.model:
            raise RecipeError(origin, f"{where}.source", "must be in another model than the target")
    elif "source" in a:
        raise RecipeError(origin, f"{where}.source", f"{op} takes only a target")
    inc = a.get("include_parent", False)
    if not isinstance(inc, bool):
        raise RecipeError(origin, f"{where}.include_parent", "must be true or false")
    if inc and op not in GRAFTS:
        raise RecipeError(origin, f"{where}.include_parent", "only applies to replace and attach")
    blend = a.get("blend", "blend")
    if blend not in ("blend", "union"):
        raise RecipeError(origin, f"{where}.blend", f"{json.dumps(blend)} must be \"blend\" or \"union\"")
    if "blend" in a and op != "replace":
        raise RecipeError(origin, f"{where}.blend", "only applies to replace")
    offset = a.get("offset", [0.0, 0.0, 0.0])
    if not (isinstance(offset, list) and len(offset) == 3 and all(_number(v) for v in offset)):
        raise RecipeError(origin, f"{where}.offset", "must be [x, y, z], a translation in the receiver's units")
    if "offset" in a and op not in GRAFTS:
        raise RecipeError(origin, f"{where}.offset", "only applies to replace and attach")
    return Action(op, target, source, inc, blend, i, tuple(float(v) for v in offset))


def _options(origin: str, cls, raw, key: str):
    """One of the recipe's option objects (``completion``, ``fusion``, ``bone_map``)."""
    try:
        return parse_options(cls, raw, key)
    except ValueError as e:
        where, message = e.args[0]
        raise RecipeError(origin, where, message) from None


def load_recipe(path) -> Recipe:
    """Read and shape-check a ``*.mix.json`` file."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise RecipeError(str(p), "", "file not found") from None
    except (OSError, UnicodeDecodeError) as e:
        raise RecipeError(str(p), "", f"cannot read ({e.__class__.__name__})") from None
    try:
        data = json.loads(text)
    except ValueError as e:
        raise RecipeError(str(p), "", f"invalid JSON: {e}") from None
    except RecursionError:
        raise RecipeError(str(p), "", "JSON nested too deeply") from None
    return parse_recipe(data, p.parent, str(p))


def inline_recipe(paths: list[str], replace=(), attach=(), remove=(), detach=(), include_parent: bool = False,
                  scale=(), name: str = "mix") -> Recipe:
    """The recipe of the inline command-line form (model names are the file stems).

    ``replace`` / ``attach`` items are ``"model:joint=model:joint"`` (TARGET=SOURCE);
    ``remove`` / ``detach`` items are ``"model:joint"``; ``scale`` items ``"model=S"`` or
    ``"model=auto"``.
    """
    models: dict = {}
    for p in paths:
        stem = Path(p).stem
        if stem in models:
            raise RecipeError("command line", "models", f"two models are called {stem!r}")
        models[stem] = {"path": str(Path(p).resolve())}
    for item in scale:
        model, sep, value = item.partition("=")
        if not sep or model not in models:
            raise RecipeError("command line", "--scale", f"{item!r} must be MODEL=S or MODEL=auto with a known MODEL")
        try:
            models[model]["scale"] = value if value == "auto" else float(value)
        except ValueError:
            raise RecipeError("command line", "--scale", f"{value!r} is not a number") from None
    actions = []
    for op, items in (("replace", replace), ("attach", attach)):
        for item in items:
            target, sep, source = item.partition("=")
            if not sep:
                raise RecipeError("command line", f"--{op}", f"{item!r} must be TARGET=SOURCE (model:joint=model:joint)")
            actions.append({"op": op, "target": target, "source": source, "include_parent": include_parent})
    for op, items in (("remove", remove), ("detach", detach)):
        actions += [{"op": op, "target": item} for item in items]
    return parse_recipe({"models": models, "actions": actions, "name": name}, Path.cwd(), "command line")


def _check_graph(rec: Recipe):
    """Models must be linked into one character by graft actions, without cycles."""
    donors: dict[str, str] = {}
    for a in rec.actions:
        if a.op in GRAFTS:
            d, t = a.source.model, a.target.model
            if donors.get(d, t) != t:
                raise rec.error(f"actions[{a.index}].source", f"model {d!r} is already grafted onto {donors[d]!r}; "
                                                              "a donor goes onto one model")
            donors[d] = t
    for start in donors:
        seen, m = {start}, donors[start]
        while m in donors:
            if m in seen:
                raise rec.error("actions", f"models {' -> '.join(sorted(seen))} graft onto each other in a cycle")
            seen.add(m)
            m = donors[m]
    bases = [m for m in rec.models if m not in donors]
    if len(bases) > 1:
        raise rec.error(f"models.{bases[1]}", f"is not linked to {bases[0]!r} by a replace or attach: "
                                              "the models would not make one character")


def base_model(rec: Recipe) -> str:
    """The model every donor chain ends at (the receiver of the whole mix)."""
    donors = {a.source.model for a in rec.actions if a.op in GRAFTS}
    return next(m for m in rec.models if m not in donors)


def suggest(name: str, names: list[str]) -> str:
    close = difflib.get_close_matches(name, names, n=3, cutoff=0.5)
    if not close:
        lowered = [n for n in names if name.lower() in n.lower() or n.lower() in name.lower()]
        close = lowered[:3]
    return f"; did you mean {', '.join(repr(c) for c in close)}?" if close else ""


def check_recipe(rec: Recipe, skeletons: dict) -> None:
    """Check every joint reference against the loaded skeletons.

    Parameters
    ----------
    skeletons : {model name: Skeleton}
    """
    for m, spec in rec.models.items():
        for joint in spec.pose:
            if joint not in skeletons[m].names:
                raise rec.error(f"models.{m}.pose.{joint}",
                                f"unknown joint {joint!r} in {m}{suggest(joint, skeletons[m].names)}")
    removed: dict[str, dict[int, int]] = {m: {} for m in rec.models}   # joint -> action index that removed it
    grafted: dict[tuple, int] = {}      # (model, joint) -> the action grafting it
    edited: dict[tuple, int] = {}       # (model, joint) -> the first remove / replace / detach at it
    seen: dict[tuple, int] = {}
    for a in rec.actions:
        key = (a.op, a.target, a.source)
        if key in seen:
            raise rec.error(f"actions[{a.index}]", f"repeats actions[{seen[key]}]")
        seen[key] = a.index
        refs = [("target", a.target)] + ([("source", a.source)] if a.source else [])
        for fname, ref in refs:
            sk = skeletons[ref.model]
            where = f"actions[{a.index}].{fname}"
            if ref.joint not in sk.names:
                raise rec.error(where, f"unknown joint {ref.joint!r} in {ref.model}{suggest(ref.joint, sk.names)}")
            j = sk.names.index(ref.joint)
            if j in removed[ref.model]:
                raise rec.error(where, f"{ref} is inside a subtree already removed by actions[{removed[ref.model][j]}]")
        tsk = skeletons[a.target.model]
        t = tsk.names.index(a.target.joint)
        if a.op in ("replace", "remove") and tsk.parents[t] < 0:
            raise rec.error(f"actions[{a.index}].target", f"{a.op} at the root {a.target} would leave nothing of "
                                                          f"{a.target.model}; pick a joint below it")
        if a.op == "detach" and tsk.parents[t] < 0:
            raise rec.error(f"actions[{a.index}].target", f"detach at the root {a.target} keeps everything: nothing to do")
        if a.source is not None and a.include_parent:
            ssk = skeletons[a.source.model]
            if ssk.parents[ssk.names.index(a.source.joint)] < 0:
                raise rec.error(f"actions[{a.index}].include_parent", f"{a.source} is a root: it has no parent")
        # Contradictions: removing (or replacing, or detaching at) the very joint another
        # action grafts, in either order (attach dog:tail_01 then remove dog:tail_01).
        # Trimming inside a graft (its hand) stays allowed.
        kids = tsk.children()
        mine = [(a.target.model, t)] if a.op in ("replace", "remove", "detach") else []
        if a.source is not None:
            mine_src = (a.source.model, skeletons[a.source.model].names.index(a.source.joint))
            if mine_src in edited:
                raise rec.error(f"actions[{a.index}].source", f"{a.source} is the joint actions[{edited[mine_src]}] "
                                                              f"{rec.actions[edited[mine_src]].op}s")
            grafted.setdefault(mine_src, a.index)
        for ref in mine:
            if ref in grafted:
                raise rec.error(f"actions[{a.index}].target", f"{a.target} is the joint actions[{grafted[ref]}] "
                                                              "grafts; that action takes the whole part")
            edited.setdefault(ref, a.index)
        # What this action takes away from its model.
        if a.op in ("replace", "remove"):
            stack = list(kids[t])
            while stack:
                j = stack.pop()
                removed[a.target.model][j] = a.index
                stack.extend(kids[j])
