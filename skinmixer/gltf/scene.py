"""The node graph of a glTF document: checked parents, local TRS, scene membership.

A glTF node graph must be a set of disjoint strict trees. This module checks that
(no cycles, no node with two parents, every index in range) iteratively - never by
recursion, which a deep or cyclic file could exhaust.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..limits import limit, over
from ..transforms import decompose_matrix, trs_to_matrix
from .document import Document


@dataclass
class NodeGraph:
    """Checked node hierarchy.

    Attributes
    ----------
    parents : (N,) int64, -1 for roots
    children : list of list of int
    translations, rotations, scales : (N,3), (N,4), (N,3) local rest TRS
    in_scene : list of node indices reachable from the chosen scene, parents first
    world : (N, 4, 4) rest global matrices (valid for nodes in the scene)
    """

    parents: np.ndarray
    children: list[list[int]]
    translations: np.ndarray
    rotations: np.ndarray
    scales: np.ndarray
    in_scene: list[int]
    world: np.ndarray

    def ancestors(self, node: int):
        """Ancestors of ``node``, nearest first, lazily (a caller that stops at the first
        joint above walks one step, not the whole depth of a deep file)."""
        p = int(self.parents[node])
        while p >= 0:
            yield p
            p = int(self.parents[p])


def _local_trs(doc: Document, node: dict, where: str):
    if "matrix" in node:
        for key in ("translation", "rotation", "scale"):
            if key in node:
                raise doc.error(where, f"has both matrix and {key}")
        m = np.array(doc.numbers(node, where, "matrix", 16)).reshape(4, 4).T   # column-major
        if np.abs(m[3] - [0, 0, 0, 1]).max() > 1e-6:
            raise doc.error(f"{where}.matrix", "is not affine (last row must be 0, 0, 0, 1)")
        t, r, s, ok = decompose_matrix(m)
        if not ok:
            raise doc.error(f"{where}.matrix", "is not decomposable into translation, rotation, scale")
        return t, r, s
    t = doc.numbers(node, where, "translation", 3, [0.0, 0.0, 0.0])
    r = np.array(doc.numbers(node, where, "rotation", 4, [0.0, 0.0, 0.0, 1.0]))
    s = doc.numbers(node, where, "scale", 3, [1.0, 1.0, 1.0])
    norm = float(np.linalg.norm(r))
    if abs(norm - 1.0) > 1e-2:
        raise doc.error(f"{where}.rotation", f"is not a unit quaternion (length {norm:.4g})")
    return np.array(t), r / norm, np.array(s)




def read_nodes(doc: Document) -> NodeGraph:
    """Check the node graph and the default scene of ``doc``."""
    nodes = doc.array("nodes")
    n = len(nodes)
    if n > limit("nodes"):
        raise doc.error("nodes", f"{n} nodes exceed {over('nodes')}")
    parents = np.full(n, -1, dtype=np.int64)
    children: list[list[int]] = []
    T, R, S = np.zeros((n, 3)), np.zeros((n, 4)), np.ones((n, 3))
    for i, node in enumerate(nodes):
        where = f"nodes[{i}]"
        kids = doc.index_list(node, where, "children", "nodes")
        for k, c in enumerate(kids):
            if c == i:
                raise doc.error(f"{where}.children[{k}]", "a node cannot be its own child")
            if parents[c] >= 0:
                raise doc.error(f"{where}.children[{k}]", f"nodes[{c}] already has parent nodes[{parents[c]}]")
            parents[c] = i
        children.append(kids)
        T[i], R[i], S[i] = _local_trs(doc, node, where)
    # With one parent per node, a cycle is a chain that never reaches a root.
    state = np.zeros(n, dtype=np.int8)   # 0 unknown, 1 on the current walk, 2 reaches a root
    for i in range(n):
        walk, p = [], i
        while p >= 0 and state[p] == 0:
            state[p] = 1
            walk.append(p)
            p = int(parents[p])
        if p >= 0 and state[p] == 1:
            raise doc.error(f"nodes[{p}]", "is part of a cycle in the node hierarchy")
        state[walk] = 2
    scenes = doc.array("scenes")
    if scenes:
        s_index = doc.integer(doc.json, "", "scene", 0)
        scene = doc.get("scenes", s_index, "scene")
        roots = doc.index_list(scene, f"scenes[{s_index}]", "nodes", "nodes")
        for k, r in enumerate(roots):
            if parents[r] >= 0:
                raise doc.error(f"scenes[{s_index}].nodes[{k}]", f"nodes[{r}] is not a root node")
        if len(set(roots)) != len(roots):
            raise doc.error(f"scenes[{s_index}].nodes", "lists a node twice")
    else:
        roots = [i for i in range(n) if parents[i] < 0]
    local = trs_to_matrix(T, R, S)
    world = np.tile(np.eye(4), (n, 1, 1))
    order: list[int] = []
    stack = list(reversed(roots))
    while stack:
        i = stack.pop()
        order.append(i)
        p = int(parents[i])
        world[i] = local[i] if p < 0 else world[p] @ local[i]
        stack.extend(reversed(children[i]))
        if not np.isfinite(world[i]).all():
            raise doc.error(f"nodes[{i}]", "global transform overflows (transforms too large)")
    return NodeGraph(parents, children, T, R, S, order, world)
