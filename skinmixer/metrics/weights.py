"""The report's ``weights`` section, measured on the output skin (contract 3)."""

from __future__ import annotations

import numpy as np

from ..model import Model
from ..transfer import cap_weights
from .mesh import face_provenance


def weight_metrics(model: Model, inputs: dict[str, Model] | None = None, bone_maps: dict | None = None) -> dict:
    """Influence count and weight-sum error of ``model``'s skin and, given the inputs and
    their bone maps ({name: (J_i,) output joint of each input joint}), the largest L1
    difference between a preserved vertex's weights and its source's, mapped onto the
    output skeleton and cut to the output's influence count (paper section 7: the artists'
    weights are kept)."""
    w = model.skin.weights
    out = {"max_influences": int((w > 0).sum(axis=1).max()) if len(w) else 0,
           "max_sum_error": float(np.abs(w.sum(axis=1) - 1).max()) if len(w) else 0.0}
    if inputs is None or bone_maps is None:
        return out
    names = list(inputs)
    T = model.mesh.triangles
    fm, fs = face_provenance(model.mesh.positions, T, [inputs[n].mesh for n in names])
    J = model.skeleton.n_joints
    k = model.skin.joints.shape[1]
    dense = model.skin.dense(J)
    l1 = 0.0
    for mi, n in enumerate(names):
        faces = np.nonzero(fm == mi)[0]
        if not len(faces):
            continue
        mine = T[faces].ravel()
        theirs = inputs[n].mesh.triangles[fs[faces]].ravel()
        src = inputs[n].skin
        ref = np.zeros((len(theirs), J))
        rows = np.repeat(np.arange(len(theirs)), src.joints.shape[1])
        np.add.at(ref, (rows, np.asarray(bone_maps[n])[src.joints[theirs]].ravel()), src.weights[theirs].ravel())
        # The source's weights, cut to the output's influence count and renormalized.
        ref = cap_weights(ref, k).dense(J)
        l1 = max(l1, float(np.abs(dense[mine] - ref).sum(axis=1).max()))
    out["preserved_weight_l1"] = l1
    return out
