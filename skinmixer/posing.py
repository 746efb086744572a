"""Preliminary positioning and deformation of the inputs (paper section 4.1).

* :func:`apply_pose` - the user's optional per-joint rotations (the paper's Fig. 3): the
  posed shape becomes the model's new rest and bind pose, clips keep playing on top.
* :func:`propagate_translations` - the per-bone translations that bring each fused donor
  joint onto its target, spread over the rest of the donor skeleton by Laplacian
  (harmonic) interpolation with the assigned joints fixed. One fused joint gives the same
  translation everywhere (a rigid move); several deform the donor smoothly (Fig. 4).
* :func:`translate_joints` - applies per-joint translations: the mesh is deformed by
  skinning (DQS of pure translations equals their weighted sum), binds, rest offsets and
  translation keys follow.
"""

from __future__ import annotations

import copy

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components
from scipy.sparse.linalg import spsolve

from .model import Clip, Model, Skeleton, Track
from .normalize import rotation_free
from .skinning import deform_mesh, global_transforms, local_poses, skinning_matrices
from .transforms import euler_to_quat, quat_mul, quat_normalize


def _tree_laplacian(parents: np.ndarray) -> sp.csr_matrix:
    J = len(parents)
    child = np.nonzero(parents >= 0)[0]
    A = sp.coo_matrix((np.ones(2 * len(child)), (np.r_[child, parents[child]], np.r_[parents[child], child])),
                      shape=(J, J)).tocsr()
    return (sp.diags(np.asarray(A.sum(axis=1)).ravel()) - A).tocsr()


def propagate_translations(parents: np.ndarray, fixed: dict[int, np.ndarray]) -> np.ndarray:
    """Harmonic interpolation of per-joint translations over a skeleton tree.

    Parameters
    ----------
    parents : (J,) int parent indices (-1 for roots)
    fixed : {joint: (3,) translation} for the assigned joints

    Returns
    -------
    (J, 3) translations: the fixed values where given; elsewhere each joint's value is
    the mean of its neighbours' (the steady state of Laplacian smoothing). A tree
    component without an assigned joint takes the mean of the assigned values.
    """
    J = len(parents)
    d = np.zeros((J, 3))
    if not fixed:
        return d
    idx = np.array(sorted(fixed))
    d[idx] = np.array([fixed[i] for i in idx])
    L = _tree_laplacian(np.asarray(parents))
    free = np.setdiff1d(np.arange(J), idx)
    if free.size:
        n, comp = connected_components(abs(L), directed=False)
        anchored = np.isin(comp, comp[idx])
        solve = free[anchored[free]]
        if solve.size:
            Lff = L[solve][:, solve].tocsc()
            rhs = -(L[solve][:, idx] @ d[idx])
            d[solve] = np.atleast_2d(spsolve(Lff, rhs)).reshape(len(solve), 3)
        d[free[~anchored[free]]] = d[idx].mean(axis=0)
    return d


def translate_joints(model: Model, d: np.ndarray) -> Model:
    """Move every joint j by ``d[j]`` (world space) and deform the mesh with it.

    Parameters
    ----------
    d : (J, 3) translations
    """
    sk = model.skeleton
    out = copy.copy(model)
    mesh = copy.copy(model.mesh)
    shift = np.einsum("vk,vki->vi", model.skin.weights, d[model.skin.joints])
    mesh.positions = model.mesh.positions + shift
    out.mesh = mesh
    bind = sk.bind_matrices.copy()
    bind[:, :3, 3] += d
    # Offsets change in the parent's rest frame: the bones stretch or shrink.
    T, R, S = local_poses(sk, None, [0.0])
    G = global_transforms(sk, T, R, S)[0]
    delta = np.empty_like(d)
    for j, p in enumerate(sk.parents):
        world = d[j] - (d[p] if p >= 0 else 0.0)
        delta[j] = world if p < 0 else np.linalg.solve(G[p, :3, :3], world)
    out.skeleton = Skeleton(list(sk.names), sk.parents.copy(), sk.translations + delta, sk.rotations.copy(),
                            sk.scales.copy(), bind)
    out.clips = [Clip(c.name, [Track(t.joint, t.path, t.times,
                                     t.values + (delta[t.joint] if t.interpolation != "CUBICSPLINE"
                                                 else np.array([0.0, 1.0, 0.0])[:, None] * delta[t.joint])
                                     if t.path == "translation" else t.values, t.interpolation)
                               for t in c.tracks], c.morph_tracks) for c in model.clips]
    return out


def apply_pose(model: Model, rotations: dict[str, tuple[float, float, float]]) -> Model:
    """Pose joints (XYZ Euler degrees, in the parent's axes) and make that the new rest and bind.

    The mesh is deformed by DQS; clip rotations of a posed joint are pre-multiplied by
    its pose rotation, so clips play on the posed shape; binds are made rotation-free
    again afterwards.
    """
    if not rotations:
        return model
    sk = model.skeleton
    P = {sk.index(name): euler_to_quat(rot) for name, rot in rotations.items()}
    rest = sk.rotations.copy()
    for j, q in P.items():
        rest[j] = quat_mul(q, rest[j])
    posed_sk = Skeleton(list(sk.names), sk.parents.copy(), sk.translations.copy(), quat_normalize(rest),
                        sk.scales.copy(), sk.bind_matrices.copy())
    T, R, S = local_poses(posed_sk, None, [0.0])
    G = global_transforms(posed_sk, T, R, S)[0]
    M = skinning_matrices(sk, G)
    out = copy.copy(model)
    out.mesh = deform_mesh(model.mesh, model.skin, M, "dqs")
    out.skeleton = Skeleton(posed_sk.names, posed_sk.parents, posed_sk.translations, posed_sk.rotations,
                            posed_sk.scales, G)
    clips = []
    for c in model.clips:
        tracks = []
        for t in c.tracks:
            v = t.values
            if t.path == "rotation" and t.joint in P:
                v = quat_mul(np.broadcast_to(P[t.joint], v.shape), v)
            tracks.append(Track(t.joint, t.path, t.times, v, t.interpolation))
        clips.append(Clip(c.name, tracks, c.morph_tracks))
    out.clips = clips
    return rotation_free(out)

