"""Clips of the output skeleton (paper section 8): resampling and transfer of each source clip.

Every source clip is resampled at 30 fps. The output joints that come from the clip's own
model are driven exactly: each keeps the source's skinning transform relative to its
part's top joint, so preserved vertices move as in the source (the far-field error is
float noise); the top joint of a grafted part (the fused joint) takes the source's
world-aligned local rotation, so the part moves on its new parent without sliding; the
root takes the source's root motion when the clip's model owns the root.

Joints from the other models keep their rest pose in this version and ride on their
parents; choosing their rotations among the other models' keyframes (the paper's
completion) is the next step.
"""

from __future__ import annotations

import numpy as np

from .model import Clip, Track
from .plan import Plan
from .skinning import global_transforms, local_poses
from .transforms import decompose_matrix, invert_affine, matrix_to_quat, quat_mul, quat_normalize

FPS = 30


def frame_times(clip: Clip, fps: int = FPS) -> np.ndarray:
    """Sample times at ``fps`` covering the clip, both ends included (at least one frame)."""
    if clip.duration <= 0:
        return np.array([clip.start])
    n = int(np.floor(clip.duration * fps + 1e-6))
    t = clip.start + np.arange(n + 1) / fps
    if clip.end - t[-1] > 1e-6:
        t = np.append(t, clip.end)
    return t


def _world_aligned_rotation(model, j: int, R: np.ndarray) -> np.ndarray:
    """Local rotations (T, 4) of joint j re-expressed between world-aligned frames."""
    sk = model.skeleton
    rj = matrix_to_quat(_rot_part(sk.bind_matrices[j]))
    p = sk.parents[j]
    rp = matrix_to_quat(_rot_part(sk.bind_matrices[p])) if p >= 0 else np.array([0.0, 0, 0, 1])
    q = quat_mul(np.broadcast_to(rp, R.shape), quat_mul(R, np.broadcast_to(rj * [-1, -1, -1, 1], R.shape)))
    return quat_normalize(q)


def _rot_part(m: np.ndarray) -> np.ndarray:
    a = m[:3, :3]
    return a / np.linalg.norm(a, axis=0, keepdims=True)


def transfer_clip(plan: Plan, model_name: str, clip: Clip, fps: int = FPS) -> Clip:
    """One output clip driven by ``clip`` of input ``model_name`` (see the module docstring)."""
    sk_r = plan.skeleton
    src = plan.models[model_name]
    times = frame_times(clip, fps)
    T, R, S = local_poses(src.skeleton, clip, times)
    G = global_transforms(src.skeleton, T, R, S)
    M = G @ invert_affine(src.skeleton.bind_matrices)                  # (F, J_src, 4, 4)
    driver = -np.ones(sk_r.n_joints, dtype=np.int64)                    # source joint driving each output joint
    for k, origins in enumerate(plan.origins):
        for o in origins:
            if o.model == model_name:
                driver[k] = src.skeleton.index(o.joint)
    B = sk_r.bind_matrices
    tracks = []
    nF = len(times)
    for k in range(sk_r.n_joints):
        j = driver[k]
        if j < 0:
            continue
        p = sk_r.parents[k]
        if p >= 0 and driver[p] >= 0:
            # Exact: the same skinning transform relative to the driven parent.
            L = invert_affine(B[p]) @ invert_affine(M[:, driver[p]]) @ M[:, j] @ B[k]
            t, r, s, _ = decompose_matrix(L)
        elif p < 0:
            L = M[:, j] @ B[k]
            t, r, s, _ = decompose_matrix(L)
        else:
            # Top of a grafted part: its source rotation, on its new parent, without sliding.
            t = np.repeat(sk_r.translations[k][None], nF, axis=0)
            rw = _world_aligned_rotation(src, j, R[:, j])
            # ... from world-aligned frames into the output joint's own and its parent's.
            rk = matrix_to_quat(_rot_part(B[k]))
            rp = matrix_to_quat(_rot_part(B[p]))
            r = quat_mul(np.broadcast_to(rp * [-1, -1, -1, 1], rw.shape), quat_mul(rw, np.broadcast_to(rk, rw.shape)))
            s = np.repeat(S[:, j, :1], 3, axis=1) if np.ptp(S[:, j], axis=1).max() < 1e-6 else np.ones((nF, 3))
        r = quat_normalize(r)
        # Keep quaternion signs continuous so LINEAR interpolation takes the short way.
        for f in range(1, nF):
            if np.dot(r[f], r[f - 1]) < 0:
                r[f] = -r[f]
        tracks.append(Track(k, "rotation", times.copy(), r))
        if np.abs(t - sk_r.translations[k]).max() > 1e-7 * max(1.0, np.abs(sk_r.translations).max()):
            tracks.append(Track(k, "translation", times.copy(), t))
        if np.abs(s - 1).max() > 1e-6:
            tracks.append(Track(k, "scale", times.copy(), s))
    return Clip(f"{model_name}.{clip.name}", tracks)


def complete_animations(plan: Plan, fps: int = FPS) -> list[Clip]:
    """Output clips for the recipe's ``animations`` selection (``"all"``, ``"none"`` or a list)."""
    sel = plan.recipe.animations
    out = []
    for name in plan.order:
        for clip in plan.models[name].clips:
            if sel == "none":
                continue
            if sel != "all" and (name, clip.name) not in sel:
                continue
            out.append(transfer_clip(plan, name, clip, fps))
    return out
