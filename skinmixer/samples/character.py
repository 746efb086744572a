"""Turn a box-modelled mesh and a rig into a :class:`~skinmixer.model.Model`.

Steps: drop unreferenced vertices, heat-diffusion weights on the welded mesh, normals,
a UV atlas (one tile per grid; vertices split along UV seams as in any real asset), one
material per part colour, and rounding of every number to a fixed grid so that the files
come out byte-identical on any machine (a last-bit difference in a sine or a sparse solve
cannot survive rounding to 1e-6).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model import Clip, Materials, Mesh, Model, Skin
from .boxmodel import Builder
from .rig import Rig, heat_weights
from ..geometry.normals import vertex_normals as _vertex_normals


@dataclass
class Part:
    """How one labelled set of quads is shaded and skinned.

    material : key into the material table
    joints : joints the part's vertices may take weight from (nearest-bone candidates)
    rigid : bind the whole part with weight 1 to this joint (props, eyes)
    """

    material: str
    joints: tuple[str, ...] = ()
    rigid: str | None = None



def build_model(name: str, b: Builder, rig: Rig, parts: dict[str, Part], colors: dict[str, tuple],
                clips: list[Clip]) -> Model:
    """Assemble a sample character (see the module docstring)."""
    quads, quv, qgrid, qpart = b.live()
    P = b.positions
    used = np.unique(quads)
    remap = -np.ones(len(P), dtype=np.int64)
    remap[used] = np.arange(len(used))
    quads = remap[quads]
    # Stand on the ground: the lowest vertex at y = 0 (joints move with the mesh).
    lift = np.array([0.0, -P[used, 1].min(), 0.0])
    V = np.round(P[used] + lift, 5)
    rig.positions = [p + lift for p in rig.positions]
    rig.tips = {k: v + lift for k, v in rig.tips.items()}
    for clip in clips:
        for tr in clip.tracks:
            if tr.path == "translation" and rig.parents[tr.joint] < 0:
                tr.values = np.round(tr.values + lift, 6)
    tri_q = np.stack([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]], axis=1).reshape(-1, 3)
    # Skinning on the welded mesh (before UV seams split vertices).
    J = len(rig.names)
    allowed = np.zeros((len(V), J), dtype=bool)
    rigid = -np.ones(len(V), dtype=np.int64)
    for q, pname in zip(quads, qpart):
        spec = parts[pname]
        if spec.rigid:
            rigid[q] = rig.names.index(spec.rigid)
            allowed[q, rig.names.index(spec.rigid)] = True
        for jn in spec.joints:
            allowed[q, rig.names.index(jn)] = True
    skin = heat_weights(V, tri_q, rig, allowed, rigid)
    normals = _vertex_normals(V, tri_q)
    # UV atlas: grid g gets tile g of a square layout.
    n_tiles = int(qgrid.max()) + 1
    side = int(np.ceil(np.sqrt(n_tiles)))
    tile = np.stack([qgrid % side, qgrid // side], axis=1)[:, None, :].astype(np.float64)
    uv = (tile + 0.02 + 0.96 * quv) / side
    uv = np.round(uv, 6)
    # Split vertices whose corners disagree on UV.
    corner_v = quads.reshape(-1)
    corner_uv = uv.reshape(-1, 2)
    key = np.concatenate([corner_v[:, None].astype(np.float64), corner_uv], axis=1)
    uniq, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    order = np.argsort(first, kind="stable")
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    new_of_corner = rank[inverse.reshape(-1)]
    src = corner_v[first[order]]
    quads_out = new_of_corner.reshape(-1, 4)
    tris = np.stack([quads_out[:, [0, 1, 2]], quads_out[:, [0, 2, 3]]], axis=1).reshape(-1, 3)
    mat_names = list(dict.fromkeys(parts[p].material for p in qpart))
    mat_index = {m: i for i, m in enumerate(mat_names)}
    face_mat = np.repeat([mat_index[parts[p].material] for p in qpart], 2)
    # Faces grouped by material, quad pairs kept adjacent (the writer emits one primitive each).
    order_f = np.argsort(face_mat, kind="stable")
    tris, face_mat = tris[order_f], face_mat[order_f]
    weights = np.round(skin.weights[src], 6)
    weights /= weights.sum(axis=1, keepdims=True)
    mesh = Mesh(V[src], tris, face_mat.astype(np.int64), np.round(normals[src], 6),
                [corner_uv[first[order]]], [], [])
    materials = Materials(materials=[
        {"name": m, "pbrMetallicRoughness": {"baseColorFactor": [float(c) for c in colors[m]],
                                             "metallicFactor": 0.0, "roughnessFactor": 0.7}}
        for m in mat_names])
    return Model(name, mesh, rig.skeleton(), Skin(skin.joints[src], weights), clips, materials)
