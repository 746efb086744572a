"""Planted feet for completed legs (issue 16; beyond the paper's limits, section 10.1).

Completed legs play keyframes chosen for their pose, not for their contact with the
ground: across cross-fades and jumps their feet slide, and a lowered candidate body
pushes them under the floor. After completion each foot of a completed leg is found
(:func:`feet`), its contact frames detected (low in the clip), and the foot held on the
ground there by an analytic two-bone IK on its two parents (:func:`two_bone_ik`, the knee
kept in its hinge plane), blended in and out over ``BLEND`` frames. In an in-place clip
the ground is a treadmill that moves, relative to the root, as under the clip the legs'
frames come from (:func:`ground_velocity`: the animation stage also chooses legs whose
treadmill matches the driver's); in a clip whose root travels, it is the world. No foot
goes below its rest height, and no plant moves a foot by more than ``REACH`` of its leg.

Everything is vectorized over frames; thresholds are shares of the skeleton's height or
of the leg's length.
"""

from __future__ import annotations

import functools

import numpy as np

from .joint_names import role, sides
from .model import Clip, Track
from .skinning import local_poses, tree_products, with_ancestors
from .transforms import continuous_signs, matrix_to_quat, quat_conj, quat_mul, quat_normalize, trs_to_matrix

FOOT_BAND = 0.15   # a foot is a chain end within this share of the skeleton's height from its lowest joint, ...
MIDLINE = 0.02    # ... off the body's midline by more than this share of it (or named left or right) ...
GROUND = 0.05      # ... that comes within this share of it of the ground (its lowest in a clip) ...
TOUCHING = 0.25    # ... in at least this share of its model's frames
LIFT = 0.2         # in contact: within this share of the foot's height range over the clip of its lowest,
CONTACT = 0.01     # ... plus this share of the skeleton's height
BLEND = 6          # frames over which a plant is blended in before a contact and out after it
LEG = 0.15         # a plantable leg: its foot this share of the height under the joint two above it at rest
REACH = 0.25       # a plant moves a foot at most this share of its leg's length from its frames' pose
SOFT = 0.05        # a two-bone IK eases the last this share of a leg's reach (no knee lock and snap)
TRAVEL = 0.1       # a root moving faster than this many leg lengths per second travels over the ground


def feet(skeleton, joints: np.ndarray, clips=()) -> np.ndarray:
    """(f,) the foot joints among ``joints`` (a part).

    For each chain end of the part (a joint with no child in it), the lowest at rest of it
    and its two parents in the part (a root or an IK helper is no foot), kept within ``FOOT_BAND`` of the
    skeleton's height from its lowest joint; given the model's ``clips``, only those that
    touch the ground in at least ``TOUCHING`` of the frames: within ``GROUND`` of the
    height of their own lowest in the clip, that lowest within twice that of the lowest
    foot's. A long-armed robot's fingers hang low, but seldom reach the floor.
    """
    joints = np.asarray(joints, dtype=np.int64)
    if not len(joints):
        return joints
    pos = rest_positions(skeleton)
    y = pos[:, 1]
    lo, height = float(y.min()), float(np.ptp(y)) or 1.0
    par = skeleton.parents
    inside = np.zeros(skeleton.n_joints, dtype=bool)
    inside[joints] = True
    has_child = np.zeros(skeleton.n_joints, dtype=bool)
    p = par[joints]
    has_child[p[(p >= 0) & inside[np.maximum(p, 0)]]] = True
    # Each chain end and its two parents in the part, all at once (a rig with thousands of
    # leaves costs no Python loop over them).
    chain = [joints[~has_child[joints]]]
    for _ in range(2):
        up = np.where(chain[-1] >= 0, par[np.maximum(chain[-1], 0)], -1)
        chain.append(np.where((chain[-1] >= 0) & (up >= 0) & inside[np.maximum(up, 0)], up, -1))
    M = np.stack(chain, axis=1)                                        # (E, 3), -1 past the chain
    ok = (M >= 0) & (par[np.maximum(M, 0)] >= 0)
    band = lo + FOOT_BAND * height
    low = ok & (y[np.maximum(M, 0)] <= band)
    # A root or an IK helper (a pole target swung below the floor) is no foot; only the
    # joints low enough to be one are asked their names (the rest are no feet anyway).
    roles = {int(j): role(skeleton.names[j]) for j in np.unique(M[low])}
    helper = [j for j, r in roles.items() if r == "helper"]
    if helper:
        ok &= ~np.isin(M, helper)
    # A chain that ends in a finger is a hand's (a long-armed robot's fingers hang as low
    # as a quadruped's wrists).
    ok &= ~np.isin(M[:, :1], [j for j, r in roles.items() if r == "finger"])
    yv = np.where(ok, y[np.maximum(M, 0)], np.inf)
    k = M[np.arange(len(M)), np.argmin(yv, axis=1)]
    cand = set(k[yv.min(axis=1) <= band].tolist()) if len(M) else set()
    cand = np.array(sorted(cand), dtype=np.int64)
    # Legs come in pairs, left and right, and so do the joints above each foot: a chain end
    # on the body's midline is a tail (a dolphin's, posed upright for a mermaid, hangs lowest
    # and sweeps the floor), and sided ends on a midline joint are its fins (the flukes).
    # Feet hung straight off a root are IK targets, whose parent has no side.
    if len(cand):
        side = sides(skeleton.names, pos, MIDLINE)
        up = par[cand]
        cand = cand[(side[cand] != 0) & ((side[up] == side[cand]) | (par[np.maximum(up, 0)] < 0))]
    clips = [c for c in clips if c.tracks]
    if clips and len(cand):
        touching = []
        for c in clips:
            h = _globals(skeleton, c, _times(c), cand)[:, :, 1, 3]
            # Down on its own lowest, and that near the lowest foot's (a wrist is no toe).
            own = h.min(axis=0)
            touching.append((h <= own + GROUND * height) & (own <= own.min() + 2 * GROUND * height))
        cand = cand[np.concatenate(touching).mean(axis=0) >= TOUCHING]
    return cand


def _globals(skeleton, clip: Clip | None, times: np.ndarray, joints: np.ndarray) -> np.ndarray:
    """(T, n, 4, 4) global transforms of ``joints`` (n,) only: forward kinematics over them and
    their ancestors (a 3,000-joint rig's feet cost their legs, not the whole tree)."""
    sub, remap, parents = with_ancestors(skeleton.parents, joints)
    T, R, S = local_poses(skeleton, clip, times)
    G = tree_products(parents, trs_to_matrix(T[:, sub], R[:, sub], S[:, sub]), np.matmul, item_dims=2)
    return G[:, remap[np.asarray(joints, dtype=np.int64)]]


def _times(clip: Clip, fps: int = 30) -> np.ndarray:
    n = max(2, int(np.ceil(clip.duration * fps)) + 1)
    return np.linspace(clip.start, clip.end, n)


def rest_heights(skeleton) -> np.ndarray:
    """(J,) world height of every joint in the rest pose."""
    return rest_positions(skeleton)[:, 1]


def rest_positions(skeleton) -> np.ndarray:
    """(J, 3) world position of every joint in the rest pose (kept for the last few
    skeletons: the feet of a 3,000-deep chain are asked for once per clip)."""
    def raw(a, dtype):
        return np.ascontiguousarray(a, dtype=dtype).tobytes()
    return _rest_positions(raw(skeleton.parents, np.int64), raw(skeleton.translations, np.float64),
                           raw(skeleton.rotations, np.float64), raw(skeleton.scales, np.float64), skeleton.n_joints).copy()


@functools.lru_cache(maxsize=16)
def _rest_positions(parents: bytes, translations: bytes, rotations: bytes, scales: bytes, n: int) -> np.ndarray:
    par = np.frombuffer(parents, dtype=np.int64)
    T = np.frombuffer(translations, dtype=np.float64).reshape(1, n, 3)
    R = np.frombuffer(rotations, dtype=np.float64).reshape(1, n, 4)
    S = np.frombuffer(scales, dtype=np.float64).reshape(1, n, 3)
    return tree_products(par, trs_to_matrix(T, R, S), np.matmul, item_dims=2)[0, :, :3, 3]


def root_joint(skeleton) -> int:
    return int(np.nonzero(skeleton.parents < 0)[0][0])


def contact_frames(P: np.ndarray, tol: float) -> np.ndarray:
    """(T, f) bool: frames where each foot is on the ground, i.e. low: within ``LIFT`` of its
    height range over the clip, plus ``tol``, of its lowest. Speed is no test: in an
    in-place clip a foot in stance moves with the treadmill, as fast as in the swing.

    Parameters
    ----------
    P : (T, f, 3) world positions of the feet; tol : a height (a small share of the leg)
    """
    h = P[..., 1]
    lo = h.min(axis=0)
    return h <= lo + LIFT * (h.max(axis=0) - lo) + tol


def clean_runs(mask: np.ndarray, gap: int = 2, shortest: int = 3) -> np.ndarray:
    """(T, f) contact frames with gaps of at most ``gap`` frames filled and runs shorter than
    ``shortest`` dropped: a foot that flickers on and off the ground would be planted and
    released every frame."""
    out = mask.copy()
    for i in range(mask.shape[1]):
        for a, b in segments(~out[:, i]):
            if 0 < a and b < len(out) - 1 and b - a + 1 <= gap:
                out[a:b + 1, i] = True
        for a, b in segments(out[:, i]):
            if b - a + 1 < shortest:
                out[a:b + 1, i] = False
    return out


def _horizontal_velocity(x: np.ndarray, times: np.ndarray) -> np.ndarray:
    v = np.gradient(x, times, axis=0)
    v[..., 1] = 0.0
    return v


def ground_velocity(skeleton, clip: Clip | None, times: np.ndarray) -> np.ndarray:
    """(3,) horizontal velocity, relative to the root, of a model's own feet in contact over
    one of its clips (the median): the treadmill an in-place clip walks on, minus the root's
    motion in one that moves (0 for a model without feet or a clip where they stand)."""
    if clip is None or len(times) < 3:
        return np.zeros(3)
    foot = feet(skeleton, np.arange(skeleton.n_joints), [clip])
    if not len(foot):
        return np.zeros(3)
    G = _globals(skeleton, clip, times, np.append(foot, root_joint(skeleton)))
    P = G[:, :-1, :3, 3]
    rel = _horizontal_velocity(P, times) - _horizontal_velocity(G[:, -1, :3, 3], times)[:, None]
    contact = contact_frames(P, CONTACT * (float(np.ptp(rest_heights(skeleton))) or 1.0))
    return np.median(rel[contact], axis=0) if contact.any() else np.zeros(3)


def _between(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """(..., 4) the smallest rotations taking directions u to v (..., 3), xyzw."""
    u = u / np.maximum(np.linalg.norm(u, axis=-1, keepdims=True), 1e-300)
    v = v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-300)
    q = np.concatenate([np.cross(u, v), 1.0 + np.sum(u * v, axis=-1, keepdims=True)], axis=-1)
    # Opposite directions: a half turn about any axis across u.
    flat = q[..., 3] < 1e-9
    if flat.any():
        a = np.cross(u[flat], [1.0, 0, 0])
        bad = np.linalg.norm(a, axis=-1) < 1e-6
        a[bad] = np.cross(u[flat][bad], [0, 1.0, 0])
        q[flat] = np.concatenate([a, np.zeros((len(a), 1))], axis=-1)
    return quat_normalize(q)


def _rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """(..., 3) v rotated by unit quaternions q (..., 4)."""
    w, r = q[..., 3:], q[..., :3]
    t = 2.0 * np.cross(r, v)
    return v + w * t + np.cross(r, t)


def two_bone_ik(A: np.ndarray, B: np.ndarray, C: np.ndarray, P: np.ndarray,
                normal: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Analytic two-bone IK, vectorized: the global rotations that bring the end C of the
    chain A (hip) - B (knee) - C (foot) to P, keeping the bone lengths and the plane the
    knee bends in; out of reach, the leg points at P as far as it goes.

    Parameters
    ----------
    A, B, C, P : (T, 3)
    normal : (T, 3) the normal of the bend plane, ``(C - A) x (B - A)`` of a bent knee (by
        default the chain's own; a nearly straight leg has none to trust)

    Returns
    -------
    R1 : (T, 4) rotation of the upper bone about A; R2 : (T, 4) rotation of the lower bone
    about its new knee, applied after R1 (global, xyzw)
    """
    l1 = np.linalg.norm(B - A, axis=1)
    l2 = np.linalg.norm(C - B, axis=1)
    AP = P - A
    d = np.linalg.norm(AP, axis=1)
    # Soft reach: past (1 - SOFT) of the leg's length the distance eases towards full
    # extension instead of stopping at it. A knee's angle changes infinitely fast near a
    # straight leg, so a hard stop locks the knee, then snaps it, from frame to frame.
    full = l1 + l2
    soft = SOFT * full
    start = full - soft
    eased = start + soft * (1 - np.exp(-(np.maximum(d, start) - start) / np.maximum(soft, 1e-300)))
    d = np.clip(np.where(d > start, eased, d), np.abs(l1 - l2) * 1.001 + 1e-12, full * 0.9999)
    u = AP / np.maximum(np.linalg.norm(AP, axis=1, keepdims=True), 1e-300)
    n = np.cross(C - A, B - A) if normal is None else normal
    v = np.cross(n, u)
    v /= np.maximum(np.linalg.norm(v, axis=1, keepdims=True), 1e-300)
    cos_a = np.clip((l1 ** 2 + d ** 2 - l2 ** 2) / np.maximum(2 * l1 * d, 1e-300), -1.0, 1.0)
    knee = A + l1[:, None] * (cos_a[:, None] * u + np.sqrt(1 - cos_a ** 2)[:, None] * v)
    R1 = _between(B - A, knee - A)
    foot = A + _rotate(R1, C - A)
    R2 = _between(foot - knee, A + d[:, None] * u - knee)
    return R1, R2


def bend_normals(A: np.ndarray, B: np.ndarray, C: np.ndarray, hip: np.ndarray) -> np.ndarray:
    """(T, 3) the bend plane's normal of a chain A - B - C (T, 3) in every frame, from the
    frame where the knee bends most, carried by the hip's global rotation ``hip`` (T, 4): a
    knee is a hinge in its hip's frame, so its plane does not flip where the leg is straight."""
    n = np.cross(C - A, B - A)
    k = int(np.argmax(np.linalg.norm(n, axis=1)))
    local = _rotate(quat_conj(hip[k]), n[k])
    return _rotate(hip, np.broadcast_to(local, n.shape))


def segments(mask: np.ndarray) -> list[tuple[int, int]]:
    """[(a, b)] inclusive runs of True in a (T,) bool."""
    d = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.nonzero(d == 1)[0], np.nonzero(d == -1)[0] - 1))


def plant_targets(P: np.ndarray, root: np.ndarray, times: np.ndarray, contact: np.ndarray,
                  velocity: np.ndarray, floor: np.ndarray, reach: np.ndarray, blend: int = BLEND) -> np.ndarray:
    """(T, f, 3) where each foot should be, in world coordinates.

    Each contact run starts where the foot lands and from there moves with the ground (the
    root's horizontal motion plus ``velocity``, the treadmill relative to the root) at the
    height it landed at; around it the plant is blended in and out over ``blend`` frames;
    everywhere a foot is kept at least at its ``floor`` height (f,). A plant that would move
    a foot farther than ``reach`` (f,) from where its frames put it is scaled down to that:
    legs chosen for another stride are helped, not torn.

    Parameters
    ----------
    P : (T, f, 3) world positions of the feet; root : (T, 3) of the root; times : (T,)
    contact : (T, f) bool (:func:`contact_frames`); velocity : (3,) or (T, 3)
    """
    T, f = P.shape[:2]
    out = P.copy()
    out[..., 1] = np.maximum(out[..., 1], floor)
    v = np.broadcast_to(velocity, (T, 3))
    moved = np.concatenate([np.zeros((1, 3)), np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(times)[:, None], axis=0)])
    drift = root * [1.0, 0.0, 1.0] + moved                              # where the ground has moved to
    for i in range(f):
        for a, b in segments(contact[:, i]):
            t = np.arange(max(0, a - blend), min(T - 1, b + blend) + 1)
            planted = out[a, i] + drift[t] - drift[a]
            far = float(np.linalg.norm(planted - out[t, i], axis=1).max())
            w = np.full(len(t), min(1.0, reach[i] / far) if far > 0 else 1.0)
            before, after = t < a, t > b
            w[before] *= 1 - (a - t[before]) / (blend + 1)
            w[after] *= 1 - (t[after] - b) / (blend + 1)
            out[t, i] = (1 - w[:, None]) * out[t, i] + w[:, None] * planted
    return out


def plant_feet(skeleton, clip: Clip, foot: np.ndarray, completed: np.ndarray, velocity: np.ndarray,
               weight: float = 1.0) -> int:
    """Plant the feet of the completed legs of one output clip, in place: the rotation
    tracks of each leg's hip, knee and ankle change (see the module docstring).

    Parameters
    ----------
    skeleton : the output skeleton; clip : one of its clips, every track on the same times
    foot : (f,) the feet to plant (feet of their own models: :func:`feet`)
    completed : (J,) bool joints the clip completes (only chains of three such joints move)
    velocity : (3,) or (T, 3) the ground's velocity relative to the root (a treadmill:
        :func:`ground_velocity` of the clip the legs' frames come from)
    weight : 0 leaves the clip as it is, 1 plants fully

    Returns
    -------
    The number of feet planted.
    """
    rot = {tr.joint: tr for tr in clip.tracks if tr.path == "rotation"}
    if weight <= 0 or not rot:
        return 0
    times = next(iter(rot.values())).times
    if len(times) < 3 or any(len(tr.times) != len(times) or tr.interpolation == "CUBICSPLINE"
                             for tr in clip.tracks):
        return 0
    chains, used = [], set()
    par = skeleton.parents
    rest = rest_positions(skeleton)
    y = rest[:, 1]

    def bones(chain):
        return sum(float(np.linalg.norm(rest[u] - rest[v])) for u, v in zip(chain, chain[1:]))
    for f in foot:
        # The two-bone chain is hip - knee - ankle: of the two chains ending at the foot or at
        # its parent (the lowest joint is often a toe under its ankle), the one of longer
        # bones. Bending a knee - ankle - toe chain folds the ankle like a knee.
        up = [int(f)]
        while len(up) < 4 and up[-1] >= 0:
            up.append(int(par[up[-1]]))
        options = [tuple(up[i:i + 3][::-1]) for i in (0, 1) if len(up) >= i + 3 and min(up[i:i + 3]) >= 0]
        options = [c for c in options if completed[list(c)].all() and all(j in rot for j in c)
                   and not used & set(c) and y[c[0]] - y[f] >= LEG * np.ptp(y)]
        if not options:
            continue            # no leg (fingers, a paw on a short chain): nothing for a two-bone IK
        chain = max(options, key=bones)
        used |= set(chain) | {int(f)}
        chains.append(chain + (int(f),))
    if not chains:
        return 0
    idx = np.array(chains)                                          # (c, 4): hip, knee, ankle, foot
    # Forward kinematics of the legs, their hips' parents and the root only.
    need = np.unique(np.concatenate([idx.ravel(), par[idx[:, 0]][par[idx[:, 0]] >= 0], [root_joint(skeleton)]]))
    at = {int(j): i for i, j in enumerate(need)}
    G = _globals(skeleton, clip, times, need)
    Q = matrix_to_quat(G[..., :3, :3] / np.linalg.norm(G[..., :3, :3], axis=-2, keepdims=True))
    pos = G[:, np.vectorize(at.get)(idx)][..., :3, 3]             # (T, c, 4, 3)
    root = G[:, at[root_joint(skeleton)], :3, 3]
    P = pos[:, :, 3]
    contact = clean_runs(contact_frames(P, CONTACT * float(np.ptp(y))))
    travel = _horizontal_velocity(root, times)
    leg = np.linalg.norm(pos[0, :, 1] - pos[0, :, 0], axis=1) + np.linalg.norm(pos[0, :, 2] - pos[0, :, 1], axis=1)
    if np.linalg.norm(travel, axis=1).mean() > TRAVEL * float(leg.max()):
        # The clip moves its root (root motion): the ground is the world, not a treadmill.
        velocity = -travel
    floor = y[idx[:, 3]]
    target = plant_targets(P, root, times, contact, velocity, floor, REACH * leg)
    goal = P + weight * _smoothed(target - P)
    # The smoothing must not pull a foot back under the floor.
    goal[..., 1] = np.maximum(goal[..., 1], P[..., 1] + weight * np.maximum(floor - P[..., 1], 0.0))
    for c, (hp, k, a, _) in enumerate(chains):
        A, B, C = pos[:, c, 0], pos[:, c, 1], pos[:, c, 2]
        # The ankle keeps its world orientation, so the foot under it moves with it.
        R1, R2 = two_bone_ik(A, B, C, C + goal[:, c] - P[:, c], bend_normals(A, B, C, Q[:, at[hp]]))
        qp = Q[:, at[int(par[hp])]] if par[hp] >= 0 else np.tile([0.0, 0, 0, 1], (len(times), 1))
        qh, qk, qa = Q[:, at[hp]], Q[:, at[k]], Q[:, at[a]]
        qh2 = quat_mul(R1, qh)
        qk2 = quat_mul(R2, quat_mul(R1, qk))
        # Local rotations under the new parents.
        new = {hp: quat_mul(quat_conj(qp), qh2), k: quat_mul(quat_conj(qh2), qk2), a: quat_mul(quat_conj(qk2), qa)}
        for j, q in new.items():
            rot[j].values = continuous_signs(quat_normalize(q))
    return len(chains)


def _smoothed(x: np.ndarray, passes: int = 2) -> np.ndarray:
    """(T, ...) with [1/4, 1/2, 1/4] passes over time, ends kept: the correction the IK
    makes changes smoothly from frame to frame."""
    x = x.copy()
    for _ in range(passes):
        if len(x) >= 3:
            x[1:-1] = 0.25 * x[:-2] + 0.5 * x[1:-1] + 0.25 * x[2:]
    return x


def lift_above_ground(skeleton, clip: Clip, foot: np.ndarray, weight: float = 1.0) -> float:
    """Raise the whole character, in place, in the frames where a foot of its completed legs
    would go under the ground (the lowest rest height of ``foot`` (f,)): every root's
    translation gets the lift, so nothing moves relative to anything else, only the body
    over the floor. For legs the IK cannot plant (IK-style rigs: a hoof on a target joint
    hanging off the root, moved by translation keys) under a driver that has no legs of its
    own: its crouch lowers the body its completed legs carry (issue 16: no foot more than
    0.5 % of the diagonal under the floor).

    The lift is the depth under the floor, spread over ``BLEND`` frames each way (a running
    maximum, then a running mean, so it is never less than the depth) and scaled by
    ``weight``; every track of the clip on the same times. Returns the largest lift.
    """
    if weight <= 0 or not len(foot) or not clip.tracks:
        return 0.0
    times = clip.tracks[0].times
    if len(times) < 2 or any(len(tr.times) != len(times) or tr.interpolation == "CUBICSPLINE" for tr in clip.tracks):
        return 0.0
    y = rest_heights(skeleton)
    low = _globals(skeleton, clip, times, np.asarray(foot, dtype=np.int64))[:, :, 1, 3].min(axis=1)
    depth = np.maximum(float(y[foot].min()) - low, 0.0)
    if depth.max() <= 1e-5 * (float(np.ptp(y)) or 1.0):
        return 0.0
    lift = weight * _envelope(depth, BLEND)
    trans = {tr.joint: tr for tr in clip.tracks if tr.path == "translation"}
    up = np.zeros((len(times), 3))
    up[:, 1] = lift
    for k in np.nonzero(skeleton.parents < 0)[0].tolist():
        if k in trans:
            trans[k].values = trans[k].values + up
        else:
            clip.tracks.append(Track(k, "translation", times.copy(), skeleton.translations[k] + up))
    return float(lift.max())


def _envelope(x: np.ndarray, w: int) -> np.ndarray:
    """(T,) a smooth curve never under x (T,): the maximum over each frame's window of w
    frames each way, then the mean of that over the same window (each mean's window holds
    the frame whose maximum covered x there)."""
    n = len(x)
    lo, hi = np.maximum(np.arange(n) - w, 0), np.minimum(np.arange(n) + w, n - 1)
    top = x.copy()
    for s in range(1, min(w, n - 1) + 1):          # the window's maximum, one shift at a time
        top[:-s] = np.maximum(top[:-s], x[s:])
        top[s:] = np.maximum(top[s:], x[:-s])
    c = np.r_[0.0, np.cumsum(top)]
    return (c[hi + 1] - c[lo]) / (hi - lo + 1)
