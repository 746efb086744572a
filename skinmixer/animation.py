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

Beyond the paper (issues 15 and 16): a still part under a moving driver costs (activity);
completed legs are scored by how well their clip's treadmill matches the driver's (gait),
offered at 1.25x too, and their feet are then planted (:mod:`.planting`); opt-in, a
completed root takes the driver's travel and completed parts swing (:mod:`.secondary`).
"""

from __future__ import annotations

import numpy as np

from .model import Clip, Track
from .plan import Plan
from .options import Completion
from .planting import feet, ground_velocity, lift_above_ground, plant_feet, rest_heights
from .secondary import add_secondary
from .skinning import global_transforms, local_poses, tree_products
from .transforms import (continuous_signs, decompose_matrix, invert_affine, matrix_to_quat, quat_mul,
                         quat_normalize, slerp, trs_to_matrix)

FPS = 30
# Completion defaults; a recipe's "completion" object overrides them (see options.Completion).
WINDOW = Completion().window          # weights of the neighbours at distance 1 and 2 (section 8.1)
CROSSFADE = Completion().crossfade    # frames over which a jump between keyframes is blended
JUMP_COST = Completion().jump_cost    # Viterbi cost of leaving the candidate clip's frame order
MOVING, STILL = 0.5, 0.4                # activities (over the model's mean) of a moving driver, a still part
FROZEN_DEG, FROZEN_COST = 0.05, 0.5      # a part held dead still (degrees per frame), and its cost (x activity)
FROZEN_SPAN = 3                       # ... over this many frames from the candidate frame
ACTIVITY_SPAN = 15                    # frames over which a candidate's and the driver's activity are averaged
GAIT_RATES = (1.0, 1.25)  # speeds at which completed legs may play their clips
POSED_FRAMES = 8                      # frames of a clip whose poses the burial cost tries
STANDING = 0.2                        # ground speeds under this many heights per second: standing


def frame_times(clip: Clip, fps: int = FPS) -> np.ndarray:
    """Sample times at ``fps`` covering the clip, both ends included (at least one frame)."""
    if clip.duration <= 0:
        return np.array([clip.start])
    n = int(np.floor(clip.duration * fps + 1e-6))
    t = clip.start + np.arange(n + 1) / fps
    if clip.end - t[-1] > 1e-6:
        t = np.append(t, clip.end)
    return t


def world_aligned_rotations(skeleton, R: np.ndarray, joints=None) -> np.ndarray:
    """Local rotations R (T, n, 4) of ``joints`` (n,) of ``skeleton`` (all by default)
    re-expressed between world-aligned frames (the bind rotations of each joint and its
    parent taken out): (T, n, 4)."""
    joints = np.arange(skeleton.n_joints) if joints is None else np.asarray(joints)
    rj, rp = _bind_rotations(skeleton, joints)
    return quat_normalize(quat_mul(rp, quat_mul(R, rj * [-1, -1, -1, 1])))


def _bind_rotations(skeleton, joints: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(n, 4) bind rotations of ``joints`` and (n, 4) of their parents (identity at a root)."""
    q = matrix_to_quat(_rot_part(skeleton.bind_matrices))
    p = skeleton.parents[joints]
    return q[joints], np.where((p >= 0)[:, None], q[np.maximum(p, 0)], [0.0, 0, 0, 1])


def _rot_part(m: np.ndarray) -> np.ndarray:
    """(..., 3, 3) rotation part of affine matrices (..., 4, 4), scale taken out per axis."""
    a = m[..., :3, :3]
    return a / np.linalg.norm(a, axis=-2, keepdims=True)


def _index_of(skeleton) -> dict[str, int]:
    return {n: j for j, n in enumerate(skeleton.names)}


class _Candidates:
    """Every frame of every clip of one model, as local rotations and mapped onto S_R."""

    def __init__(self, plan: Plan, name: str, fps: int, rates=(1.0,), base: "_Candidates | None" = None):
        m = plan.models[name]
        target, conf = plan.bone_maps[name]
        self.local, self.mapped, self.loop, self.shifts, ground = [], [], [], [], []
        height = self.height = float(np.ptp(rest_heights(m.skeleton))) or 1.0
        # Each clip's treadmill, measured once (``base``, the same model's candidates at 1x,
        # lends its clips as they are: a 3,000-joint rig is not mapped twice).
        self.clip_ground = base.clip_ground if base is not None else \
            [ground_velocity(m.skeleton, c, frame_times(c, fps)) for c in m.clips]
        # With ``completion.mean_pose``, poses are compared as turns from the model's mean pose
        # over its clips, not from its rest pose: rigs of different rest conventions (a T-pose
        # robot, an A-pose human) standing alike then match, where offsets from rest paired a
        # robot's idle with the first frames of a human's landing, replayed every 6 frames.
        w = plan.recipe.completion.mean_pose
        first = [_rotations(m, c, frame_times(c, fps)) for c in m.clips] if base is None and w > 0 else None
        self.mean = base.mean if base is not None else None if w <= 0 else \
            slerp(np.array([0.0, 0, 0, 1]), mean_rotations(first, m.skeleton.n_joints), np.array(w))
        for rate in rates:
            for i, c in enumerate(m.clips):
                # A clip played ``rate`` times faster: legs that stride at another speed (issue 16);
                # a clip standing still is only offered as it is.
                gv = self.clip_ground[i]
                if rate != 1.0 and np.linalg.norm(gv) < STANDING * height:
                    continue
                if rate == 1.0 and base is not None:
                    loc, g, lp, sh = base.local[i], base.mapped[i], base.loop[i], base.shifts[i]
                    self.weight = base.weight
                else:
                    times = frame_times(c, fps / rate)
                    loc = first[i] if rate == 1.0 and first is not None else _rotations(m, c, times)
                    g, self.weight = _mapped_globals(turned_from(loc, self.mean), target, conf, plan.skeleton)
                    lp, sh = _loops(loc), _shifts(m, c, times)
                self.local.append(loc)
                self.mapped.append(g)
                self.loop.append(lp)
                self.shifts.append(sh)
                ground.append(np.tile(rate * gv, (len(loc), 1)))
        if not m.clips:     # a model without clips offers its rest pose
            loc = np.tile([0.0, 0, 0, 1], (1, m.skeleton.n_joints, 1))
            g, self.weight = _mapped_globals(loc, target, conf, plan.skeleton)
            self.local, self.mapped, self.loop = [loc], [g], [False]
            self.shifts, ground = [np.zeros((1, m.skeleton.n_joints, 3))], [np.zeros((1, 3))]
        self.all_local = np.concatenate(self.local)
        self.all_shift = np.concatenate(self.shifts)  # (N, J, 3) translation keys off the rest, world-aligned
        # (N, 3) the treadmill each frame's clip strides on: its model's own feet in contact,
        # relative to the root (planting.ground_velocity), times the rate it plays at.
        self.ground = np.concatenate(ground)
        self.speed = np.linalg.norm(self.ground, axis=1)
        self._activity: dict[bytes, np.ndarray] = {}
        # Frame order inside each candidate clip: where a path that follows its clip goes next.
        self.next = np.concatenate([_window_index(len(c), lp)[:, 3] + s for c, lp, s in
                                    zip(self.local, self.loop, np.cumsum([0] + [len(c) for c in self.local])[:-1])])

    def activity(self, joints: np.ndarray, span: int = ACTIVITY_SPAN) -> np.ndarray:
        """(N,) how active ``joints`` (n,) of this model are in each candidate frame: their mean
        angular speed towards the frame the clip plays next, over its mean on all frames
        (1: as active as usual for this model, 0: still). The mean, not the median: a model
        with a long idle clip has a median speed near zero."""
        key = (np.asarray(joints).tobytes(), span)
        if key in self._activity:
            return self._activity[key]
        mine = self.all_local[:, joints]
        raw = _angular_speed(mine, mine[self.next])
        # Averaged over the ``span`` frames the clip plays next (no more than the clip being
        # completed lasts: an 8-frame jump must not start on a still pose that moves later):
        # a part is judged by the motion it starts, not by one frame (a walk passes through
        # slow frames).
        total, c = raw.copy(), np.arange(len(raw))
        for _ in range(span - 1):
            c = self.next[c]
            total += raw[c]
        speed = total / span
        self._activity[key] = speed / max(float(speed.mean()), 1e-6)
        return self._activity[key]

    def frozen(self, joints: np.ndarray, span: int = ACTIVITY_SPAN) -> np.ndarray:
        """(N,) bool: candidate frames from which ``joints`` (n,) are held dead still over the
        ``span`` frames the clip plays next: none of them turns by more than ``FROZEN_DEG``
        per frame, as the report's ``frozen_fraction`` counts a frame (in absolute degrees:
        a flapping clip's mean speed would make every idle frame of its wings "still")."""
        key = ("frozen", np.asarray(joints).tobytes(), span)
        if key in self._activity:
            return self._activity[key]
        mine = self.all_local[:, joints]
        if not mine.shape[1]:
            out = np.zeros(len(mine), dtype=bool)
        else:
            dot = np.abs(np.sum(mine * mine[self.next], axis=-1)).clip(0, 1)
            still = np.degrees(2 * np.arccos(dot)).max(axis=1) <= FROZEN_DEG
            out, c = still.copy(), np.arange(len(still))
            for _ in range(span - 1):
                c = self.next[c]
                out &= still[c]
        self._activity[key] = out
        return out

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


def _angular_speed(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(F,) mean over joints of the angle (degrees) between rotations a and b (F, n, 4)."""
    if not a.shape[1]:
        return np.zeros(len(a))
    dot = np.abs(np.sum(a * b, axis=-1)).clip(0, 1)
    return np.degrees(2 * np.arccos(dot)).mean(axis=1)


def _crossfade_shift(frames: np.ndarray, path: np.ndarray, jumps) -> np.ndarray:
    """(T, n, 3) translation offsets of n joints along ``path`` (frames (N, n, 3)), each jump
    blended linearly like the rotations."""
    d = frames[path].copy()
    for t, cont in jumps:
        n = min(len(cont), len(path) - t)
        for i in range(n):
            u = (i + 1) / (len(cont) + 1)
            d[t + i] = (1 - u) * frames[cont[i]] + u * d[t + i]
    return d


def _crossfade(frames: np.ndarray, path: np.ndarray, jumps) -> np.ndarray:
    """(T, n, 4) rotations of n joints along ``path`` (frames (N, n, 4)), each jump
    cross-faded over the next frames (as a motion graph blends a transition) instead of
    switching pose in one frame."""
    r = quat_normalize(frames[path].copy())
    for t, cont in jumps:
        n = min(len(cont), len(path) - t)
        for i in range(n):
            u = (i + 1) / (len(cont) + 1)
            r[t + i] = slerp(frames[cont[i]], r[t + i], np.array(u))
    return r


def transfer_clip(plan: Plan, model_name: str, clip: Clip, fps: int = FPS, candidates: dict | None = None,
                  body=None) -> Clip:
    """One output clip driven by ``clip`` of input ``model_name`` (see the module docstring);
    ``body``: the output at rest (:class:`~skinmixer.burial.RestBody`), for the frame cost of
    burying a completed part."""
    sk_r = plan.skeleton
    src = plan.models[model_name]
    times = frame_times(clip, fps)
    T, R, S = local_poses(src.skeleton, clip, times)
    G = global_transforms(src.skeleton, T, R, S)
    M = G @ invert_affine(src.skeleton.bind_matrices)                  # (F, J_src, 4, 4)
    driver = -np.ones(sk_r.n_joints, dtype=np.int64)                    # source joint driving each output joint
    index = _index_of(src.skeleton)
    for k, origins in enumerate(plan.origins):
        if plan.drivers[k] != model_name:
            continue
        for o in origins:
            if o.model == model_name:
                driver[k] = index[o.joint]
    B, par = sk_r.bind_matrices, sk_r.parents
    nF, K = len(times), sk_r.n_joints
    t = np.zeros((nF, K, 3))
    r = np.tile([0.0, 0, 0, 1], (nF, K, 1))
    s = np.ones((nF, K, 3))
    driven = driver >= 0
    pd = np.where(par >= 0, driver[np.maximum(par, 0)], -1)
    exact = np.nonzero(driven & (par >= 0) & (pd >= 0))[0]
    roots = np.nonzero(driven & (par < 0))[0]
    tops = np.nonzero(driven & (par >= 0) & (pd < 0))[0]
    # Exact: the same skinning transform relative to the driven parent.
    L = invert_affine(B[par[exact]]) @ invert_affine(M[:, pd[exact]]) @ M[:, driver[exact]] @ B[exact]
    t[:, exact], r[:, exact], s[:, exact], _ = decompose_matrix(L)
    t[:, roots], r[:, roots], s[:, roots], _ = decompose_matrix(M[:, driver[roots]] @ B[roots])
    # Top of a grafted part: its source rotation, on its new parent, without sliding ...
    t[:, tops] = sk_r.translations[tops]
    rw = world_aligned_rotations(src.skeleton, R[:, driver[tops]], driver[tops])
    # ... from world-aligned frames into the output joint's own and its parent's.
    rk, rp = _bind_rotations(sk_r, tops)
    r[:, tops] = quat_mul(rp * [-1, -1, -1, 1], quat_mul(rw, rk))
    for k, j in zip(tops, driver[tops]):
        if np.ptp(S[:, j], axis=1).max() < 1e-6:
            s[:, k] = S[:, j, :1]
    r = continuous_signs(quat_normalize(r))
    tol = 1e-7 * max(1.0, np.abs(sk_r.translations).max())
    moves = np.abs(t - sk_r.translations).max(axis=(0, 2)) > tol
    scaled = np.abs(s - 1).max(axis=(0, 2)) > 1e-6
    tracks = []
    for k in np.nonzero(driven)[0]:
        tracks.append(Track(k, "rotation", times.copy(), r[:, k]))
        if moves[k]:
            tracks.append(Track(k, "translation", times.copy(), t[:, k]))
        if scaled[k]:
            tracks.append(Track(k, "scale", times.copy(), s[:, k]))
    completed, ground = _completed_tracks(plan, model_name, clip, times, driver,
                                          candidates if candidates is not None else {}, fps, body, (t, r, s))
    opt = plan.recipe.completion
    if opt.travel > 0:
        _carry_travel(sk_r, completed, driven, src.skeleton, G, times, opt.travel)
    out = Clip(f"{model_name}.{clip.name}", tracks + completed)
    if ground is not None and opt.plant > 0:
        # The completed legs' feet held on the treadmill their chosen frames stride on.
        plant_feet(sk_r, out, completed_feet(plan, np.nonzero(~driven)[0], candidates), ~driven, ground, opt.plant)
    if opt.lift > 0 and not len(completed_feet(plan, np.nonzero(driven)[0], candidates)):
        # A driver with no legs of its own: the legs it rides stay over the floor.
        lift_above_ground(sk_r, out, completed_feet(plan, np.nonzero(~driven)[0], candidates), opt.lift)
    if opt.secondary > 0 and not driven.all():
        add_secondary(sk_r, out, ~driven, opt.secondary)
    return out


def completed_feet(plan: Plan, joints: np.ndarray, cache: dict | None = None) -> np.ndarray:
    """(f,) the output joints among ``joints`` (completed ones) that are feet in their own
    models (:func:`~skinmixer.planting.feet` on each model's skeleton and clips: a tail that
    hangs low on its new body, or a robot's long fingers, are no legs). ``cache`` keeps each
    model's feet between calls."""
    cache = {} if cache is None else cache
    out = []
    for k in np.asarray(joints, dtype=np.int64):
        o = next((x for x in plan.origins[k] if x.model == plan.drivers[k]), None)
        if o is None:
            continue
        key = ("feet", o.model)
        if key not in cache:
            m = plan.models[o.model]
            cache[key] = {m.skeleton.names[j] for j in feet(m.skeleton, np.arange(m.skeleton.n_joints), m.clips)}
        if o.joint in cache[key]:
            out.append(int(k))
    return np.array(sorted(out), dtype=np.int64)


def _carry_travel(sk_r, tracks: list[Track], driven: np.ndarray, src_skeleton, G: np.ndarray, times: np.ndarray,
                  weight: float) -> None:
    """A completed output root travels as the driver's root does over the ground (root
    motion: horizontal only; the height and the turn stay the completed frames'): a rider's
    dash carries the body it rides, and its legs can be planted on the world (issue 16).

    ``tracks`` (the completed tracks) get the driver's horizontal displacement added to
    every completed root's translation; ``G`` (F, J, 4, 4) are the driver's global transforms.
    """
    roots = np.nonzero((sk_r.parents < 0) & ~driven)[0]
    src_roots = np.nonzero(src_skeleton.parents < 0)[0]
    if not len(roots) or not len(src_roots):
        return
    # The driver's main root: the one with the most joints under it.
    top = np.zeros(src_skeleton.n_joints, dtype=np.int64)
    for j in range(src_skeleton.n_joints):
        p = j
        while src_skeleton.parents[p] >= 0:
            p = src_skeleton.parents[p]
        top[j] = p
    main = int(src_roots[np.argmax([np.sum(top == r) for r in src_roots])])
    d = G[:, main, :3, 3] - G[0, main, :3, 3]
    d[:, 1] = 0.0
    if np.abs(d).max() <= 1e-7 * max(1.0, float(np.abs(sk_r.translations).max())):
        return
    moved = {tr.joint: tr for tr in tracks if tr.path == "translation"}
    for k in roots:
        if k in moved:
            moved[k].values = moved[k].values + weight * d
        else:
            tracks.append(Track(int(k), "translation", times.copy(), sk_r.translations[k] + weight * d))


def _completed_tracks(plan, model_name, clip, times, driver, candidates, fps,
                      body=None, pose=None) -> tuple[list[Track], np.ndarray | None]:
    """Rotation tracks (and translation tracks where the source keys translations) of the
    joints no input of this clip drives, from chosen keyframes; and (T, 3) the treadmill the
    completed legs stride on along the chosen frames (None without completed legs). ``pose``:
    the driven joints' local (translations, rotations, scales), each (T, J, ...), for the
    burial cost against the clip's own poses."""
    sk_r = plan.skeleton
    src = plan.models[model_name]
    by_model: dict[str, list[tuple[int, int]]] = {}
    index = {m: _index_of(plan.models[m].skeleton) for m in plan.models}
    for k, origins in enumerate(plan.origins):
        if driver[k] >= 0:
            continue
        o = next(x for x in origins if x.model == plan.drivers[k])
        by_model.setdefault(o.model, []).append((k, index[o.model][o.joint]))
    if not by_model:
        return [], None
    local_i = _rotations(src, clip, times)
    tgt, cf = plan.bone_maps[model_name]
    opt = plan.recipe.completion
    own = None
    if opt.activity > 0 or opt.mean_pose > 0:
        # The driver's own model's frames: its usual activity, its mean pose.
        if model_name not in candidates:
            candidates[model_name] = _Candidates(plan, model_name, fps)
        own = candidates[model_name]
    target_g, w_i = _mapped_globals(turned_from(local_i, None if own is None else own.mean), tgt, cf, sk_r)
    drive = None
    span = max(1, min(ACTIVITY_SPAN, len(times)))       # activity over no more than the clip lasts
    if opt.activity > 0:
        # The driver's activity in each frame against its model's usual (all its clips).
        js = np.unique(driver[driver >= 0])
        nxt = np.minimum(np.arange(len(times)) + 1, len(times) - 1)
        mine = own.all_local[:, js]
        usual = float(_angular_speed(mine, mine[own.next]).mean())
        drive = _angular_speed(local_i[:, js], local_i[nxt][:, js])
        drive[-1] = drive[-2] if len(drive) > 1 else drive[-1]      # the last frame has no next
        # The same span as the candidates', centred.
        k = np.ones(span) / span
        drive = np.convolve(np.pad(drive, span // 2, mode="edge"), k, mode="valid")[:len(times)]
        drive = drive / max(usual, 1e-6)
    out, ground, most = [], None, 0
    scale = max(1.0, float(np.abs(sk_r.translations).max()))
    for m, joints in by_model.items():
        ks, jm = (np.array(x, dtype=np.int64) for x in zip(*joints))
        # Legs are offered their clips at several speeds too, for the gait cost.
        n_feet = len(completed_feet(plan, ks, candidates))
        legs = opt.gait > 0 and n_feet > 0
        if m not in candidates:
            candidates[m] = _Candidates(plan, m, fps)
        if legs and ("legs", m) not in candidates:
            candidates[("legs", m)] = _Candidates(plan, m, fps, GAIT_RATES, base=candidates[m])
        cand = candidates[("legs", m) if legs else m]
        act = (drive, cand.activity(jm, span), cand.frozen(jm, min(span, FROZEN_SPAN)), opt.activity) \
            if drive is not None else None
        gait = None
        if legs:
            # A candidate striding on the driver's treadmill (issue 16): the same ground
            # velocity, direction included (a run to the left is no run ahead); speeds under
            # STANDING heights per second of the legs' model count as standing.
            v = ground_velocity(src.skeleton, clip, times)
            off = np.linalg.norm(cand.ground - v, axis=1) / np.maximum(np.maximum(cand.speed, np.linalg.norm(v)),
                                                                       STANDING * cand.height)
            gait = opt.gait * np.minimum(off, 1.0)
        rk, rp = _bind_rotations(sk_r, ks)
        cost = gait
        if body is not None and opt.burial > 0:
            rot = quat_mul(rp * [-1, -1, -1, 1], quat_mul(cand.all_local[:, jm], rk))
            buried = _posed_burial(body, sk_r, m, ks, rot, driver >= 0, pose, candidates)
            if buried is None:
                # Each candidate frame's pose of the part against the body at rest, once per model.
                key = ("burial", m, legs)
                if key not in candidates:
                    candidates[key] = body.cost(m, ks, rot)
                buried = candidates[key]
            if buried is not None:
                cost = opt.burial * buried if cost is None else cost + opt.burial * buried
        path, _ = choose_keyframes(target_g, _loops(local_i), cand.mapped, cand.loop, w_i * cand.weight,
                                   window=opt.window, jump_cost=opt.jump_cost, activity=act, cost=cost)
        follow = cand.follow_path(path, opt.crossfade)
        if n_feet > most:
            most, ground = n_feet, _smooth_linear(_crossfade_shift(cand.ground[:, None], path, follow))[:, 0]
        rw = _crossfade(cand.all_local[:, jm], path, follow)
        r = _smooth(quat_normalize(quat_mul(rp * [-1, -1, -1, 1], quat_mul(rw, rk))))
        # A translation-keyed (IK-style) joint - a foot target off the root, a hip bob - takes
        # its keyframe's offset too, or limbs stretch between a moved knee and a foot at rest.
        shifted = np.abs(cand.all_shift[:, jm]).max(axis=(0, 2)) > 1e-7 * scale
        d = np.zeros((len(times), len(ks), 3))
        if shifted.any():
            d[:, shifted] = _smooth_linear(_crossfade_shift(cand.all_shift[:, jm[shifted]], path, follow))
        d = np.einsum("tnj,nij->tni", d, _parent_axes(sk_r, ks))
        for i, k in enumerate(ks):
            out.append(Track(k, "rotation", times.copy(), r[:, i]))
            if shifted[i]:
                out.append(Track(k, "translation", times.copy(), sk_r.translations[k] + d[:, i]))
    return out, ground


def _posed_burial(body, sk_r, m: str, ks: np.ndarray, rot: np.ndarray, driven: np.ndarray, pose,
                  memo: dict) -> np.ndarray | None:
    """(T, C) the burial cost of each candidate frame of part ``m`` (its output joints ``ks``,
    candidate rotations ``rot`` (C, n, 4)) against the rest of the body as the clip poses it
    (at ``POSED_FRAMES`` of its frames, each clip frame taking the nearest), where the part
    and the driven joints meet at one joint (either is that joint's subtree, nothing else is
    completed); None otherwise (the cost against the body at rest then stands)."""
    if pose is None or len(ks) + int(driven.sum()) != sk_r.n_joints:
        return None
    frame = -1
    par = sk_r.parents
    inner = par >= 0
    for side in (np.isin(np.arange(sk_r.n_joints), ks), driven):
        on_parent = side[np.maximum(par, 0)] & inner
        tops = np.nonzero(side & inner & ~on_parent)[0]
        # One top, no root, and every child of the side in it: the side is that top's subtree.
        if len(tops) == 1 and not side[~inner].any() and not (on_parent & ~side).any():
            frame = int(tops[0])
            break
    if frame < 0:
        return None
    t, r, s = pose
    T = len(r)
    pick = np.unique(np.linspace(0, T - 1, min(POSED_FRAMES, T)).round().astype(np.int64))
    done = driven[None, :, None]
    L = trs_to_matrix(np.where(done, t[pick], sk_r.translations), np.where(done, r[pick], sk_r.rotations),
                      np.where(done, s[pick], sk_r.scales))
    cost = body.posed_cost(m, ks, rot, L, frame, memo)
    if cost is None:
        return None
    return cost[np.abs(np.arange(T)[:, None] - pick[None]).argmin(axis=1)]


def _parent_axes(skeleton, joints: np.ndarray) -> np.ndarray:
    """(n, 3, 3) rotation part of each joint's parent's bind matrix (identity at a root):
    world-aligned axes -> the parent's axes is its transpose."""
    p = skeleton.parents[joints]
    a = _rot_part(skeleton.bind_matrices[np.maximum(p, 0)])
    return np.where((p >= 0)[:, None, None], np.swapaxes(a, -1, -2), np.eye(3))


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


def complete_animations(plan: Plan, fps: int = FPS, body=None) -> list[Clip]:
    """Output clips for the recipe's ``animations`` selection (``"all"``, ``"none"`` or a list);
    ``body`` as :func:`transfer_clip`'s."""
    sel = plan.recipe.animations
    out = []
    candidates: dict = {}
    check_budget(plan, fps)
    for name in plan.order:
        for clip in plan.models[name].clips:
            if sel == "none":
                continue
            if sel != "all" and (name, clip.name) not in sel:
                continue
            out.append(transfer_clip(plan, name, clip, fps, candidates, body))
    return out


def check_budget(plan: Plan, fps: int = FPS) -> None:
    """Every clip of every input is resampled (as a clip of its own or as candidate frames),
    at ``fps`` for all the joints of its model and of the output: refuse, before any work,
    a clip whose frames x joints pass the ``frame_joints`` budget (a 200 KB file with one
    key at an hour took a minute and 3 GB)."""
    from .errors import SkinmixerError
    from .limits import limit, over
    if plan.recipe.animations == "none":
        return
    for name in plan.order:
        m = plan.models[name]
        joints = max(m.skeleton.n_joints, plan.skeleton.n_joints)
        for c in m.clips:
            cost = len(frame_times(c, fps)) * joints
            if cost > limit("frame_joints"):
                raise SkinmixerError(f"{name}: clip {c.name!r} ({c.duration:.4g} s) is {len(frame_times(c, fps))} "
                                     f"frames at {fps} fps x {joints} joints = {cost} frame-joints, over "
                                     f"{over('frame_joints')}; or leave it out with \"animations\"")


# -- completion ----------------------------------------------------------------------------------
def _rotations(model, clip, times):
    """World-aligned local rotations (F, J, 4) of a model's joints over ``times``."""
    _, R, _ = local_poses(model.skeleton, clip, times)
    return world_aligned_rotations(model.skeleton, R)


def _shifts(model, clip, times) -> np.ndarray:
    """(F, J, 3) each joint's keyed translation minus its rest translation, in world-aligned
    axes (the parent's bind rotation applied): what a translation key moves, in a frame the
    output joint shares."""
    sk = model.skeleton
    T, _, _ = local_poses(sk, clip, times)
    d = np.einsum("fji,jik->fjk", T - sk.translations[None], _parent_axes(sk, np.arange(sk.n_joints)))
    # A root's travel over the ground (root motion) is no pose: taken frame by frame it
    # would send the completed body back at every loop of a walk. Its steady drift (the
    # least-squares line in time) is taken out; the bob and the sway stay.
    roots = np.nonzero(sk.parents < 0)[0]
    if len(times) > 2 and len(roots):
        u = times - times.mean()
        xz = d[:, roots][..., [0, 2]]
        slope = np.einsum("f,fri->ri", u, xz - xz.mean(axis=0)) / max(float(u @ u), 1e-300)
        d[:, roots, 0] -= u[:, None] * slope[:, 0]
        d[:, roots, 2] -= u[:, None] * slope[:, 1]
    return d


def _smooth_linear(x: np.ndarray, passes: int = 2) -> np.ndarray:
    """The temporal smoothing of :func:`_smooth` for (T, ..., 3) vectors."""
    x = x.copy()
    for _ in range(passes):
        if len(x) < 3:
            break
        x[1:-1] = 0.25 * x[:-2] + 0.5 * x[1:-1] + 0.25 * x[2:]
    return x


def mean_rotations(clips: list[np.ndarray], n_joints: int) -> np.ndarray:
    """(J, 4) each joint's mean rotation over the frames of ``clips`` (each (F, J, 4)): the
    sign-aligned average, normalized; identity without frames."""
    if not clips:
        return np.tile([0.0, 0, 0, 1], (n_joints, 1))
    q = np.concatenate(clips)
    q = q * np.where(q[..., 3:] < 0, -1.0, 1.0)
    m = q.mean(axis=0)
    n = np.linalg.norm(m, axis=-1, keepdims=True)
    return np.where(n > 1e-9, m / np.where(n > 1e-9, n, 1.0), [0.0, 0, 0, 1])


def turned_from(local: np.ndarray, mean: np.ndarray | None) -> np.ndarray:
    """(F, J, 4) rotations ``local`` as turns from ``mean`` (J, 4): local * mean^-1 (``local``
    itself for None: the rest pose)."""
    return local if mean is None else quat_normalize(quat_mul(local, mean[None] * [-1, -1, -1, 1]))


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
    return tree_products(sk_r.parents, L, quat_mul, item_dims=1), weight


def _window_index(n: int, loop: bool) -> np.ndarray:
    """(n, 5) frame indices at offsets -2..2 (wrapped for loops, clamped otherwise)."""
    off = np.arange(-2, 3)
    idx = np.arange(n)[:, None] + off[None]
    return idx % n if loop else np.clip(idx, 0, n - 1)


def _loops(local: np.ndarray) -> bool:
    return len(local) > 2 and float(np.abs(np.abs(np.sum(local[0] * local[-1], axis=-1)) - 1).max()) < 1e-4


def choose_keyframes(target_g: np.ndarray, target_loop: bool, cand_g: list[np.ndarray], cand_loop: list[bool],
                     weight: np.ndarray, window: tuple[float, float] = WINDOW,
                     jump_cost: float = JUMP_COST, activity=None, cost=None) -> tuple[np.ndarray, np.ndarray]:
    """Pick one candidate frame per target frame.

    Parameters
    ----------
    target_g : (T, K, 4) global rotations of the clip being completed, mapped onto S_R
    cand_g : list of (C_i, K, 4), the candidate clips' frames mapped onto S_R
    weight : (K,) joint weights
    window : weights of the neighbour frames at distance 1 and 2
    jump_cost : Viterbi cost of a jump (0 gives the paper's per-frame argmax)
    activity : optional ((T,) the driver's activity per target frame, (C,) the completed
        part's per candidate frame, (C,) bool its frames held dead still, weight): the
        activities relative to their models' means; a still candidate frame (under
        ``STILL``) costs ``weight`` where the driver moves (over ``MOVING``): a moving driver
        gets a moving part, not a statue (issue 15); a dead still one costs ``FROZEN_COST``
        times that where the driver does not
    cost : optional (C,) cost of each candidate frame, taken from every target frame, or
        (T, C) per target frame: legs whose clip strides at another ground speed than the
        driver's, a pose that buries the part in the body (issue 16)

    Returns
    -------
    (T,) index into the concatenated candidate frames, and the (T,) windowed scores.
    """
    C = np.concatenate(cand_g)
    w = weight / max(weight.sum(), 1e-12)
    S = _similarity(target_g, C, w)
    T = len(target_g)
    tw = _window_index(T, target_loop)
    starts = np.cumsum([0] + [len(c) for c in cand_g])
    cw = np.concatenate([_window_index(len(c), lp) + s for c, lp, s in zip(cand_g, cand_loop, starts[:-1])])
    scores = np.zeros_like(S)
    for k, wgt in zip(range(5), (window[1], window[0], 1.0, window[0], window[1])):
        scores += wgt * S[tw[:, k]][:, cw[:, k]]
    scores /= 1.0 + 2 * sum(window)
    if activity is not None:
        drive, part, frozen, lam = activity
        # Only stillness under a moving driver costs: an active part is not pushed to match
        # the driver's every change (short active clips would then be jumped between).
        scores -= lam * ((drive[:, None] >= MOVING) & (part[None, :] < STILL))
        # A part held dead still (as the report's frozen_fraction counts it) costs under any
        # driver, a little: an idle T-rex head breathes with the idle it rides (issue 15).
        scores -= lam * FROZEN_COST * ((drive[:, None] < MOVING) & frozen[None, :])
    if cost is not None:
        scores -= cost if cost.ndim == 2 else cost[None, :]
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


def _similarity(a: np.ndarray, b: np.ndarray, w: np.ndarray, budget: int = 1 << 22) -> np.ndarray:
    """(T, C) sum over joints k of w[k] |a[t, k] . b[c, k]| for a (T, K, 4), b (C, K, 4).

    Joints of zero weight are left out, and joints whose rotations are equal in every frame
    of ``a`` and ``b`` (an unanimated leaf under its parent, a chain keyed as one) are
    counted once with their weights summed: the same sum, exactly, at a fraction of the cost
    on a rig with thousands of joints. The T x C x K products are taken in slices of at most
    ``budget`` elements.
    """
    T, C = len(a), len(b)
    live = np.nonzero(w > 0)[0]
    # Each joint's rotations over both sets as one byte string (+ 0.0 makes -0.0 and 0.0
    # one); np.unique over those is 20 times faster than over rows (axis=0). The groups
    # keep the joints' order.
    cols = np.ascontiguousarray(np.concatenate([a[:, live], b[:, live]]).transpose(1, 0, 2).reshape(len(live), -1) + 0.0)
    _, first, inverse = np.unique(cols.view(np.dtype((np.void, cols.itemsize * cols.shape[1]))).ravel(),
                                  return_index=True, return_inverse=True)
    order = np.argsort(first, kind="stable")
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    keep = live[first[order]]
    wk = np.bincount(rank[inverse.ravel()], weights=w[live], minlength=len(keep))
    out = np.zeros((T, C))
    step = max(1, budget // max(T * C, 1))
    for i in range(0, len(keep), step):
        k = keep[i:i + step]
        out += np.abs(np.einsum("tkd,ckd->tck", a[:, k], b[:, k])) @ wk[i:i + step]
    return out


def _smooth(q: np.ndarray, passes: int = 2) -> np.ndarray:
    """Light temporal smoothing of (T, ..., 4) quaternions, [1/4, 1/2, 1/4], ends kept."""
    q = continuous_signs(q)
    for _ in range(passes):
        if len(q) < 3:
            break
        q[1:-1] = quat_normalize(0.25 * q[:-2] + 0.5 * q[1:-1] + 0.25 * q[2:])
    return q
