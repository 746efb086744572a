"""Bring a model to the frame every later stage assumes (reference implementation section 1.1).

1. **Rest = bind.** Where every joint's rest transform differs from its bind transform by
   the same rigid offset X (COLLADA's Z-up mesh space under a Y-up skeleton), bake X into
   the mesh and the binds, so bind space is the space the character is shown in.
2. **Rotation-free binds.** Every joint's bind matrix becomes a pure translation; rest
   and clip local transforms are re-expressed so that every posed mesh is unchanged. Joint
   frames are then world-axis aligned, which makes local rotations comparable across
   skeletons (the animation stage relies on it).
3. **Scale.** A uniform factor on positions, binds and translations.

Each function returns a new :class:`~skinmixer.model.Model`; inputs are not modified.
"""

from __future__ import annotations

import copy
import dataclasses
import logging

import numpy as np

from .model import Clip, Mesh, Model, Skeleton, Track
from .skinning import deform_mesh, global_transforms, lbs, local_poses
from .transforms import decompose_matrix, invert_affine, quat_conj, quat_mul, quat_normalize, quat_to_matrix

log = logging.getLogger("skinmixer.normalize")


def _transform_mesh(mesh: Mesh, X: np.ndarray) -> Mesh:
    lin = X[:3, :3]
    out = copy.copy(mesh)
    out.positions = mesh.positions @ lin.T + X[:3, 3]
    if mesh.normals is not None:
        n = mesh.normals @ np.linalg.inv(lin)
        out.normals = n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-20)
    out.morph_targets = [dataclasses.replace(t, positions=t.positions @ lin.T,
                                      normals=None if t.normals is None else t.normals @ np.linalg.inv(lin))
                         for t in mesh.morph_targets]
    return out


def bake_rest_offset(model: Model, tol: float = 1e-5) -> Model:
    """Bake a rigid offset shared by every joint between rest and bind into the mesh.

    If ``G_j(rest) @ inv(bind_j)`` is the same matrix X for all joints (relative ``tol``),
    positions become ``X p`` and binds ``X bind``: every posed mesh is unchanged and the
    rest pose equals the bind pose. Otherwise the model is returned as is (its rest pose
    genuinely differs per joint) and a warning says so.
    """
    sk = model.skeleton
    T, R, S = local_poses(sk, None, [0.0])
    G = global_transforms(sk, T, R, S)[0]
    X = G @ invert_affine(sk.bind_matrices)
    scale = max(np.abs(X[:, :3]).max(), 1e-12)
    if np.abs(X - X[0]).max() > tol * scale:
        rest = lbs(model.mesh.positions, model.skin, X)
        ratio = _diagonal(model.mesh.positions) / max(_diagonal(rest), 1e-30)
        if not 0.5 <= ratio <= 2.0:
            # Bind space is not a space the character is shown in (robot_expressive's
            # bone-parented pieces are stacked near its origin at about 1/70 of their size):
            # mixing there would shrink the part to millimetres. Bind at the rest pose.
            log.warning("%s: its bind-pose mesh is %.3g x the size of its rest pose; re-bound at the rest pose "
                        "(vertices blended between joints may deform slightly differently)", model.name, ratio)
            return rebind_at_rest(model, X, G)
        log.warning("%s: the rest pose differs from the bind pose joint by joint; mixing uses the bind pose",
                    model.name)
        return model
    X = X[0]
    if np.abs(X - np.eye(4)).max() <= 1e-12 * scale:
        return model
    out = copy.copy(model)
    out.mesh = _transform_mesh(model.mesh, X)
    out.skeleton = dataclasses.replace(sk, bind_matrices=X @ sk.bind_matrices)
    return out


def _diagonal(p: np.ndarray) -> float:
    return float(np.linalg.norm(np.ptp(p, axis=0))) if len(p) else 0.0


def rebind_at_rest(model: Model, X: np.ndarray, G: np.ndarray) -> Model:
    """Make the rest pose the bind pose: positions become the rest-pose skinned positions
    and the binds the rest globals ``G`` (J, 4, 4); ``X`` (J, 4, 4) is ``G @ inv(bind)``.

    Exact wherever a vertex's influences share one ``X`` (every rigid piece); a vertex
    blended between joints whose rest and bind differ in different ways deforms slightly
    differently afterwards (linear blend skinning does not commute with re-binding).
    """
    out = copy.copy(model)
    out.mesh = deform_mesh(model.mesh, model.skin, X)
    out.skeleton = dataclasses.replace(model.skeleton, bind_matrices=G.copy())
    return out


def rotation_free(model: Model) -> Model:
    """Make bind matrices pure translations wherever that keeps every posed mesh exactly.

    With bind ``B_j = T(t_j) R_j s_j`` a local transform ``L_j = T(tau) R(q) S(sigma)``
    becomes ``tau' = s_p R_p tau``, ``q' = r_p q r_j^-1``, ``sigma' = sigma s_p / s_j`` (p the
    parent; identity for roots) and ``B'_j = T(t_j)``; exact for rest TRS and every
    keyframe, tangents included. A joint keeps its bind frame (and so stays exact) when
    that is impossible: non-uniform scale keys (squash and stretch) or a mirrored / non-
    uniformly scaled bind cannot be carried into an axis-aligned frame with T, R, S alone.
    :func:`free_mask` tells which joints were made rotation-free.
    """
    sk = model.skeleton
    t, r, s, ok = decompose_matrix(sk.bind_matrices)
    free = free_mask(model, s, ok)
    J = sk.n_joints
    r = np.where(free[:, None], r, [0.0, 0, 0, 1])
    s = np.where(free, s[:, 0], 1.0)
    par = sk.parents
    rp = np.where(par[:, None] >= 0, r[np.maximum(par, 0)], [0.0, 0, 0, 1])
    sp = np.where(par >= 0, s[np.maximum(par, 0)], 1.0)
    Rp = np.einsum("j,jab->jab", sp, quat_to_matrix(rp))
    rj_inv = quat_conj(r)

    def tr(j, path, values):
        if path == "translation":
            return values @ Rp[j].T
        if path == "rotation":
            return quat_mul(np.broadcast_to(rp[j], values.shape), quat_mul(values, np.broadcast_to(rj_inv[j], values.shape)))
        return values * (sp[j] / s[j])

    trans = np.stack([tr(j, "translation", sk.translations[j][None])[0] for j in range(J)])
    rots = quat_normalize(np.stack([tr(j, "rotation", sk.rotations[j][None])[0] for j in range(J)]))
    scales = np.stack([tr(j, "scale", sk.scales[j][None])[0] for j in range(J)])
    bind = sk.bind_matrices.copy()
    bind[free] = np.eye(4)
    bind[free, :3, 3] = t[free]
    clips = []
    for c in model.clips:
        tracks = []
        for k in c.tracks:
            v = tr(k.joint, k.path, k.values)
            if k.path == "rotation":
                v = v.copy()
                if k.interpolation == "CUBICSPLINE":
                    v[:, 1] = quat_normalize(v[:, 1])
                else:
                    v = quat_normalize(v)
            tracks.append(Track(k.joint, k.path, k.times, v, k.interpolation))
        clips.append(Clip(c.name, tracks, c.morph_tracks))
    kept = [sk.names[j] for j in np.nonzero(~free)[0]]
    if kept:
        log.info("%s: %d joints keep their bind rotation (non-uniform scale keys or mirrored binds): %s",
                 model.name, len(kept), ", ".join(kept[:6]) + (" ..." if len(kept) > 6 else ""))
    out = copy.copy(model)
    out.skeleton = Skeleton(list(sk.names), sk.parents.copy(), trans, rots, scales, bind)
    out.clips = clips
    return out


def free_mask(model: Model, s: np.ndarray | None = None, ok: np.ndarray | None = None) -> np.ndarray:
    """(J,) bool: joints whose bind can become a pure translation exactly.

    A joint qualifies when its bind has a positive uniform scale (no mirror, no shear)
    and its rest and keyed scales are uniform (or its bind does not rotate).
    """
    sk = model.skeleton
    if s is None:
        _, r, s, ok = decompose_matrix(sk.bind_matrices)
    _, r, _, _ = decompose_matrix(sk.bind_matrices)
    uniform_bind = ok & (np.ptp(s, axis=1) <= 1e-5 * np.abs(s).max(axis=1)) & (s[:, 0] > 0)
    rotates = np.abs(np.abs(r[:, 3]) - 1) > 1e-9
    squash = np.zeros(sk.n_joints, dtype=bool)

    def nonuniform(v):
        v = v.reshape(-1, 3)
        # Below 0.01 % it is keyframe compression noise, not squash and stretch.
        return bool((np.ptp(v, axis=1) > 1e-4 * np.abs(v).max(axis=1)).any())

    for j in range(sk.n_joints):
        squash[j] = nonuniform(sk.scales[j])
    for c in model.clips:
        for k in c.tracks:
            if k.path == "scale" and not squash[k.joint]:
                squash[k.joint] = nonuniform(k.values)
    return uniform_bind & ~(squash & rotates)


def scale_model(model: Model, k: float) -> Model:
    """Scale a model uniformly by ``k`` about the origin."""
    if k == 1.0:
        return model
    out = copy.copy(model)
    X = np.diag([k, k, k, 1.0])
    out.mesh = _transform_mesh(model.mesh, X)
    out.mesh.normals = model.mesh.normals
    sk = model.skeleton
    bind = sk.bind_matrices.copy()
    bind[:, :3, 3] *= k
    out.skeleton = dataclasses.replace(sk, translations=sk.translations * k, bind_matrices=bind)
    out.clips = [Clip(c.name, [Track(t.joint, t.path, t.times, t.values * k if t.path == "translation" else t.values,
                                     t.interpolation) for t in c.tracks], c.morph_tracks) for c in model.clips]
    return out


def height(model: Model) -> float:
    """Rest-pose extent along Y (up)."""
    from .skinning import rest_bounds
    lo, hi, _ = rest_bounds(model)
    return float(hi[1] - lo[1])


def normalize(model: Model, scale: float = 1.0) -> Model:
    """Rest = bind where possible, rotation-free binds, then a uniform ``scale``."""
    return scale_model(rotation_free(bake_rest_offset(model)), scale)
