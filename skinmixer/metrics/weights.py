"""The report's ``weights`` section, measured on the output skin (contract 3)."""

from __future__ import annotations

import numpy as np

from ..model import Model, Skin
from ..geometry.edges import unique_pairs
from ..transfer import cap_weights, remap_skin
from .mesh import face_provenance


def weight_metrics(model: Model, inputs: dict[str, Model] | None = None, bone_maps: dict | None = None,
                   provenance=None) -> dict:
    """Influence count and weight-sum error of ``model``'s skin and, given the inputs and
    their bone maps ({name: (J_i,) output joint of each input joint}), the largest L1
    difference between a preserved vertex's weights and its source's, mapped onto the
    output skeleton and cut to the output's influence count (paper section 7: the artists'
    weights are kept); ``provenance`` is :func:`.mesh.face_provenance` when already known."""
    w = model.skin.weights
    out = {"max_influences": int((w > 0).sum(axis=1).max()) if len(w) else 0,
           "max_sum_error": float(np.abs(w.sum(axis=1) - 1).max()) if len(w) else 0.0}
    if inputs is None or bone_maps is None:
        return out
    names = list(inputs)
    T = model.mesh.triangles
    fm, fs = provenance if provenance is not None else face_provenance(model.mesh.positions, T,
                                                                       [inputs[n].mesh for n in names])
    J = model.skeleton.n_joints
    k = model.skin.joints.shape[1]
    mine_w = model.skin.sparse(J)
    l1 = 0.0
    for mi, n in enumerate(names):
        faces = np.nonzero(fm == mi)[0]
        if not len(faces):
            continue
        # Each (output vertex, source vertex) corner pair once.
        pairs = unique_pairs(np.stack([T[faces].ravel(), inputs[n].mesh.triangles[fs[faces]].ravel()], axis=1))
        mine, theirs = pairs[:, 0], pairs[:, 1]
        src = inputs[n].skin
        # The source's weights through the bone map, cut to the output's influence count.
        ref = cap_weights(remap_skin(Skin(src.joints[theirs], src.weights[theirs]), np.asarray(bone_maps[n]), J),
                          k).sparse(J)
        l1 = max(l1, float(abs(mine_w[mine] - ref).sum(axis=1).max()))
    out["preserved_weight_l1"] = l1
    return out
