"""The scene's meshes merged into one :class:`~skinmixer.model.Mesh` and its
:class:`~skinmixer.model.Skin`, in the skeleton's bind space.

Primitives that share their vertex accessors share their vertices; a skin whose inverse
bind matrices differ from the skeleton's by one rigid offset has its vertices moved by it;
a mesh without a skin under a joint node is bound to that joint with weight 1. Influences
are merged per vertex (a joint listed twice summed), sorted and renormalized, with one
warning per kind of repair.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..limits import limit, over
from ..errors import GltfError, UnsupportedError
from ..geometry.normals import vertex_normals
from ..model import Mesh, MorphTarget, Skin
from ..transforms import invert_affine
from .document import Document
from .primitives import MAX_VERTICES, read_primitive
from .scene import NodeGraph

from .skins import Rig, invertible


@dataclass
class Geometry:
    """The merged mesh and what the materials and clips need to refer to it.

    Attributes
    ----------
    mesh : Mesh (its face materials index the output materials)
    skin : Skin
    mat_map : {document material: output material index}, in first-use order
    morph_offsets : {mesh node: (index of its first morph target in ``mesh``, count)}
    """

    mesh: Mesh
    skin: Skin
    mat_map: dict[int, int]
    morph_offsets: dict[int, tuple[int, int]]


def read_geometry(doc: Document, g: NodeGraph, rig: Rig, mesh_nodes: list[int], warn) -> Geometry:
    """Every triangle primitive of the scene's meshes ``mesh_nodes`` on the skeleton of ``rig``.

    ``warn(key, message)`` logs a message once per key. Raises GltfError where no triangle
    geometry is left, UnsupportedError where skins disagree on the bind pose.
    """
    nodes = doc.array("nodes")
    mat_map: dict[int, int] = {}
    target_meta: list[tuple[str, float]] = []     # (name, default weight) of every morph target
    parts = []          # dicts of per-vertex arrays and faces
    morph_offsets: dict[int, tuple[int, int]] = {}
    n_targets = 0
    for n in mesh_nodes:
        node = nodes[n]
        m_index = node["mesh"]
        mesh = doc.get("meshes", m_index, f"nodes[{n}].mesh")
        if "skin" in node:
            k_skin = node["skin"]
            xform = _skin_correction(doc, rig, k_skin)
            joint_map = np.array([rig.jindex[j] for j in rig.skin_joints[k_skin]], dtype=np.int64)
            bone = None
        else:
            bone = n if n in rig.jindex else next((a for a in g.ancestors(n) if a in rig.jindex), None)
            if bone is None:
                warn(f"static{n}", f"nodes[{n}] is a mesh outside the skeleton and not skinned: dropped")
                continue
            b = rig.jindex[bone]
            if not (invertible(g.world[bone]) and invertible(g.world[n])):
                warn(f"zero{n}", f"nodes[{n}] has a zero scale (an invisible mesh): dropped")
                continue
            xform = rig.skeleton.bind_matrices[b] @ invert_affine(g.world[bone]) @ g.world[n]
            joint_map = None
        n_mesh_targets = _mesh_targets(doc, mesh, m_index, target_meta)
        if n_mesh_targets:
            morph_offsets[n] = (n_targets, n_mesh_targets)
        prims = mesh.get("primitives")
        if not isinstance(prims, list) or not prims:
            raise doc.error(f"meshes[{m_index}].primitives", "must be a non-empty array")
        shared: dict[str, int] = {}
        for p, prim in enumerate(prims):
            where = f"meshes[{m_index}].primitives[{p}]"
            if not isinstance(prim, dict):
                raise doc.error(where, "must be an object")
            part = read_primitive(doc, prim, where, xform, joint_map,
                                  None if bone is None else rig.jindex[bone],
                                  n_targets if n_mesh_targets else None, n_mesh_targets, mat_map, warn)
            if part is None:
                continue
            key = repr(sorted(prim.get("attributes", {}).items())) + repr(prim.get("targets"))
            if key in shared and "indices" in prim:
                parts[shared[key]]["faces"].append((part["faces"][0][0], part["faces"][0][1]))
                continue
            shared[key] = len(parts)
            parts.append(part)
        n_targets += n_mesh_targets
    if not parts:
        raise GltfError(doc.path, "meshes", "no triangle geometry in the scene")
    mesh, skin = _merge(doc, parts, n_targets, target_meta, rig.skeleton.names[0], warn)
    return Geometry(mesh, skin, mat_map, morph_offsets)


def _skin_correction(doc: Document, rig: Rig, k_skin: int) -> np.ndarray:
    """Rigid offset C mapping skin ``k_skin``'s mesh space onto the shared bind pose."""
    joints, ibm = rig.skin_joints[k_skin], rig.skin_ibms[k_skin]
    idx = [rig.jindex[n] for n in joints]
    corr = rig.skeleton.bind_matrices[idx] @ ibm
    ref = corr[0]
    scale = max(np.abs(ref[:3]).max(), 1e-12)
    off = np.abs(corr - ref).max(axis=(1, 2)) / scale
    if (off > 1e-4).any():
        bad = joints[int(np.argmax(off))]
        raise UnsupportedError(doc.path, f"skins[{k_skin}].inverseBindMatrices",
                               f"disagrees with another skin on the bind pose of nodes[{bad}]")
    if np.abs(ref - np.eye(4)).max() <= 1e-9 * scale:
        return np.eye(4)   # the usual case; skip the float noise of bind @ ibm
    return ref


def _mesh_targets(doc: Document, mesh: dict, m_index: int, target_meta: list) -> int:
    """Morph target count of ``meshes[m_index]`` (the same in every primitive); appends each
    target's (name, default weight) to ``target_meta``."""
    prims = mesh.get("primitives") if isinstance(mesh.get("primitives"), list) else []
    counts = {len(p.get("targets", [])) if isinstance(p, dict) and isinstance(p.get("targets", []), list) else -1
              for p in prims}
    if -1 in counts:
        raise doc.error(f"meshes[{m_index}].primitives", "targets must be an array")
    if len(counts) > 1:
        raise doc.error(f"meshes[{m_index}].primitives", "primitives have different numbers of morph targets")
    n = counts.pop() if counts else 0
    if n > limit("morph_targets"):
        raise doc.error(f"meshes[{m_index}].primitives", f"{n} morph targets exceed {over('morph_targets')}")
    names = mesh.get("extras", {}).get("targetNames") if isinstance(mesh.get("extras"), dict) else None
    if not (isinstance(names, list) and len(names) == n and all(isinstance(s, str) for s in names)):
        names = [f"{mesh.get('name', 'mesh%d' % m_index)}.target{t}" for t in range(n)]
    weights = doc.numbers(mesh, f"meshes[{m_index}]", "weights", n, [0.0] * n) if n else []
    target_meta.extend(zip(names, weights))
    return n


def _merge(doc: Document, parts: list[dict], n_targets: int, target_meta: list, first_joint: str,
           warn) -> tuple[Mesh, Skin]:
    """One Mesh and Skin of the primitives' ``parts`` (see ``read_primitive``); normals
    missing on some parts are computed there."""
    nv = [p["pos"].shape[0] for p in parts]
    total = sum(nv)
    if total > MAX_VERTICES:
        raise GltfError(doc.path, "meshes", f"{total} vertices exceed the limit of {MAX_VERTICES}")
    offsets = np.concatenate([[0], np.cumsum(nv)])
    pos = np.vstack([p["pos"] for p in parts])
    normals = None
    if any(p["nrm"] is not None for p in parts):
        normals = np.vstack([p["nrm"] if p["nrm"] is not None else np.zeros((n, 3)) for p, n in zip(parts, nv)])
    n_uv = max(len(p["uvs"]) for p in parts)
    uvs = [np.vstack([p["uvs"][k] if k < len(p["uvs"]) else np.zeros((n, 2)) for p, n in zip(parts, nv)])
           for k in range(n_uv)]
    n_col = max(len(p["colors"]) for p in parts)
    colors = [np.vstack([p["colors"][k] if k < len(p["colors"]) else np.ones((n, 4)) for p, n in zip(parts, nv)])
              for k in range(n_col)]
    tris, mats = [], []
    for p, off in zip(parts, offsets):
        for f, m in p["faces"]:
            tris.append(f + off)
            mats.append(np.full(f.shape[0], m, dtype=np.int64))
    tris, mats = np.vstack(tris), np.concatenate(mats)
    if normals is not None:
        missing = np.concatenate([np.full(n, p["nrm"] is None) for p, n in zip(parts, nv)])
        if missing.any():
            normals[missing] = vertex_normals(pos, tris)[missing]
    # Influences: pad each part to the widest, merge, then sort and normalize.
    width = max(p["weights"].shape[1] for p in parts)
    J = np.vstack([np.pad(p["joints"], ((0, 0), (0, width - p["joints"].shape[1]))) for p in parts])
    W = np.vstack([np.pad(p["weights"], ((0, 0), (0, width - p["weights"].shape[1]))) for p in parts])
    skin = _normalize_skin(J, W, first_joint, warn, pos)
    targets = []
    for t in range(n_targets):
        dp, dn = np.zeros((total, 3)), None
        for p, off, n in zip(parts, offsets, nv):
            base = p["target_base"]
            if base is not None and base <= t < base + len(p["deltas"]):
                d = p["deltas"][t - base]
                dp[off:off + n] = d[0]
                if d[1] is not None:
                    dn = np.zeros((total, 3)) if dn is None else dn
                    dn[off:off + n] = d[1]
        targets.append(MorphTarget(target_meta[t][0], dp, dn, float(target_meta[t][1])))
    return Mesh(pos, tris, mats, normals, uvs, colors, targets), skin


def _in_order(J: np.ndarray, W: np.ndarray) -> bool:
    """Whether every row of (V, K) joints and weights is already as :func:`_normalize_skin`
    sorts it: the weights that are not zero first, by decreasing weight, equal weights by
    increasing joint, and no joint twice among them."""
    K = W.shape[1]
    live = W > 0
    if K < 2:
        return True
    a, b = W[:, :-1], W[:, 1:]
    ordered = ~live[:, 1:] | (a > b) | ((a == b) & (J[:, :-1] < J[:, 1:]))
    if not ordered.all():
        return False
    for i in range(K):                     # no joint twice among the weights above zero
        for j in range(i + 1, K):
            if (live[:, j] & (J[:, i] == J[:, j])).any():
                return False
    return True


def _normalize_skin(J: np.ndarray, W: np.ndarray, first_joint: str, warn, positions: np.ndarray | None = None) -> Skin:
    """Skin of (V, K) joints and weights: a joint listed twice on a vertex summed, sorted by
    decreasing weight, renormalized; a vertex with no weight is bound to joint 0 (named
    ``first_joint`` in the warning)."""
    if _in_order(J, W):
        # The usual file (weights by decreasing size, no joint twice): the sorts below would
        # leave it as it is (issue 17: two row sorts of a 900k-vertex skin in `info`).
        J, W = J.copy(), np.array(W, dtype=np.float64, copy=True)
        dup = None
    else:
        order = np.argsort(J, axis=1, kind="stable")
        J = np.take_along_axis(J, order, 1)
        W = np.take_along_axis(W, order, 1)
        dup = np.zeros_like(W, dtype=bool)
        dup[:, 1:] = (J[:, 1:] == J[:, :-1]) & (W[:, 1:] > 0)
    if dup is not None and dup.any():
        # Each repeat's weight goes to the first slot of its run of equal joints (in slot
        # order, as a loop would add them), over all vertices at once.
        V, K = W.shape
        start = np.tile(np.arange(K), (V, 1))
        for k in range(1, K):
            start[:, k] = np.where(dup[:, k], start[:, k - 1], k)
        moved = W * dup
        W = W * ~dup
        np.add.at(W.reshape(-1), (np.arange(V)[:, None] * K + start).reshape(-1)[dup.reshape(-1)],
                  moved.reshape(-1)[dup.reshape(-1)])
    if dup is not None:
        order = np.argsort(-W, axis=1, kind="stable")
        J = np.take_along_axis(J, order, 1)
        W = np.take_along_axis(W, order, 1)
    J[W <= 0] = 0
    W[W <= 0] = 0.0
    s = W.sum(axis=1)
    zero = s <= 0
    if zero.any() and positions is not None and (~zero).any():
        # A vertex with no weight (or only NaN ones) takes the skin of the nearest vertex
        # that has one: bound to the first joint, it would stay behind at rest while the
        # body around it moves.
        from scipy.spatial import cKDTree
        _, near = cKDTree(positions[~zero]).query(positions[zero])
        src = np.nonzero(~zero)[0][near]
        warn("zerow", f"{int(zero.sum())} vertices have no skin weight; they take the nearest weighted vertex's")
        W[zero], J[zero] = W[src], J[src]
        s = W.sum(axis=1)
    elif zero.any():
        warn("zerow", f"{int(zero.sum())} vertices have no skin weight; bound to joint {first_joint!r}")
        W[zero, 0], J[zero, 0] = 1.0, 0
        s = W.sum(axis=1)
    if np.abs(s - 1).max() > 1e-3:
        warn("unnorm", f"{int((np.abs(s - 1) > 1e-3).sum())} vertices have skin weights not summing "
                       f"to 1 (range {s.min():.3g}..{s.max():.3g}); renormalized")
    W /= s[:, None]
    keep = max(int((W > 0).sum(axis=1).max()), 1)
    return Skin(J[:, :keep].copy(), W[:, :keep].copy())
