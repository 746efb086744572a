"""Clips of the output skeleton (paper section 8): resampling, transfer and completion.

Every source clip is resampled at 30 fps. The output joints that come from the clip's own
model are driven exactly: each keeps the source's skinning transform relative to its
part's top joint, so preserved vertices move as in the source (the far-field error is
float noise); the top joint of a grafted part (the fused joint) takes the source's
world-aligned local rotation, so the part moves on its new parent without sliding; the
root takes the source's root motion when the clip's model owns the root.

The joints of the other models are **completed** (section 8.1): for every frame, one
keyframe is chosen among all frames of all clips of the joints' own model, by the
keyframe-to-keyframe similarity of the paper (both poses mapped onto S_R by the bone
maps, global rotations by forward kinematics, |q . q'| per joint weighted by the maps'
confidences) with the temporal window (neighbours at distance 1 and 2 weighted 0.2 and
0.1). Instead of the paper's per-frame argmax, the choice is a Viterbi path with a small
cost for leaving the candidate clip's own frame order, computed for all frames at once
from a T x C score matrix; a light temporal smoothing follows.
"""

from __future__ import annotations

import numpy as np

from .model import Clip, Track
from .plan import Plan
from .options import Completion
from .skinning import global_transforms, local_poses
from .transforms import decompose_matrix, invert_affine, matrix_to_quat, quat_mul, quat_normalize, slerp

FPS = 30
# Completion defaults; a recipe's "completion" object overrides them (see options.Completion).
WINDOW = Completion().window          # weights of the neighbours at distance 1 and 2 (section 8.1)
CROSSFADE = Completion().crossfade    # frames over which a jump between keyframes is blended
JUMP_COST = Completion().jump_cost    # Viterbi cost of leaving the candidate clip's frame order


def frame_times(clip: Clip, fps: int = FPS) -> np.ndarray:
    """Sample times at ``fps`` covering the clip, both ends included (at least one frame)."""
    if clip.duration <= 0:
        return np.array([clip.start])
    n = int(np.floor(clip.duration * fps + 1e-6))
    t = clip.start + np.arange(n + 1) / fps
    if clip.end - t[-1] > 1e-6:
        t = np.append(t, clip.end)
    return t


def world_aligned_rotation(model, j: int, R: np.ndarray) -> np.ndarray:
    """Local rotations R (T, 4) of joint j of ``model`` re-expressed between world-aligned
    frames (the bind rotations of j and its parent taken out): (T, 4)."""
    sk = model.skeleton
    rj = matrix_to_quat(_rot_part(sk.bind_matrices[j]))
    p = sk.parents[j]
    rp = matrix_to_quat(_rot_part(sk.bind_matrices[p])) if p >= 0 else np.array([0.0, 0, 0, 1])
    q = quat_mul(np.broadcast_to(rp, R.shape), quat_mul(R, np.broadcast_to(rj * [-1, -1, -1, 1], R.shape)))
    return quat_normalize(q)


def _rot_part(m: np.ndarray) -> np.ndarray:
    a = m[:3, :3]
    return a / np.linalg.norm(a, axis=0, keepdims=True)


class _Candidates:
    """Every frame of every clip of one model, as local rotations and mapped onto S_R."""

    def __init__(self, plan: Plan, name: str, fps: int):
        m = plan.models[name]
        target, conf = plan.bone_maps[name]
        self.local, self.mapped, self.loop, shifts = [], [], [], []
        for c in m.clips:
            times = frame_times(c, fps)
            loc = _rotations(m, c, times)
            g, self.weight = _mapped_globals(loc, target, conf, plan.skeleton)
            self.local.append(loc)
            self.mapped.append(g)
            self.loop.append(_loops(loc))
            shifts.append(_shifts(m, c, times))
        if not m.clips:     # a model without clips offers its rest pose
            loc = np.tile([0.0, 0, 0, 1], (1, m.skeleton.n_joints, 1))
            g, self.weight = _mapped_globals(loc, target, conf, plan.skeleton)
            self.local, self.mapped, self.loop = [loc], [g], [False]
            shifts = [np.zeros((1, m.skeleton.n_joints, 3))]
        self.all_local = np.concatenate(self.local)
        self.all_shift = np.concatenate(shifts)      # (N, J, 3) translation keys off the rest, world-aligned
        # Frame order inside each candidate clip: where a path that follows its clip goes next.
        self.next = np.concatenate([_window_index(len(c), lp)[:, 3] + s for c, lp, s in
                                    zip(self.local, self.loop, np.cumsum([0] + [len(c) for c in self.local])[:-1])])

    def follow_path(self, path: np.ndarray, blend: int = CROSSFADE) -> list[tuple[int, np.ndarray]]:
        """Jumps of a keyframe path and, for each, the frames the old clip would have played."""
        out = []
        for t in range(1, len(path)):
            if path[t] != self.next[path[t - 1]]:
                cont, c = [], path[t - 1]
                for _ in range(blend):
                    c = self.next[c]
                    cont.append(c)
                out.append((t, np.array(cont)))
        return out


def _crossfade_shift(frames: np.ndarray, path: np.ndarray, jumps) -> np.ndarray:
    """(T, 3) translation offsets along ``path``, each jump blended linearly like the rotations."""
    d = frames[path].copy()
    for t, cont in jumps:
        n = min(len(cont), len(path) - t)
        for i in range(n):
            u = (i + 1) / (len(cont) + 1)
            d[t + i] = (1 - u) * frames[cont[i]] + u * d[t + i]
    return d


def _crossfade(frames: np.ndarray, path: np.ndarray, jumps) -> np.ndarray:
    """(T, 4) rotations along ``path``, each jump cross-faded over the next frames (as a
    motion graph blends a transition) instead of switching pose in one frame."""
    r = quat_normalize(frames[path].copy())
    for t, cont in jumps:
        n = min(len(cont), len(path) - t)
        for i in range(n):
            u = (i + 1) / (len(cont) + 1)
            r[t + i] = slerp(frames[cont[i]], r[t + i], np.array(u))
    return r


def transfer_clip(plan: Plan, model_name: str, clip: Clip, fps: int = FPS, candidates: dict | None = None) -> Clip:
    """One output clip driven by ``clip`` of input ``model_name`` (see the module docstring)."""
    sk_r = plan.skeleton
    src = plan.models[model_name]
    times = frame_times(clip, fps)
    T, R, S = local_poses(src.skeleton, clip, times)
    G = global_transforms(src.skeleton, T, R, S)
    M = G @ invert_affine(src.skeleton.bind_matrices)                  # (F, J_src, 4, 4)
    driver = -np.ones(sk_r.n_joints, dtype=np.int64)                    # source joint driving each output joint
    for k, origins in enumerate(plan.origins):
        if plan.drivers[k] != model_name:
            continue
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
            rw = world_aligned_rotation(src, j, R[:, j])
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
    tracks += _completed_tracks(plan, model_name, clip, times, driver, candidates if candidates is not None else {}, fps)
    return Clip(f"{model_name}.{clip.name}", tracks)


def _completed_tracks(plan, model_name, clip, times, driver, candidates, fps) -> list[Track]:
    """Rotation tracks (and translation tracks where the source keys translations) of the
    joints no input of this clip drives, from chosen keyframes."""
    sk_r = plan.skeleton
    src = plan.models[model_name]
    by_model: dict[str, list[tuple[int, int]]] = {}
    for k, origins in enumerate(plan.origins):
        if driver[k] >= 0:
            continue
        o = next(x for x in origins if x.model == plan.drivers[k])
        by_model.setdefault(o.model, []).append((k, plan.models[o.model].skeleton.index(o.joint)))
    if not by_model:
        return []
    local_i = _rotations(src, clip, times)
    tgt, cf = plan.bone_maps[model_name]
    target_g, w_i = _mapped_globals(local_i, tgt, cf, sk_r)
    out = []
    B = sk_r.bind_matrices
    for m, joints in by_model.items():
        if m not in candidates:
            candidates[m] = _Candidates(plan, m, fps)
        cand = candidates[m]
        opt = plan.recipe.completion
        path, _ = choose_keyframes(target_g, _loops(local_i), cand.mapped, cand.loop, w_i * cand.weight,
                                   window=opt.window, jump_cost=opt.jump_cost)
        follow = cand.follow_path(path, opt.crossfade)
        scale = max(1.0, float(np.abs(sk_r.translations).max()))
        for k, jm in joints:
            rw = _crossfade(cand.all_local[:, jm], path, follow)
            p = sk_r.parents[k]
            rk = matrix_to_quat(_rot_part(B[k]))
            rp = matrix_to_quat(_rot_part(B[p])) if p >= 0 else np.array([0.0, 0, 0, 1])
            r = quat_mul(np.broadcast_to(rp * [-1, -1, -1, 1], rw.shape), quat_mul(rw, np.broadcast_to(rk, rw.shape)))
            out.append(Track(k, "rotation", times.copy(), _smooth(quat_normalize(r))))
            # A translation-keyed (IK-style) joint - a foot target off the root, a hip bob - takes
            # its keyframe's offset too, or limbs stretch between a moved knee and a foot at rest.
            d = cand.all_shift[:, jm]
            if np.abs(d).max() > 1e-7 * scale:
                d = _smooth_linear(_crossfade_shift(d, path, follow))
                to_parent = _rot_part(B[p]).T if p >= 0 else np.eye(3)
                out.append(Track(k, "translation", times.copy(), sk_r.translations[k] + d @ to_parent.T))
    return out


def carry_morph_tracks(clips: list[Clip], plan: Plan, morph_index: dict) -> None:
    """Give each output clip its source clip's morph-weight tracks, re-indexed to the output
    targets (targets the mix dropped are left out)."""
    from .model import MorphTrack
    for clip in clips:
        model, name = clip.name.split(".", 1)
        src = plan.models[model].clip(name)
        for mt in src.morph_tracks:
            keep = [k for k, t in enumerate(mt.targets) if (model, int(t)) in morph_index]
            if not keep:
                continue
            values = mt.values[..., keep]
            targets = np.array([morph_index[(model, int(mt.targets[k]))] for k in keep], dtype=np.int64)
            clip.morph_tracks.append(MorphTrack(targets, mt.times.copy(), values, mt.interpolation))


def complete_animations(plan: Plan, fps: int = FPS) -> list[Clip]:
    """Output clips for the recipe's ``animations`` selection (``"all"``, ``"none"`` or a list)."""
    sel = plan.recipe.animations
    out = []
    candidates: dict = {}
    for name in plan.order:
        for clip in plan.models[name].clips:
            if sel == "none":
                continue
            if sel != "all" and (name, clip.name) not in sel:
                continue
            out.append(transfer_clip(plan, name, clip, fps, candidates))
    return out


# -- completion ----------------------------------------------------------------------------------
def _rotations(model, clip, times):
    """World-aligned local rotations (F, J, 4) of a model's joints over ``times``."""
    sk = model.skeleton
    _, R, _ = local_poses(sk, clip, times)
    out = np.empty_like(R)
    for j in range(sk.n_joints):
        out[:, j] = world_aligned_rotation(model, j, R[:, j])
    return out


def _shifts(model, clip, times) -> np.ndarray:
    """(F, J, 3) each joint's keyed translation minus its rest translation, in world-aligned
    axes (the parent's bind rotation applied): what a translation key moves, in a frame the
    output joint shares."""
    sk = model.skeleton
    T, _, _ = local_poses(sk, clip, times)
    d = T - sk.translations[None]
    out = np.zeros_like(d)
    for j in range(sk.n_joints):
        p = sk.parents[j]
        out[:, j] = d[:, j] @ (_rot_part(sk.bind_matrices[p]).T if p >= 0 else np.eye(3))
    return out


def _smooth_linear(x: np.ndarray, passes: int = 2) -> np.ndarray:
    """The temporal smoothing of :func:`_smooth` for (T, 3) vectors."""
    x = x.copy()
    for _ in range(passes):
        if len(x) < 3:
            break
        x[1:-1] = 0.25 * x[:-2] + 0.5 * x[1:-1] + 0.25 * x[2:]
    return x


def _mapped_globals(local: np.ndarray, target: np.ndarray, conf: np.ndarray, sk_r) -> tuple[np.ndarray, np.ndarray]:
    """Inject a model's local rotations (F, J, 4) into S_R through its bone map and chain them.

    Each output joint takes the rotation of the most confident input joint mapped onto it
    (identity where none is); returns global rotations (F, K, 4) and per-joint weights
    (K,), the sum of the confidences mapped there (paper section 8.1).
    """
    F, K = local.shape[0], sk_r.n_joints
    best = -np.ones(K, dtype=np.int64)
    best_c = np.zeros(K)
    weight = np.zeros(K)
    for j, (k, c) in enumerate(zip(target, conf)):
        weight[k] += c
        if c > best_c[k]:
            best[k], best_c[k] = j, c
    L = np.tile([0.0, 0, 0, 1], (F, K, 1))
    have = best >= 0
    L[:, have] = local[:, best[have]]
    G = np.empty_like(L)
    for k in range(K):
        p = sk_r.parents[k]
        G[:, k] = L[:, k] if p < 0 else quat_mul(G[:, p], L[:, k])
    return G, weight


def _window_index(n: int, loop: bool) -> np.ndarray:
    """(n, 5) frame indices at offsets -2..2 (wrapped for loops, clamped otherwise)."""
    off = np.arange(-2, 3)
    idx = np.arange(n)[:, None] + off[None]
    return idx % n if loop else np.clip(idx, 0, n - 1)


def _loops(local: np.ndarray) -> bool:
    return len(local) > 2 and float(np.abs(np.abs(np.sum(local[0] * local[-1], axis=-1)) - 1).max()) < 1e-4


def choose_keyframes(target_g: np.ndarray, target_loop: bool, cand_g: list[np.ndarray], cand_loop: list[bool],
                     weight: np.ndarray, window: tuple[float, float] = WINDOW,
                     jump_cost: float = JUMP_COST) -> tuple[np.ndarray, np.ndarray]:
    """Pick one candidate frame per target frame.

    Parameters
    ----------
    target_g : (T, K, 4) global rotations of the clip being completed, mapped onto S_R
    cand_g : list of (C_i, K, 4), the candidate clips' frames mapped onto S_R
    weight : (K,) joint weights
    window : weights of the neighbour frames at distance 1 and 2
    jump_cost : Viterbi cost of a jump (0 gives the paper's per-frame argmax)

    Returns
    -------
    (T,) index into the concatenated candidate frames, and the (T,) windowed scores.
    """
    C = np.concatenate(cand_g)
    w = weight / max(weight.sum(), 1e-12)
    S = np.abs(np.einsum("tkd,ckd->tck", target_g, C)) @ w               # (T, C) similarity
    T = len(target_g)
    tw = _window_index(T, target_loop)
    starts = np.cumsum([0] + [len(c) for c in cand_g])
    cw = np.concatenate([_window_index(len(c), lp) + s for c, lp, s in zip(cand_g, cand_loop, starts[:-1])])
    scores = np.zeros_like(S)
    for k, wgt in zip(range(5), (window[1], window[0], 1.0, window[0], window[1])):
        scores += wgt * S[tw[:, k]][:, cw[:, k]]
    scores /= 1.0 + 2 * sum(window)
    # Viterbi: following the candidate's own next frame is free, any other move costs jump_cost.
    # The last frame of a clip that does not loop has no next frame: holding it is a jump
    # like any other, or a completed part parks there for the rest of the clip (issue 15).
    nxt = cw[:, 3]
    prev_of = -np.ones(len(C), dtype=np.int64)
    moves = nxt != np.arange(len(C))
    prev_of[nxt[moves]] = np.arange(len(C))[moves]
    value = scores[0].copy()
    back = np.zeros((T, len(C)), dtype=np.int64)
    for t in range(1, T):
        best = int(np.argmax(value))
        jump = value[best] - jump_cost
        stay = np.where(prev_of >= 0, value[np.maximum(prev_of, 0)], -np.inf)
        take_stay = stay >= jump
        back[t] = np.where(take_stay, prev_of, best)
        value = np.where(take_stay, stay, jump) + scores[t]
    path = np.empty(T, dtype=np.int64)
    path[-1] = int(np.argmax(value))
    for t in range(T - 1, 0, -1):
        path[t - 1] = back[t, path[t]]
    return path, scores[np.arange(T), path]


def _smooth(q: np.ndarray, passes: int = 2) -> np.ndarray:
    """Light temporal smoothing of (T, 4) quaternions, [1/4, 1/2, 1/4], ends kept."""
    q = q.copy()
    for f in range(1, len(q)):
        if np.dot(q[f], q[f - 1]) < 0:
            q[f] = -q[f]
    for _ in range(passes):
        if len(q) < 3:
            break
        q[1:-1] = quat_normalize(0.25 * q[:-2] + 0.5 * q[1:-1] + 0.25 * q[2:])
    return q
