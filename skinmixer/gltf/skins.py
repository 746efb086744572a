"""The skeleton of a glTF document: which nodes are joints, their order, rest transforms
and bind matrices.

The joints are the skins' joints, the animated nodes above them or above a rigid mesh, and
every node lying between two joints. Static ancestors of the root joints are folded into
them when they are similarities, else become joints themselves. Skins that list a joint
twice, or joints outside the scene, are rejected; so are inverse bind matrices that are
not invertible affine matrices.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass

import numpy as np

from ..limits import limit, over
from ..errors import GltfError
from ..model import Skeleton
from ..transforms import decompose_matrix, invert_affine, quat_mul, quat_normalize
from .accessors import FLOAT, read_accessor
from .animations import animated_nodes
from .document import Document
from .scene import NodeGraph



@dataclass
class Rig:
    """The skeleton, and how the document's nodes and skins map onto it.

    Attributes
    ----------
    skeleton : Skeleton
    jindex : {node index: joint index}
    skin_joints : {skin index: list of its joint nodes}, for the skins the scene uses
    skin_ibms : {skin index: (n, 4, 4) float64 inverse bind matrices, one per joint node}
    fold_trs : {joint index: (matrix (4, 4), rotation (4,), scale float)}, the static
        similarity folded into that root joint (its tracks are re-expressed under it)
    """

    skeleton: Skeleton
    jindex: dict[int, int]
    skin_joints: dict[int, list[int]]
    skin_ibms: dict[int, np.ndarray]
    fold_trs: dict[int, tuple]


def read_rig(doc: Document, g: NodeGraph, mesh_nodes: list[int], warn) -> Rig:
    """The skeleton driving the scene's meshes ``mesh_nodes``.

    ``warn(key, message)`` logs a message once per key. Raises GltfError where the file has
    no skin and no animated node, or too many joints.
    """
    nodes = doc.array("nodes")
    scene = set(g.in_scene)
    skins = doc.array("skins")
    skin_joints: dict[int, list[int]] = {}
    skin_ibms: dict[int, np.ndarray] = {}
    for i in mesh_nodes:
        if "skin" in nodes[i]:
            doc.get("skins", nodes[i]["skin"], f"nodes[{i}].skin")
            k = nodes[i]["skin"]
            if k not in skin_joints:
                skin_joints[k], skin_ibms[k] = _read_skin(doc, k, skins[k], scene)
    animated = animated_nodes(doc)
    joint_set: set[int] = set()
    for js in skin_joints.values():
        joint_set.update(js)
    # Animated nodes above a skin's joints or above a rigid mesh drive what we see.
    rigid = [i for i in mesh_nodes if "skin" not in nodes[i]]
    above: set[int] = set()          # nodes already walked as an ancestor, with all above them
    for i in list(joint_set) + rigid:
        if i in animated and i in rigid:
            joint_set.add(i)
        for a in g.ancestors(i):
            if a in animated:
                joint_set.add(a)
            if a in above:
                break                # linear in the tree's size, however deep it is
            above.add(a)
    if not joint_set:
        raise GltfError(doc.path, "skins", "no skin and no animated node: not a rigged model")
    _close_paths(g, joint_set)
    root_fold = _fold_roots(g, joint_set)
    order = _joint_order(g, skin_joints, joint_set)
    jindex = {n: k for k, n in enumerate(order)}
    if len(order) > limit("joints"):
        raise GltfError(doc.path, "skins", f"{len(order)} joints exceed {over('joints')}")
    skeleton, fold_trs = _skeleton(doc, g, order, jindex, root_fold, skin_joints, skin_ibms, warn)
    return Rig(skeleton, jindex, skin_joints, skin_ibms, fold_trs)


def invertible(m: np.ndarray) -> bool:
    """Whether the linear part of the (4, 4) matrix ``m`` is invertible, relative to its scale."""
    a = m[:3, :3]
    scale = np.abs(a).max()
    return bool(scale > 0 and abs(np.linalg.det(a)) > 1e-12 * scale ** 3)


def _read_skin(doc: Document, k: int, skin: dict, scene: set) -> tuple[list[int], np.ndarray]:
    """Joint nodes of ``skins[k]`` and their (n, 4, 4) inverse bind matrices, checked."""
    where = f"skins[{k}]"
    joints = doc.index_list(skin, where, "joints", "nodes")
    if not joints:
        raise doc.error(f"{where}.joints", "is empty")
    if len(set(joints)) != len(joints):
        raise doc.error(f"{where}.joints", "lists a node twice")
    for m, j in enumerate(joints):
        if j not in scene:
            raise doc.error(f"{where}.joints[{m}]", f"nodes[{j}] is not in the scene")
    if "inverseBindMatrices" in skin:
        ibm = read_accessor(doc, skin["inverseBindMatrices"], f"{where}.inverseBindMatrices",
                            ("MAT4",), FLOAT)
        if ibm.shape[0] < len(joints):
            raise doc.error(f"{where}.inverseBindMatrices", f"has {ibm.shape[0]} matrices for {len(joints)} joints")
        ibm = ibm[: len(joints)].reshape(-1, 4, 4).transpose(0, 2, 1)   # column-major
        bad = np.abs(ibm[:, 3] - [0, 0, 0, 1]).max(axis=1) > 1e-5
        det = np.linalg.det(ibm[:, :3, :3])
        scale = np.abs(ibm[:, :3, :3]).max(axis=(1, 2)) ** 3
        bad |= ~(np.abs(det) > 1e-12 * np.maximum(scale, 1e-300))
        if bad.any():
            raise doc.error(f"{where}.inverseBindMatrices", f"matrix {int(np.argmax(bad))} is not an invertible affine matrix")
        ibm[:, 3] = [0, 0, 0, 1]
    else:
        ibm = np.tile(np.eye(4), (len(joints), 1, 1))
    return joints, ibm


def _close_paths(g: NodeGraph, joint_set: set[int]):
    """Add every node lying between two joints (a non-joint node inside the hierarchy)."""
    for j in list(joint_set):
        chain = []
        for a in g.ancestors(j):
            if a in joint_set:
                joint_set.update(chain)
                break
            chain.append(a)


def _fold_roots(g: NodeGraph, joint_set: set[int]) -> dict[int, np.ndarray]:
    """Decide how the static ancestors above each root joint enter the skeleton.

    A similarity (rotation, translation, uniform scale) is folded into the root's rest
    transform and tracks; anything else makes the ancestors joints themselves (added to
    ``joint_set``). Returns {root joint node: (4, 4) world matrix of its parent} of the folds.
    """
    root_fold: dict[int, np.ndarray] = {}
    changed = True
    while changed:
        changed = False
        for j in sorted(joint_set):
            p = int(g.parents[j])
            if p < 0 or p in joint_set:
                continue
            above = g.world[p]
            _, _, s, ok = decompose_matrix(above)
            if ok and np.ptp(np.abs(s)) <= 1e-6 * np.abs(s).max() and (s > 0).all():
                root_fold[j] = above
            else:
                joint_set.update(g.ancestors(j))
                changed = True
                break
    return {j: m for j, m in root_fold.items() if int(g.parents[j]) not in joint_set}


def _joint_order(g: NodeGraph, skin_joints: dict[int, list[int]], joint_set: set[int]) -> list[int]:
    """Topological order (parents first) that keeps the skins' joint order where it can."""
    rank: dict[int, int] = {}
    for js in skin_joints.values():
        for j in js:
            rank.setdefault(j, len(rank))
    key = {j: (rank.get(j, len(rank)), j) for j in joint_set}
    heap = [key[j] for j in joint_set if int(g.parents[j]) not in joint_set]
    heapq.heapify(heap)
    kids: dict[int, list[int]] = {}
    for j in joint_set:
        p = int(g.parents[j])
        if p in joint_set:
            kids.setdefault(p, []).append(j)
    order = []
    while heap:
        _, j = heapq.heappop(heap)
        order.append(j)
        for c in kids.get(j, []):
            heapq.heappush(heap, key[c])
    return order


def _skeleton(doc: Document, g: NodeGraph, order: list[int], jindex: dict[int, int],
              root_fold: dict[int, np.ndarray], skin_joints: dict[int, list[int]],
              skin_ibms: dict[int, np.ndarray], warn) -> tuple[Skeleton, dict[int, tuple]]:
    """The Skeleton of the joint nodes ``order``, and the folds by joint index (``Rig.fold_trs``)."""
    J = len(order)
    parents = np.array([jindex.get(int(g.parents[n]), -1) for n in order], dtype=np.int64)
    T, R, S = g.translations[order].copy(), g.rotations[order].copy(), g.scales[order].copy()
    fold_trs: dict[int, tuple] = {}
    for k, n in enumerate(order):
        if n in root_fold:
            ft, fr, fs, _ = decompose_matrix(root_fold[n])
            fold_trs[k] = (root_fold[n], fr, float(fs[0]))
            T[k] = (root_fold[n] @ np.append(T[k], 1.0))[:3]
            R[k] = quat_mul(fr, R[k])
            S[k] = fs[0] * S[k]
    bind = np.empty((J, 4, 4))
    have = np.zeros(J, dtype=bool)
    for k_skin, joints in skin_joints.items():
        inv = invert_affine(skin_ibms[k_skin])
        for m, n in enumerate(joints):
            k = jindex[n]
            if not have[k]:
                bind[k], have[k] = inv[m], True
    for k, n in enumerate(order):
        if not have[k]:
            if not invertible(g.world[n]):
                raise doc.error(f"nodes[{n}]", "a joint outside every skin has a zero scale at rest")
            bind[k] = g.world[n]
    names = _joint_names(doc.array("nodes"), order, warn)
    return Skeleton(names, parents, T, quat_normalize(R), S, bind), fold_trs


def _joint_names(nodes: list[dict], order: list[int], warn) -> list[str]:
    """Unique joint names: the node's, ``joint_<node index>`` for an unnamed one, ``.001``
    suffixes for repeats."""
    names, used = [], set()
    for n in order:
        name = nodes[n].get("name")
        if not isinstance(name, str) or not name.strip():
            name = f"joint_{n}"
            warn("unnamed", "some joints have no name; named joint_<node index>")
        base, m = name, 1
        while name in used:
            name = f"{base}.{m:03d}"
            m += 1
        if name != base:
            warn("dupname", f"duplicate joint name {base!r} renamed {name!r}")
        used.add(name)
        names.append(name)
    return names
