"""The mix plan: prepared inputs, the output skeleton S_R, and bone maps B_i (paper sections 4, 5).

:func:`make_plan` runs, in order: load and check the models named by the recipe;
normalize them (rest = bind, rotation-free binds, scale); apply user poses; move each
donor so that its fused joints land on their targets (section 4.1); decide which joints and
which weighted geometry of each model survive; build S_R with a birth record per joint;
and map every input joint onto S_R with a confidence (section 5).
"""

from __future__ import annotations

import logging
import re
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import shortest_path

from .contact import BRIDGE, TOUCH, contact
from .geometry.edges import face_edges, weld_by_position
from .model import Model, Skeleton
from .normalize import height, normalize
from .options import BoneMapOptions
from .posing import apply_pose, propagate_translations, translate_joints
from .recipe import GRAFTS, Action, JointRef, Recipe, base_model, check_recipe
from .transforms import decompose_matrix, invert_affine

log = logging.getLogger("skinmixer")
PART_PROPORTION = 2.0     # "scale": "auto" matches like parts whose sizes over their heights differ less


@dataclass
class Origin:
    """One input joint an output joint was made from."""

    model: str
    joint: str
    confidence: float = 1.0


@dataclass
class Plan:
    """Everything the geometry, weight and animation stages need to know about a mix.

    Attributes
    ----------
    recipe : Recipe
    models : {name: Model} prepared inputs (normalized, scaled, posed, positioned)
    skeleton : Skeleton, S_R (rest = bind; binds are pure translations except for joints
        copied from a squash-and-stretch joint, which keep their source's frame)
    origins : per output joint, the input joints it was made from (fused joints have two)
    kept : {model: (J_m,) bool} input joints present in S_R
    geometry : {model: (J_m,) bool} joints whose weighted geometry survives
    bone_maps : {model: ((J_m,) int output joint, (J_m,) float confidence)}
    base : the receiving model; order : models in positioning order (base first)
    drivers : per output joint, the model whose clips drive it (for a fused joint: the
        donor of a replace, the receiver of an attach)
    contacts : the parts moved to touch what they are grafted on (:class:`~skinmixer.contact.Contact`)
    """

    recipe: Recipe
    models: dict[str, Model]
    skeleton: Skeleton
    origins: list[list[Origin]]
    kept: dict[str, np.ndarray]
    geometry: dict[str, np.ndarray]
    bone_maps: dict[str, tuple[np.ndarray, np.ndarray]]
    base: str
    order: list[str] = field(default_factory=list)
    drivers: list[str] = field(default_factory=list)
    contacts: list = field(default_factory=list)


def _subtree(children: list[list[int]], j: int) -> list[int]:
    out, stack = [], [j]
    while stack:
        k = stack.pop()
        out.append(k)
        stack.extend(children[k])
    return out


def _fusion_node(sk: Skeleton, a: Action) -> int:
    s = sk.index(a.source.joint)
    return int(sk.parents[s]) if a.include_parent else s


def prepare_models(rec: Recipe, raw: dict[str, Model]) -> dict[str, Model]:
    """Normalize, scale (``"auto"``: see :func:`auto_scale`) and pose every input."""
    first = next(iter(rec.models))
    out: dict[str, Model] = {}
    for name, spec in rec.models.items():
        m = normalize(raw[name])
        if spec.scale == "auto":
            if name != first:
                k, why = auto_scale(rec, name, m, out)
                log.info("scale auto: %s x %.4g (%s)", name, k, why)
                m = normalize(m, k) if k != 1.0 else m
        elif spec.scale != 1.0:
            m = normalize(m, float(spec.scale))
        out[name] = apply_pose(m, spec.pose)
    return out


def auto_scale(rec: Recipe, name: str, model: Model, ready: dict[str, Model]) -> tuple[float, str]:
    """The factor ``"scale": "auto"`` gives model ``name`` (normalized, unscaled), and why.

    Where ``name`` replaces a part of a model already prepared and both joints name the
    same kind of part (``Head`` for ``Head``, ``UpperArm.L`` for ``upperarm_r``: the names
    equal once case, side and digits are set aside), the donated part's size (the diagonal
    of the vertices weighted mostly to its subtree) is matched to the replaced part's: a
    T-rex head the size of the head it replaces, not of a T-rex scaled to the human's
    height - provided the two parts are of like proportion to their bodies (within
    ``PART_PROPORTION``). Otherwise (an attach, a torso for a neck, a deer's antlered head
    for a robot's box) the rest-pose heights are matched to the first model's.
    """
    first = next(iter(rec.models))
    h, ref = height(model), height(ready[first])
    for a in rec.actions:
        if a.op != "replace" or a.source.model != name or a.target.model not in ready:
            continue
        if _part_kind(a.source.joint) != _part_kind(a.target.joint):
            continue
        target = ready[a.target.model]
        mine, theirs = _part_size(model, a.source.joint), _part_size(target, a.target.joint)
        if mine <= 0 or theirs <= 0 or h <= 0 or height(target) <= 0:
            continue
        # Parts of very different proportions to their bodies (a deer's head with its ears
        # and antlers for a robot's head box) are not the same part: heights decide.
        proportion = (mine / h) / (theirs / height(target))
        if max(proportion, 1 / proportion) <= PART_PROPORTION:
            return theirs / mine, f"its {a.source.joint} matched to the size of {a.target.model}:{a.target.joint}"
    if h <= 0 or ref <= 0:
        return 1.0, "no height to match"
    return ref / h, f"its height matched to {first}'s"


def _part_kind(joint: str) -> str:
    """A joint name without rig prefix, side, digits, case or separators: ``mixamorig:LeftArm``
    -> ``arm``, ``UpperArm.L`` and ``upperarm_r`` -> ``upperarm``."""
    n = joint.rsplit(":", 1)[-1].lower()
    n = re.sub(r"([._\- ](l|r|left|right)|(left|right))$", "", n)
    n = re.sub(r"^(left|right)|^(l|r)[._\-]", "", n)
    return re.sub(r"[^a-z]", "", n)


def _part_size(model: Model, joint: str, min_vertices: int = 8) -> float:
    """Diagonal of the rest-pose vertices that weigh over half on ``joint``'s subtree (0 when
    fewer than ``min_vertices`` do: a part with no mesh of its own)."""
    from .skinning import pose
    sk = model.skeleton
    sub = np.zeros(sk.n_joints, dtype=bool)
    sub[_subtree(sk.children(), sk.index(joint))] = True
    p = pose(model)[model.skin.weight_on(sub) > 0.5]
    return float(np.linalg.norm(np.ptp(p, axis=0))) if len(p) >= min_vertices else 0.0


def _positioning_order(rec: Recipe) -> list[str]:
    base = base_model(rec)
    order, frontier = [base], [base]
    while frontier:
        t = frontier.pop(0)
        for a in rec.actions:
            if a.op in GRAFTS and a.target.model == t and a.source.model not in order:
                order.append(a.source.model)
                frontier.append(a.source.model)
    return order


def position_donors(rec: Recipe, models: dict[str, Model], order: list[str], geometry: dict | None = None,
                    contacts: list | None = None) -> dict[str, Model]:
    """Translate each donor so its fused joints land on their (already moved) targets, plus
    the donor's recipe ``offset`` and the graft's own; then, with ``geometry`` (:func:`survival`'s), move a part
    that touches nothing of its target onto it (:func:`~skinmixer.contact.contact`; each move
    appended to ``contacts``)."""
    out = dict(models)
    contacts = contacts if contacts is not None else []
    if any(rec.models[order[0]].offset):
        raise rec.error(f"models.{order[0]}.offset", "the receiving model stays where it is; offset moves a grafted "
                        "model")
    for m in order[1:]:
        sk = out[m].skeleton
        kids = sk.children()
        fixed: dict[int, np.ndarray] = {}
        grafts = [a for a in rec.actions if a.op in GRAFTS and a.source.model == m]
        depth = sk.depths()
        seen: dict[int, JointRef] = {}
        for a in sorted(grafts, key=lambda a: depth[_fusion_node(sk, a)]):
            F = _fusion_node(sk, a)
            if F in seen and seen[F] != a.target:
                raise rec.error(f"actions[{a.index}].source", f"{m}:{sk.names[F]} is already fused with {seen[F]}")
            seen[F] = a.target
            tsk = out[a.target.model].skeleton
            goal = tsk.bind_matrices[tsk.index(a.target.joint), :3, 3]
            d = goal - sk.bind_matrices[F, :3, 3] + np.asarray(rec.models[m].offset) + np.asarray(a.offset)
            part = [F] + _subtree(kids, sk.index(a.source.joint))
            for j in part:       # deeper fusion nodes come later and win inside their own part
                fixed[j] = d
        out[m] = translate_joints(out[m], propagate_translations(sk.parents, fixed))
        if rec.models[m].contact and geometry is not None:
            for a in grafts:
                union = a.op == "attach" or a.blend == "union"
                c = contact(out[m], geometry[m], out[a.target.model], geometry[a.target.model], (m, a.target.model),
                            TOUCH if union else BRIDGE)
                if c is not None:
                    part = [_fusion_node(sk, a)] + _subtree(kids, sk.index(a.source.joint))
                    out[m] = translate_joints(out[m], propagate_translations(sk.parents, {j: c.translation for j in part}))
                    contacts.append(c)
    return out


def survival(rec: Recipe, models: dict[str, Model]) -> tuple[dict, dict]:
    """Which joints of each model are in S_R, and which joints' weighted geometry stays."""
    kept, geom = {}, {}
    for m, model in models.items():
        sk = model.skeleton
        kids = sk.children()
        J = sk.n_joints
        grafts = [a for a in rec.actions if a.op in GRAFTS and a.source.model == m]
        if grafts:
            k = np.zeros(J, dtype=bool)
            g = np.zeros(J, dtype=bool)
            for a in grafts:
                part = _subtree(kids, sk.index(a.source.joint))
                k[part] = g[part] = True
                k[_fusion_node(sk, a)] = True          # with include_parent: a fusion node only
        else:
            k = np.ones(J, dtype=bool)
            g = np.ones(J, dtype=bool)
        for a in rec.actions:
            if a.target.model != m:
                continue
            t = sk.index(a.target.joint)
            sub = _subtree(kids, t)
            if a.op in ("replace", "remove"):
                k[[j for j in sub if j != t]] = False    # the target stays as the fusion / capping joint
                g[sub] = False
            elif a.op == "detach":
                outside = np.ones(J, dtype=bool)
                outside[sub] = False
                k[outside] = g[outside] = False
        removed = np.zeros(J, dtype=bool)
        for a in rec.actions:
            if a.op == "remove" and a.target.model == m:
                removed[_subtree(kids, sk.index(a.target.joint))] = True
        if removed.any():
            g &= ~_orphans(model, removed)
        kept[m], geom[m] = k, g & k
    return kept, geom


def _orphans(model: Model, gone: np.ndarray) -> np.ndarray:
    """(J,) joints a remove takes with the limb though they are not in its subtree: the
    mesh region each dominates borders, along its edges, more on the ``gone`` (J,) joints'
    regions than on the rest (and they are no ancestor of a removed joint). Game rigs hang
    feet off the root as IK targets: removing a spider's or a rat's leg left its foot
    floating, with a junction closing it. Taken again until none is added (a toe under
    the foot)."""
    T = model.mesh.triangles
    V = len(model.mesh.positions)
    out = np.zeros(len(gone), dtype=bool)
    if not len(T) or not gone.any():
        return out
    canon = weld_by_position(model.mesh.positions)
    dominant = model.skin.joints[np.arange(V), np.argmax(model.skin.weights, axis=1)]
    e = canon[face_edges(T)]
    e = e[e[:, 0] != e[:, 1]]
    a, b = dominant[e[:, 0]], dominant[e[:, 1]]
    cross = a != b
    a, b = a[cross], b[cross]
    par = model.skeleton.parents
    above = np.zeros(len(gone), dtype=bool)           # ancestors of the removed joints
    for j in np.nonzero(gone)[0]:
        p = par[j]
        while p >= 0 and not above[p]:
            above[p] = True
            p = par[p]
    taken = gone.copy()
    while True:
        border_gone = np.bincount(a, weights=taken[b].astype(float), minlength=len(gone))
        border = np.bincount(a, minlength=len(gone))
        new = (border > 0) & (2 * border_gone > border) & ~taken & ~above
        if not new.any():
            break
        taken |= new
        out |= new
    return out


def _output_skeleton(rec: Recipe, models: dict[str, Model], kept: dict, order: list[str]):
    """S_R in depth-first order, unique names, birth records; and input -> output indices."""
    out_of = {m: -np.ones(models[m].skeleton.n_joints, dtype=np.int64) for m in models}
    fusions: dict[tuple[str, int], list[tuple[str, int]]] = {}   # target joint -> donor fusion nodes
    for a in rec.actions:
        if a.op in GRAFTS:
            tsk, ssk = models[a.target.model].skeleton, models[a.source.model].skeleton
            key = (a.target.model, tsk.index(a.target.joint))
            node = (a.source.model, _fusion_node(ssk, a))
            if node not in fusions.setdefault(key, []):
                fusions[key].append(node)
    # Names: the base keeps its own; later models get a prefix where a name is taken.
    names_of: dict[tuple[str, int], str] = {}
    used: set[str] = set()
    for m in order:
        sk = models[m].skeleton
        for j in np.nonzero(kept[m])[0]:
            name = sk.names[j]
            if name in used:
                name = f"{m}_{name}"
                base, n = name, 1
                while name in used:
                    name = f"{base}.{n:03d}"
                    n += 1
            used.add(name)
            names_of[(m, int(j))] = name
    donor_nodes = {n for nodes in fusions.values() for n in nodes}
    names, parents, binds, origins = [], [], [], []
    base = order[0]
    bsk = models[base].skeleton
    starts = [(base, int(j), -1) for j in np.nonzero(kept[base])[0]
              if bsk.parents[j] < 0 or not kept[base][bsk.parents[j]]]
    stack = list(reversed(starts))
    kids = {m: models[m].skeleton.children() for m in models}
    while stack:
        m, j, parent = stack.pop()
        sk = models[m].skeleton
        k = len(names)
        names.append(names_of[(m, j)])
        parents.append(parent)
        binds.append(sk.bind_matrices[j])
        origins.append([Origin(m, sk.names[j])])
        out_of[m][j] = k
        children = [(m, int(c), k) for c in kids[m][j] if kept[m][c]]
        for dm, F in fusions.get((m, j), []):
            out_of[dm][F] = k
            origins[k].append(Origin(dm, models[dm].skeleton.names[F]))
            children += [(dm, int(c), k) for c in kids[dm][F] if kept[dm][c]]
        stack.extend(reversed([c for c in children if (c[0], c[1]) not in donor_nodes]))
    par = np.array(parents, dtype=np.int64)
    # A replace's fused joint is driven by the donor: it pivots where the donor's joint is,
    # which an offset or an automatic contact has moved off the target (else the part would
    # turn about the wrong point in its own clips).
    for a in rec.actions:
        if a.op == "replace":
            k = out_of[a.target.model][models[a.target.model].skeleton.index(a.target.joint)]
            binds[k] = binds[k].copy()
            binds[k][:3, 3] = models[a.source.model].skeleton.bind_matrices[_fusion_node(models[a.source.model].skeleton, a), :3, 3]
    # Each output joint takes its source's bind frame: a pure translation for the usual
    # rotation-free joint, the source's own frame for a squash-and-stretch one (normalize),
    # so that every copied clip stays exact. Rest = bind.
    bind = np.stack(binds)
    local_m = np.where((par < 0)[:, None, None], bind, invert_affine(bind[np.maximum(par, 0)]) @ bind)
    t, r, sc, _ = decompose_matrix(local_m)
    sk_r = Skeleton(names, par, t, r, sc, bind)
    # Whose clips drive a fused joint (reference section 5): the donor for a replace (the
    # new part's base turns as in its own clips), the receiver for an attach.
    drivers = [o[0].model for o in origins]
    for a in rec.actions:
        if a.op in GRAFTS:
            k = out_of[a.target.model][models[a.target.model].skeleton.index(a.target.joint)]
            drivers[k] = a.source.model if a.op == "replace" else a.target.model
    for m in models:
        missing = np.nonzero(kept[m] & (out_of[m] < 0))[0]
        if missing.size:
            raise rec.error("actions", f"{m}:{models[m].skeleton.names[missing[0]]} is kept but not connected "
                                       "to the output skeleton")
    return sk_r, origins, out_of, drivers


def _tree_features(sk: Skeleton):
    """Positions, root positions, parametric positions P in [0, 1], valences, adjacency."""
    pos = sk.bind_matrices[:, :3, 3]
    J = sk.n_joints
    kids = sk.children()
    root = np.arange(J)
    for j in range(J):
        if sk.parents[j] >= 0:
            root[j] = root[sk.parents[j]]
    # Parametric position: along every root-to-leaf path, distance so far / path length,
    # averaged over the paths through each joint.
    acc, cnt = np.zeros(J), np.zeros(J)
    for leaf in [j for j in range(J) if not kids[j]]:
        path = [leaf]
        while sk.parents[path[-1]] >= 0:
            path.append(int(sk.parents[path[-1]]))
        path = path[::-1]
        seg = np.linalg.norm(np.diff(pos[path], axis=0), axis=1) if len(path) > 1 else np.zeros(0)
        run = np.concatenate([[0.0], np.cumsum(seg)])
        total = run[-1]
        frac = run / total if total > 0 else np.linspace(0, 1, len(path)) if len(path) > 1 else np.zeros(1)
        acc[path] += frac
        cnt[path] += 1
    param = acc / np.maximum(cnt, 1)
    # Valence as the number of child connections (the parent link is common to all
    # non-roots): a leaf then matches a leaf, a branching joint a branching joint.
    valence = np.array([len(kids[j]) for j in range(J)], dtype=np.float64)
    return pos, pos[root], param, valence


def _unit(v):
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.where(n > 1e-12, v / np.where(n > 1e-12, n, 1.0), 0.0)


def bone_map(sk: Skeleton, sk_r: Skeleton, initial: np.ndarray, options: BoneMapOptions | None = None):
    """Map every joint of ``sk`` onto ``sk_r`` (paper section 5).

    Parameters
    ----------
    sk : input skeleton (positions after preliminary positioning)
    sk_r : output skeleton
    initial : (J,) int, output joint of each copied / fused joint, -1 for the others

    Returns
    -------
    (J,) int output joint and (J,) float confidence. Initial joints have confidence 1;
    each other joint is reached from an assigned neighbour b' (greedy, best score first)
    and gets ``confidence(b') * s`` with s the similarity of the chosen candidate.
    """
    o = (options or BoneMapOptions()).criteria()
    target = np.array(initial, dtype=np.int64)
    conf = np.where(target >= 0, 1.0, 0.0)
    pos, root, param, val = _tree_features(sk)
    pos_r, root_r, param_r, val_r = _tree_features(sk_r)
    Jr = sk_r.n_joints
    child = np.nonzero(sk_r.parents >= 0)[0]
    adj = sp.coo_matrix((np.ones(len(child)), (child, sk_r.parents[child])), shape=(Jr, Jr))
    adj = adj.tocsr()
    hops_of: dict[int, np.ndarray] = {}        # tree distances from the output joints asked about

    def hops(a_r: int) -> np.ndarray:
        if a_r not in hops_of:
            hops_of[a_r] = shortest_path(adj, directed=False, unweighted=True, indices=a_r)
        return hops_of[a_r]
    glob_r = _unit(pos_r - root_r)
    glob = _unit(pos - root)
    # Beyond the paper (issue 15): the roles names say, and left / right.
    from .joint_names import name_similarities, sides
    names_sim = name_similarities(sk.names, sk_r.names) if o.names > 0 else None
    side, side_r = sides(sk.names, pos), sides(sk_r.names, pos_r)
    neighbours = [[int(p)] if p >= 0 else [] for p in sk.parents]
    for j, p in enumerate(sk.parents):
        if p >= 0:
            neighbours[p].append(j)
    cache: dict[tuple[int, int], np.ndarray] = {}

    def similarity(u: int, a: int) -> np.ndarray:
        if (u, a) in cache:
            return cache[(u, a)]
        a_r = target[a]
        loc = _unit(pos[u] - pos[a]) @ _unit(pos_r - pos_r[a_r]).T
        loc = np.where(np.arange(Jr) == a_r, 0.0, loc)          # undefined direction: neutral
        geo = ((1 + loc) / 2 + (1 + glob_r @ glob[u]) / 2) / 2
        k = hops(int(a_r))
        topo = np.where(k == 0, 0.5, 1.0 / np.where(np.isfinite(k) & (k > 0), k, np.inf))
        par = 1.0 - np.abs(param[u] - param_r)
        top = np.maximum(val[u], val_r)
        vl = np.where(top > 0, np.minimum(val[u], val_r) / np.where(top > 0, top, 1.0), 1.0)
        s = o.geometric * geo + o.topological * topo + o.parametric * par + o.valence * vl
        if names_sim is not None:
            s = s + o.names * names_sim[u]
        s /= max(o.geometric + o.topological + o.parametric + o.valence + o.names * (names_sim is not None), 1e-12)
        if o.sides > 0:
            # A left joint onto a right one, and a sided joint onto a centre one or back
            # (a hip socket onto the pelvis, a clavicle onto the spine): chains shifted by a
            # joint were the maps' commonest miss.
            s = s - o.sides * (side[u] != side_r)
        cache[(u, a)] = s
        return s

    while (target < 0).any():
        used = np.zeros(Jr, dtype=bool)
        certain = np.zeros(Jr, dtype=bool)
        used[target[target >= 0]] = True
        certain[target[(target >= 0) & (conf >= 1.0)]] = True
        bonus = np.where(~used, o.bonus_unused, np.where(~certain, o.bonus_uncertain, 0.0))
        best = (-np.inf, -1, -1, -1)
        for u in np.nonzero(target < 0)[0]:
            for a in neighbours[u]:
                if target[a] < 0:
                    continue
                s = similarity(int(u), a)
                total = s + bonus
                c = int(np.argmax(total))
                if total[c] > best[0]:
                    best = (total[c], int(u), a, c)
        if best[1] < 0:
            # A tree with nothing assigned at all: anchor its first joint on the output root.
            u = int(np.nonzero(target < 0)[0][0])
            target[u], conf[u] = 0, 0.0
            continue
        _, u, a, c = best
        target[u] = c
        conf[u] = conf[a] * similarity(u, a)[c]
    return target, conf


def make_plan(rec: Recipe, raw: dict[str, Model], options: BoneMapOptions | None = None) -> Plan:
    """Build the plan of a recipe from its models as read (keyed by recipe name); bone-map
    ``options`` default to the recipe's ``bone_map``."""
    check_recipe(rec, {m: raw[m].skeleton for m in rec.models})
    order = _positioning_order(rec)
    prepared = prepare_models(rec, raw)
    kept, geom = survival(rec, prepared)          # topology only: the same before and after the moves
    contacts: list = []
    prepared = position_donors(rec, prepared, order, geom, contacts)
    sk_r, origins, out_of, drivers = _output_skeleton(rec, prepared, kept, order)
    maps = {m: bone_map(prepared[m].skeleton, sk_r, out_of[m], options or rec.bone_map) for m in rec.models}
    return Plan(rec, prepared, sk_r, origins, kept, geom, maps, order[0], order, drivers, contacts)


def plan_json(plan: Plan) -> dict:
    """The ``skinmixer plan --json`` document (contract 2)."""
    sk = plan.skeleton
    joints = [{"name": sk.names[j], "parent": sk.names[sk.parents[j]] if sk.parents[j] >= 0 else None,
               "origin": [{"model": o.model, "joint": o.joint, "confidence": o.confidence} for o in plan.origins[j]]}
              for j in range(sk.n_joints)]
    maps = {}
    for m, (tgt, conf) in plan.bone_maps.items():
        names = plan.models[m].skeleton.names
        maps[m] = {names[j]: [sk.names[tgt[j]], round(float(conf[j]), 6)] for j in range(len(names))}
    return {"name": plan.recipe.name, "joints": joints, "bone_maps": maps}


def format_plan(plan: Plan) -> str:
    """Human-readable S_R tree (each joint with its origin) and bone maps."""
    sk = plan.skeleton
    roots = int((sk.parents < 0).sum())
    lines = [f"{plan.recipe.name}: {sk.n_joints} joints, {roots} root{'s' if roots != 1 else ''}"]
    depth = sk.depths()
    for j in range(sk.n_joints):
        src = " + ".join(f"{o.model}:{o.joint}" for o in plan.origins[j])
        tag = "  (fused)" if len(plan.origins[j]) > 1 else ""
        lines.append(f"  {'  ' * depth[j]}{sk.names[j]}  <- {src}{tag}")
    lines.append("bone maps (input joint -> output joint, confidence):")
    for m, (tgt, conf) in plan.bone_maps.items():
        names = plan.models[m].skeleton.names
        lines.append(f"  {m}:")
        for j, n in enumerate(names):
            lines.append(f"    {n} -> {sk.names[tgt[j]]} ({conf[j]:.2f})")
    return "\n".join(lines)
