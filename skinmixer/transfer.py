"""Skinning weights and vertex attributes of the blended mesh (paper section 7).

One mechanism for every attribute, driven by the surface stage's birth records:

* preserved vertices copy their source's values (weights through the bone map B_i:
  weights of source joints that map to the same output joint are summed);
* junction vertices interpolate, for every input, the values at the closest point on its
  surface (barycentric on the closest face, not the nearest vertex), and blend the inputs
  by their presence there (the field's blend factor); a vertex no input reaches takes the
  weights of the nearest weighted vertex;
* weights are then cut to the 4 largest and renormalized (glTF's JOINTS_0 / WEIGHTS_0;
  the prototype skipped this).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.spatial import cKDTree

from .model import Materials, MorphTarget, Skin, cap_influences
from .plan import Plan
from .fusion import Surface
from .textures import BaseColor
from .geometry.edges import unique_ids, weld_by_position
from .geometry.normals import vertex_normals

MAX_INFLUENCES = 4


@dataclass
class Transferred:
    """Weights and attributes of every output vertex, plus the report's ``weights`` section.

    ``morph_targets`` carry the inputs' blend shapes on their preserved vertices (zero on the
    junction and elsewhere), named ``model.target``; ``morph_index`` maps (model, source
    target index) to the output index, for the clips' weight tracks.
    """

    skin: Skin
    normals: np.ndarray
    uvs: list[np.ndarray]
    colors: list[np.ndarray]
    face_material: np.ndarray
    materials: Materials
    stats: dict
    morph_targets: list = None
    morph_index: dict = None


def remap_skin(skin: Skin, target: np.ndarray, n_joints: int) -> sp.csr_matrix:
    """(V, n_joints) CSR weights of ``skin`` through a bone map ``target`` (J_i,) (output
    joint of each input joint): weights of joints that map to the same output joint are summed.
    Sparse, so that a rig of thousands of joints costs its influences, not V x J."""
    return Skin(target[skin.joints], skin.weights).sparse(n_joints)


def weight_map(plan: Plan, model: str) -> np.ndarray:
    """(J_i,) the output joint that takes the skin weights of each joint of input ``model``.

    A joint in the output keeps its own (the bone map B_i there is exact). A joint left out
    (removed, replaced, or off the donated part) hands its weights to the nearest joint of
    its own tree that is in the output, not to the bone map's guess for it: that guess is
    for matching poses (paper section 5), and it may be any joint of the other model - a
    pole target, a weapon, a flipper - so the junction's skin, which interpolates the
    inputs' weights next to the cut, would follow it. Ties go to the lower joint index; a
    tree with no joint in the output keeps the bone map's guesses.
    """
    sk = plan.models[model].skeleton
    target = plan.bone_maps[model][0].copy()
    index = {n: j for j, n in enumerate(sk.names)}
    inside = np.zeros(sk.n_joints, dtype=bool)
    for origins in plan.origins:
        for o in origins:
            if o.model == model:
                inside[index[o.joint]] = True
    if inside.all() or not inside.any():
        return target
    # Breadth-first from every kept joint at once, one layer of the tree per pass: a joint
    # reached takes the lowest kept joint among its reached neighbours' (so, of its nearest
    # kept joints, the lowest). Linear per layer, with no kept x joints distance table.
    J = sk.n_joints
    par = sk.parents
    up = np.maximum(par, 0)
    child = np.nonzero(par >= 0)[0]
    nearest = np.where(inside, np.arange(J), -1)
    while True:
        open_ = nearest < 0
        best = np.where(open_ & (par >= 0) & (nearest[up] >= 0), nearest[up], J)
        ready = child[(nearest[child] >= 0) & open_[par[child]]]
        np.minimum.at(best, par[ready], nearest[ready])
        reached = open_ & (best < J)
        if not reached.any():
            break
        nearest[reached] = best[reached]
    out = ~inside & (nearest >= 0)
    target[out] = target[nearest[out]]
    return target


def remapped_weights(plan: Plan, model: str) -> sp.csr_matrix:
    """(V_i, J_R) CSR weights of a source model through :func:`weight_map`."""
    return remap_skin(plan.models[model].skin, weight_map(plan, model), plan.skeleton.n_joints)


def cap_weights(W, k: int = MAX_INFLUENCES) -> Skin:
    """Top-k skin from (V, J) weights, dense or scipy.sparse (see
    :func:`~skinmixer.model.cap_influences`; of equal weights the lower joint comes first).

    Weights at or below 1e-6 are dropped before renormalizing; a row with no weight left
    stays all zero.
    """
    W = sp.csr_matrix(W)
    W.sum_duplicates()
    W.eliminate_zeros()
    V = W.shape[0]
    counts = np.diff(W.indptr)
    width = max(int(counts.max(initial=0)), 1)
    # Each row's entries (joint order) padded with zero weights to the longest row.
    col = np.arange(len(W.indices)) - np.repeat(W.indptr[:-1], counts)
    rows = np.repeat(np.arange(V), counts)
    joints = np.zeros((V, width), dtype=np.int64)
    weights = np.zeros((V, width))
    joints[rows, col] = W.indices
    weights[rows, col] = W.data
    return Skin(*cap_influences(joints, weights, k, min_weight=1e-6))


def _blend_factors(s: Surface) -> np.ndarray:
    """(M, V) weights of each input at each junction vertex: presence at the closest point,
    divided by the squared distance to that input (plus half a voxel), normalized. Next to a
    seam the preserved side's own values win, so weights and colours continue across it;
    where no input is present, the nearest input wins."""
    j = s.junction
    valid = j.face >= 0
    h = s.facts.get("voxel", 1.0)
    p = np.where(valid, j.pres / (np.abs(np.where(valid, j.dist, 0.0)) + 0.5 * h) ** 2, 0.0)
    tot = p.sum(axis=0)
    alpha = np.where(tot > 1e-9, p / np.where(tot > 1e-9, tot, 1.0), 0.0)
    none = (tot <= 1e-9) & valid.any(axis=0)
    if none.any():
        d = np.where(valid, np.abs(j.dist), np.inf)
        alpha[:, none] = 0.0
        alpha[np.argmin(d[:, none], axis=0), np.nonzero(none)[0]] = 1.0
    return alpha


def _interpolate(plan: Plan, s: Surface, values: dict[str, np.ndarray], verts: np.ndarray, alpha: np.ndarray):
    """Blend per-model per-vertex ``values`` ({model: (V_m, C)}, dense or scipy.sparse) at
    junction vertices ``verts``: (len(verts), C), of the values' kind."""
    out = None
    for mi, name in enumerate(s.models):
        a = alpha[mi, verts]
        use = np.nonzero(a > 0)[0]
        if not len(use):
            continue
        tri = plan.models[name].mesh.triangles[s.junction.face[mi, verts[use]]]
        coef = a[use, None] * s.junction.bary[mi, verts[use]]
        # One sparse (verts x V_m) matrix of blend x barycentric coefficients per input.
        P = sp.csr_matrix((coef.ravel(), (np.repeat(use, 3), tri.ravel())), shape=(len(verts), values[name].shape[0]))
        term = P @ values[name]
        out = term if out is None else out + term
    if out is None:
        C = next(iter(values.values())).shape[1]
        return sp.csr_matrix((len(verts), C)) if sp.issparse(next(iter(values.values()))) else np.zeros((len(verts), C))
    return out



def merge_materials(plan: Plan, s: Surface) -> tuple[Materials, np.ndarray, int]:
    """All inputs' materials in one list (textures and images renumbered) plus a junction material.

    Returns the Materials, the per-model offset into the merged material list, and the
    junction material's index.
    """
    out = Materials()
    offsets = []
    ext = set()
    for name in s.models:
        mats = plan.models[name].materials
        t0, s0, i0 = len(out.textures), len(out.samplers), len(out.images)
        offsets.append(len(out.materials))
        for m in mats.materials:
            m = copy.deepcopy(m)
            stack = [m]
            while stack:
                o = stack.pop()
                if isinstance(o, dict):
                    for k, v in o.items():
                        if k.endswith("Texture") and isinstance(v, dict) and "index" in v:
                            v["index"] += t0
                        elif isinstance(v, (dict, list)):
                            stack.append(v)
                elif isinstance(o, list):
                    stack.extend(o)
            out.materials.append(m)
        for t in mats.textures:
            t = copy.deepcopy(t)
            if "sampler" in t:
                t["sampler"] += s0
            if "source" in t:
                t["source"] += i0
            out.textures.append(t)
        out.samplers += copy.deepcopy(mats.samplers)
        out.images += list(mats.images)
        ext |= set(mats.extensions)
    # White: the junction's colour is in its baked vertex colours (COLOR_0).
    out.materials.append({"name": "junction", "pbrMetallicRoughness": {
        "baseColorFactor": [1.0, 1.0, 1.0, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.8},
        "extras": {"skinmixer": "junction"}})      # viewers highlight the junction by this tag
    out.extensions = sorted(ext)
    return out, np.array(offsets, dtype=np.int64), len(out.materials) - 1


def transfer(plan: Plan, s: Surface) -> Transferred:
    """Weights, normals, UVs, colours and materials of every vertex and face of ``s``."""
    junction = np.nonzero(s.vertex_model < 0)[0]
    alpha = _blend_factors(s)
    skin, l1, fallback = _weights(plan, s, junction, alpha)
    uvs, colors = _uvs_and_colors(plan, s, junction, alpha)
    materials, face_material = _face_materials(plan, s)
    targets, morph_index = _morph_targets(plan, s)
    sums = skin.weights.sum(axis=1)
    stats = {"max_influences": int((skin.weights > 0).sum(axis=1).max()),
             "max_sum_error": float(np.abs(sums - 1).max()), "preserved_weight_l1": l1,
             "fallback_vertices": fallback}
    return Transferred(skin, _normals(plan, s), uvs, colors, face_material, materials, stats, targets, morph_index)


def _weights(plan: Plan, s: Surface, junction: np.ndarray, alpha: np.ndarray) -> tuple[Skin, float, int]:
    """The capped skin of ``s``, the largest L1 change of a preserved vertex's (remapped,
    capped) weights, and the number of vertices that took their nearest weighted vertex's."""
    J = plan.skeleton.n_joints
    remapped = {n: remapped_weights(plan, n) for n in s.models}
    # (V, J) sparse: each preserved vertex's source row, then the junction's blended rows.
    parts, order = [], []
    for mi, n in enumerate(s.models):
        sel = np.nonzero(s.vertex_model == mi)[0]
        parts.append(remapped[n][s.vertex_source[sel]])
        order.append(sel)
    if len(junction):
        parts.append(sp.csr_matrix(_interpolate(plan, s, remapped, junction, alpha)))
        order.append(junction)
    order = np.concatenate(order)                  # a permutation: every vertex is in one part
    W = sp.vstack(parts, format="csr")[np.argsort(order, kind="stable")]
    # Fallback: any vertex still without weight takes its nearest weighted vertex's.
    empty = np.asarray(W.sum(axis=1)).ravel() <= 1e-9
    fallback = int(empty.sum())
    if fallback and (~empty).any():
        _, k = cKDTree(s.positions[~empty]).query(s.positions[empty])
        rows = np.arange(len(s.positions))
        rows[empty] = np.nonzero(~empty)[0][k]
        W = W[rows]
    skin = cap_weights(W)
    # Preserved vertices must keep their (remapped) weights exactly.
    l1 = 0.0
    for mi, n in enumerate(s.models):
        sel = np.nonzero(s.vertex_model == mi)[0]
        if len(sel):
            ref = cap_weights(remapped[n][s.vertex_source[sel]]).sparse(J)
            diff = Skin(skin.joints[sel], skin.weights[sel]).sparse(J) - ref
            l1 = max(l1, float(abs(diff).sum(axis=1).max()))
    return skin, l1, fallback



def _normals(plan: Plan, s: Surface) -> np.ndarray:
    """(V, 3) normals: the sources' on preserved vertices, recomputed on the junction."""
    normals = vertex_normals(s.positions, s.triangles)
    for mi, n in enumerate(s.models):
        src = plan.models[n].mesh
        sel = s.vertex_model == mi
        if src.normals is not None:
            normals[sel] = src.normals[s.vertex_source[sel]]
    return normals


def _uvs_and_colors(plan: Plan, s: Surface, junction: np.ndarray,
                    alpha: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """UV sets (V, 2) and colour sets (V, 4): the sources' on preserved vertices (zero UVs,
    white where a source lacks the set); on the junction zero UVs, COLOR_0 baked from the
    inputs' base colour and the other colour sets interpolated."""
    nV = len(s.positions)
    n_uv = max(len(plan.models[n].mesh.uvs) for n in s.models)
    n_col = max(len(plan.models[n].mesh.colors) for n in s.models)
    uvs = [np.zeros((nV, 2)) for _ in range(n_uv)]
    colors = [np.ones((nV, 4)) for _ in range(n_col)]
    for mi, n in enumerate(s.models):
        src = plan.models[n].mesh
        sel = s.vertex_model == mi
        for k, uv in enumerate(src.uvs):
            uvs[k][sel] = uv[s.vertex_source[sel]]
        for k, c in enumerate(src.colors):
            colors[k][sel] = c[s.vertex_source[sel]]
    if len(junction):
        # Paper section 7.2: the junction gets the inputs' base colour (texture x factor x
        # vertex colour) at the corresponding source points, as linear vertex colours of a
        # white junction material, so the seam colour is continuous.
        if not colors:
            colors = [np.ones((nV, 4))]
        baked = np.zeros((len(junction), 4))
        for mi, n in enumerate(s.models):
            a = alpha[mi, junction]
            use = a > 0
            if use.any():
                faces = s.junction.face[mi, junction[use]]
                baked[use] += a[use, None] * BaseColor(plan.models[n]).at(faces, s.junction.bary[mi, junction[use]])
        colors[0][junction] = np.clip(baked, 0, 1)
        seam, seam_colors = _seam_colors(plan, s)
        colors[0][seam] = seam_colors
        for k in range(1, len(colors)):
            vals = {n: (plan.models[n].mesh.colors[k] if k < len(plan.models[n].mesh.colors)
                        else np.ones((plan.models[n].mesh.n_vertices, 4))) for n in s.models}
            colors[k][junction] = _interpolate(plan, s, vals, junction, alpha)
    return uvs, colors


def _seam_colors(plan: Plan, s: Surface) -> tuple[np.ndarray, np.ndarray]:
    """The junction's copies of the preserved seam vertices (n,) and their COLOR_0 (n, 4):
    the mean base colour (texture x factor x vertex colour) of the preserved corners at the
    same position, so the junction starts with the colour the seam's faces show there."""
    T = s.triangles
    seam = unique_ids(T[s.junction_faces])
    seam = seam[s.vertex_model[seam] >= 0]
    out = np.ones((len(seam), 4))
    if not len(seam):
        return seam, out
    canon = weld_by_position(s.positions)
    faces = np.repeat(np.nonzero(~s.junction_faces)[0], 3)
    corner = np.tile(np.arange(3), len(faces) // 3)
    v = T[faces, corner]
    slot = -np.ones(len(s.positions), dtype=np.int64)
    slot[canon[seam]] = np.arange(len(seam))
    # Preserved corners at a seam position, of the model the seam vertex comes from.
    near = (slot[canon[v]] >= 0) & (s.vertex_model[v] == s.vertex_model[seam[np.maximum(slot[canon[v]], 0)]])
    faces, corner, k = faces[near], corner[near], slot[canon[v[near]]]
    acc, cnt = np.zeros((len(seam), 4)), np.zeros(len(seam))
    for mi, n in enumerate(s.models):
        m = s.face_model[faces] == mi
        if m.any():
            np.add.at(acc, k[m], BaseColor(plan.models[n]).at(s.face_source[faces[m]], np.eye(3)[corner[m]]))
            np.add.at(cnt, k[m], 1)
    have = cnt > 0
    out[have] = np.clip(acc[have] / cnt[have, None], 0, 1)
    return seam, out


def _face_materials(plan: Plan, s: Surface) -> tuple[Materials, np.ndarray]:
    """The merged materials and (F,) material of each face: its source face's, renumbered,
    or the junction material."""
    materials, offsets, jmat = merge_materials(plan, s)
    face_material = np.full(len(s.triangles), jmat, dtype=np.int64)
    for mi, n in enumerate(s.models):
        sel = s.face_model == mi
        src_mat = plan.models[n].mesh.face_material[s.face_source[sel]]
        face_material[sel] = np.where(src_mat >= 0, src_mat + offsets[mi], -1)
    return materials, face_material


def _morph_targets(plan: Plan, s: Surface) -> tuple[list[MorphTarget], dict]:
    """The inputs' morph targets on their preserved vertices (see :class:`Transferred`)."""
    nV = len(s.positions)
    targets, morph_index = [], {}
    for mi, n in enumerate(s.models):
        sel = np.nonzero(s.vertex_model == mi)[0]
        for ti, t in enumerate(plan.models[n].mesh.morph_targets):
            dp = np.zeros((nV, 3))
            dp[sel] = t.positions[s.vertex_source[sel]]
            if not np.abs(dp).max() > 0:
                continue              # the shape lives on geometry the mix did not keep
            dn = None
            if t.normals is not None:
                dn = np.zeros((nV, 3))
                dn[sel] = t.normals[s.vertex_source[sel]]
            morph_index[(n, ti)] = len(targets)
            targets.append(MorphTarget(f"{n}.{t.name}", dp, dn, t.weight))
    return targets, morph_index
