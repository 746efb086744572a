"""Limb clearance: a limb that a clip swings through another part is turned out of it at
the limb's root (issue 16; the paper's second open limit, section 10.1).

The frame choice (:mod:`.burial`) keeps a completed part out of the body at rest, and the
fused-joint turn (:mod:`.clearance`) tilts a whole part; neither helps where one limb
passes through the other part: a mech's arms swing through the wolf body it rides in its
own run, a wolf's tail sweeps into the beetle shell it is grafted on, a completed torso's
hands hang into the deer's back. Here each such limb (the chain of one model's joints from
where its parent branches, down to its leaves: an arm from the upper arm, a tail from its
first joint below the graft) turns about its root, per frame, by the least-squares
rotation that carries its faces inside the other part (as :mod:`.metrics.intersection`
measures them) to that part's surface and a little beyond; the turns are held 2 frames
around the frames that need them, ramped in and out over ``RAMP`` frames, smoothed, and
bounded by the recipe's ``completion.limb_clearance`` degrees. A turn is kept only where
it lowers the clip's intersection.

Legs (those that end in a foot, and joints named as a leg's) are left to planting: a turn
would lift a planted foot, or stretch a shin to an IK-target foot. So are limbs that hold a
fused joint (the other part hangs from them).

By default only completed limbs turn: a clip's own bones play exactly as in its source (the
paper's promise). ``completion.own_limb_clearance`` turns the clip's own limbs too; such a
joint no longer takes its rotation from the clip, the report names it (``cleared_joints``)
and contract 3's far field, over the joints that do, leaves its vertices out.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .geometry import native
from .geometry.edges import unique_ids
from .joint_names import role
from .metrics.animation import rotation_steps
from .metrics.intersection import PROXY_CELLS, Parts, intersection_parts, sampled_frames
from .model import Clip, Model, Skin, Track
from .planting import feet
from .skinning import global_transforms, lbs_many, local_poses, poses, skinning_matrices
from .transforms import quat_mul, quat_normalize, quat_to_matrix, rotvec_to_quat

LEGS = {"thigh", "shin", "foot", "leg"}     # roles of the joints left to planting
SHARE = 0.01        # a frame needs clearing where a part has more than this share of its area inside another
RAMP = 6            # frames over which a turn is blended in and out
HOLD = 2            # frames each side of a frame that needs a turn that keep it whole
MARGIN = 0.5        # proxy cells beyond the other part's surface that a cleared face is carried
STEPS = (0.2, 0.4, 0.6, 0.8, 1.0)     # shares of the bound tried per frame along the least-squares axis
MAX_TURNS = 3       # limbs tried per clip, at most
ACCEL_GROWTH = 1.5  # a turn may raise its joint's mean angular acceleration this many times ...
ACCEL_ADDED = 0.5   # ... or by this many degrees / frame², whichever is more


def limb_roots(skeleton, owner: np.ndarray) -> np.ndarray:
    """(J,) for each joint, the joint at the root of its limb, or -1.

    A limb is a chain of one model's joints: it starts at a joint whose parent branches, is
    fused or is another model's (the owner -1 marks a fused joint), and runs down single
    children to a leaf; a hand's fingers (and a forearm's palms) belong to the arm. A
    shoulder (clavicle, collar) hands its limb to its child, the arm's own pivot. A chain
    that branches again (a neck that carries the head and both arms) is no limb: its turn
    would swing the whole of what hangs from it. Legs (those that end in a foot, and
    joints named as a leg's) have none, and nor do joints hung straight off a root.
    """
    par = skeleton.parents
    n = len(par)
    roles = [role(x) for x in skeleton.names]
    hand = np.array([r in ("hand", "finger") for r in roles], dtype=bool)
    kids = np.bincount(par[par >= 0], minlength=n)
    # A joint whose children are a hand's fingers or palms does not branch the body.
    other_kids = np.bincount(par[(par >= 0) & ~hand], minlength=n)
    branches = (kids > 1) & ~(np.array([r == "hand" for r in roles], dtype=bool) | (other_kids == 0))
    start = -np.ones(n, dtype=np.int64)
    for k in range(n):                       # parents precede their children
        p = par[k]
        if owner[k] < 0 or p < 0:
            continue
        chained = owner[p] == owner[k] and not branches[p] and start[p] >= 0
        start[k] = start[p] if chained else (k if par[p] >= 0 or owner[p] < 0 else -1)
    bad = branches.copy()
    bad[owner < 0] = True
    bad[feet(skeleton, np.arange(n))] = True
    # Legs too, by name where their feet are IK targets hung off the root (free game rigs):
    # a turned thigh would stretch the shin to a foot that stays put.
    bad |= np.array([r in LEGS for r in roles], dtype=bool)
    # A limb with any such joint is none.
    limb_bad = np.zeros(n, dtype=bool)
    limb_bad[start[(start >= 0) & bad]] = True
    start[(start >= 0) & limb_bad[np.maximum(start, 0)]] = -1
    # A shoulder's limb turns at the arm below it: its one child in the limb.
    inner = np.nonzero((par >= 0) & (start >= 0) & (start == np.where(par >= 0, par, -2)))[0]
    limb_kids = np.bincount(par[inner], minlength=n)
    for c in inner:
        r = par[c]
        if roles[r] == "shoulder" and limb_kids[r] == 1:
            start[(start == r) & (np.arange(n) != r)] = c
    return start


@dataclass
class Cleared:
    """What :func:`clear_limbs` did and measured.

    Attributes
    ----------
    turns : {clip name: {"deg": the largest turn, "joints": [the turned joints]}}
    shares : {clip name: the clip's ``self_intersection`` as it ends (contract 3: the
        report's own figure, on the same sampled frames and parts)}
    parts : the :class:`~.metrics.intersection.Parts` they were measured on
    """

    turns: dict = field(default_factory=dict)
    shares: dict = field(default_factory=dict)
    parts: Parts | None = None


def clear_limbs(model: Model, face_model: np.ndarray, roots: np.ndarray, drivers: list[str], bound_deg: float,
                own_deg: float = 0.0) -> Cleared:
    """Turn limbs of ``model``'s clips, in place, out of the parts they pass through.

    Parameters
    ----------
    face_model : (F,) input model of each output face (-1 on the junction), as the report
        has it (:func:`~.metrics.mesh.face_provenance`): the search measures what the report does
    roots : (J,) :func:`limb_roots` of the output skeleton
    drivers : (J,) the model whose clips drive each joint (a clip named ``model.clip``
        plays its own model's joints as they are in its source, and completes the others)
    bound_deg : the largest turn of a completed limb (0: none)
    own_deg : the largest turn of a limb of the clip's own model (0, the default: none, so
        the clip's own bones play exactly as in its source, the paper's promise)
    """
    out = Cleared()
    if max(bound_deg, own_deg) <= 0 or not (roots >= 0).any() or not model.clips:
        return out
    parts = out.parts = intersection_parts(model, face_model)
    if parts is None:
        return out
    sk = model.skeleton
    cell = float(np.linalg.norm(np.ptp(model.mesh.positions, axis=0))) / PROXY_CELLS
    skin = Skin(model.skin.joints[parts.vertices], model.skin.weights[parts.vertices])
    limbs = [roots[_dominant(parts, a)] for a in range(len(parts.query))]
    drivers = np.array(drivers, dtype=object)
    for clip in model.clips:
        frames = clip.tracks[0].times if clip.tracks else None
        if frames is None or any(len(tr.times) != len(frames) or tr.interpolation == "CUBICSPLINE"
                                 for tr in clip.tracks):
            continue
        own = drivers == clip.name.split(".", 1)[0]
        bounds = np.radians(np.where(own, own_deg, bound_deg))               # (J,)
        mine = [np.where((r >= 0) & (bounds[np.maximum(r, 0)] > 0), r, -1) for r in limbs]
        # The search runs on the report's sampled frames; the turns are smooth, and are
        # interpolated between them.
        pick_t = sampled_frames(clip)
        times = frames[pick_t]
        G, P = _pose(model, clip, times, parts, skin)
        state = (G, P, *_inside(P, parts))
        tried: set[int] = set()
        worst, turned = 0.0, []
        for _ in range(MAX_TURNS):
            shares = _shares(state[2], parts)
            pick = _worst_limb(state[2], shares, parts, mine, tried)
            if pick is None:
                break
            a, b, r = pick
            tried.add(r)
            turn = _turn(state, shares[(a, b)], parts, a, b, limbs[a] == r, sk.parents[r], r, cell, bounds[r])
            if turn is None:
                continue
            every = _every_frame(turn, pick_t, len(frames))
            candidate = _turned(sk, clip, r, every)
            before = _acceleration(sk, clip, r)
            if _acceleration(sk, candidate, r) > max(ACCEL_GROWTH * before, before + ACCEL_ADDED):
                continue         # the turn would shake the limb more than it clears it
            G, P = _pose(model, candidate, times, parts, skin)
            trial = (G, P, *_inside(P, parts, state[1:]))
            new = _shares(trial[2], parts)
            if _excess(new) < _excess(shares) - 1e-9 and _worst(new) <= _worst(shares) + 1e-12:
                clip.tracks[:] = candidate.tracks
                state = trial
                worst = max(worst, float(np.linalg.norm(every, axis=1).max()))
                turned.append(sk.names[r])
        if turned:              # the report's figure, measured afresh
            state = (state[0], state[1], *_inside(state[1], parts))
        out.shares[clip.name] = _worst(_shares(state[2], parts))
        if turned:
            out.turns[clip.name] = {"deg": round(float(np.degrees(worst)), 4), "joints": turned}
    return out


def _every_frame(turn: np.ndarray, at: np.ndarray, n: int) -> np.ndarray:
    """(n, 3) the turns (k, 3) found at frames ``at`` (k,), at every frame: a piecewise
    cubic without overshoot (C1: a linear one would kick at every sampled frame, and the
    angular jitter with it), then eased once more at the full rate."""
    if len(at) == n:
        return turn
    from scipy.interpolate import PchipInterpolator
    out = PchipInterpolator(at, turn, axis=0)(np.arange(n))
    out[1:-1] = 0.25 * out[:-2] + 0.5 * out[1:-1] + 0.25 * out[2:]
    return out


def _dominant(parts: Parts, a: int) -> np.ndarray:
    """(q,) the joint with the most weight over the three corners of each tested face of part a."""
    corners = parts.query[a][0]
    W = parts.weights
    if not len(corners):
        return np.zeros(0, dtype=np.int64)
    summed = W[corners[:, 0]] + W[corners[:, 1]] + W[corners[:, 2]]
    return np.asarray(summed.argmax(axis=1)).ravel().astype(np.int64)


def _pose(model: Model, clip: Clip, times: np.ndarray, parts: Parts, skin: Skin):
    """(G (T, J, 4, 4), P (T, n, 3)): the clip's joint transforms and the parts' vertices at
    ``times``, posed as the report poses them (morph targets too, where the model has any)."""
    sk = model.skeleton
    G = global_transforms(sk, *local_poses(sk, clip, times))
    if model.mesh.morph_targets:
        return G, poses(model, clip, times, vertices=parts.vertices, batched=True, W=parts.weights)
    return G, lbs_many(model.mesh.positions[parts.vertices], skin, skinning_matrices(sk, G), parts.weights)


def _inside(P: np.ndarray, parts: Parts, old=None):
    """({(a, b): (T, q) part a's tested faces newly inside part b}, {(b, t): part b's
    proxy at frame t, for :func:`_within`}) of the parts posed at P (T, n, 3). ``old``: (P,
    masks, proxies) of the same frames before a turn: only what the turn moved is asked again."""
    T = len(P)
    proxies, masks, swept = {}, {}, {}
    for b, proxy in enumerate(parts.proxy):
        if not len(proxy):
            continue
        verts = unique_ids(proxy)
        used = P[:, verts]                                               # (T, v, 3)
        lo, hi = used.min(axis=1), used.max(axis=1)
        moved = None if old is None else (used != old[0][:, verts]).any(axis=2)
        for t in range(T):
            if moved is not None and not moved[t].any():
                proxies[(b, t)] = old[2][(b, t)]
                continue
            proxies[(b, t)] = (lo[t], hi[t], _lazy_winding(P[t], proxy))
            if moved is not None:
                # Only points the moving triangles swept over change sides (near enough:
                # what the clip ends with is measured afresh).
                hit = np.zeros(len(P[t]), dtype=bool)
                hit[verts[moved[t]]] = True
                touched = unique_ids(proxy[hit[proxy].any(axis=1)])
                both = np.concatenate([P[t][touched], old[0][t][touched]])
                swept[(b, t)] = (both.min(axis=0), both.max(axis=0))
    centroids = {}
    for (a, b), rest in parts.inside.items():
        corners = parts.query[a][0]
        m = old[1][(a, b)].copy() if old is not None else np.zeros((T, len(corners)), dtype=bool)
        if len(corners) and len(parts.proxy[b]):
            if a not in centroids:
                X = P[:, corners]                                        # (T, q, 3, 3)
                changed = None if old is None else (X != old[0][:, corners]).any(axis=(2, 3))
                centroids[a] = (X.mean(axis=2), changed)
            C, changed = centroids[a]
            for t in range(T):
                ask = slice(None)
                if old is not None:
                    ask = changed[t]
                    if (b, t) in swept:
                        lo, hi = swept[(b, t)]
                        ask = ask | ((C[t] >= lo) & (C[t] <= hi)).all(axis=1)
                    if not ask.any():
                        continue
                m[t, ask] = _within(proxies[(b, t)], C[t][ask]) & ~rest[ask]
        masks[(a, b)] = m
    return masks, proxies


def _lazy_winding(V: np.ndarray, F: np.ndarray):
    """:func:`~.geometry.native.winding_tree` of V (n, 3), F (k, 3), built at its first
    query: most posed proxies are never asked (no tested face comes near their box), and
    the build costs more than the queries (0.5-1.3 ms for a few hundred triangles)."""
    tree = None

    def query(Q: np.ndarray) -> np.ndarray:
        nonlocal tree
        if tree is None:
            tree = native.winding_tree(V, F)
        return tree(Q)
    return query


def _within(proxy, X: np.ndarray) -> np.ndarray:
    """(n,) bool: points X (n, 3) inside a posed proxy (winding number > 1/2); those outside
    its bounding box, where no winding number reaches 1/2, are not asked."""
    lo, hi, winding = proxy
    near = ((X >= lo) & (X <= hi)).all(axis=1)
    out = np.zeros(len(X), dtype=bool)
    if near.any():
        out[near] = winding(X[near]) > 0.5
    return out


def _shares(masks: dict, parts: Parts) -> dict:
    """{(a, b): (T,) share of part a's tested area newly inside part b}."""
    out = {}
    for (a, b), m in masks.items():
        area = parts.query[a][1]
        total = float(area.sum())
        out[(a, b)] = (m @ area) / total if total > 0 else np.zeros(len(m))
    return out


def _worst(shares: dict) -> float:
    """The clip's largest share over frames and pairs."""
    return float(np.max(np.stack(list(shares.values())), initial=0.0))


def _acceleration(skeleton, clip: Clip, joint: int) -> float:
    """The mean angular acceleration (degrees / frame²) of one joint's local rotation over
    the clip's frames (as contract 3's ``angular_jitter_ratio`` measures a part's)."""
    times = clip.tracks[0].times
    if len(times) < 3:
        return 0.0
    w = rotation_steps(local_poses(skeleton, clip, times)[1][:, [joint]])
    return float(np.degrees(np.linalg.norm(np.diff(w, axis=0), axis=-1)).mean())


def _excess(shares: dict) -> float:
    """How far the clip's frames are over ``SHARE``, summed (the worst pair per frame)."""
    worst = np.max(np.stack(list(shares.values())), axis=0)
    return float(np.clip(worst - SHARE, 0, None).sum())


def _worst_limb(masks: dict, shares: dict, parts: Parts, limbs: list, tried: set):
    """(a, b, root) of the limb not yet tried with the most area inside another part over
    the frames where that pair needs clearing, or None."""
    best, pick = 0.0, None
    for (a, b), m in masks.items():
        need = shares[(a, b)] > SHARE
        if not need.any():
            continue
        area = parts.query[a][1]
        per_face = m[need].sum(axis=0) * area                         # (q,)
        ok = limbs[a] >= 0
        if not ok.any():
            continue
        totals = np.bincount(limbs[a][ok], weights=per_face[ok])
        for r in np.argsort(-totals, kind="stable"):
            if totals[r] <= 0:
                break
            if int(r) not in tried:
                if totals[r] > best:
                    best, pick = float(totals[r]), (a, b, int(r))
                break
    return pick


def _turn(state, share: np.ndarray, parts: Parts, a: int, b: int, limb: np.ndarray, parent: int, r: int,
          cell: float, bound: float) -> np.ndarray | None:
    """(T, 3) rotation vectors, in the frame of ``r``'s parent, that turn limb ``r`` (its
    tested faces of part a: ``limb`` (q,) bool) out of part b, or None where no frame has
    a turn that helps. Per frame, the axis of the least-squares rotation about the joint
    that carries the faces inside to the nearest point of b's proxy and ``MARGIN`` cells
    beyond; then the smallest angle along it (that rotation's, or ``STEPS`` of the bound)
    that leaves the least inside."""
    G, P, masks, proxies = state
    corners, area = parts.query[a]
    corners, area = corners[limb], area[limb]
    rest = parts.inside[(a, b)][limb]
    inside = masks[(a, b)][:, limb]
    need = np.nonzero((share > SHARE) & inside.any(axis=1))[0]
    if not len(need):
        return None
    T = len(P)
    omega = np.zeros((T, 3))
    proxy = parts.proxy[b]
    for t in need:
        C = P[t][corners].mean(axis=1)                                  # (k, 3)
        p = G[t, r, :3, 3]
        x, w = C[inside[t]], area[inside[t]]
        d2, _, cp = native.point_mesh_squared_distance(x, P[t], proxy)
        e = cp - x
        e += MARGIN * cell * e / np.maximum(np.sqrt(d2), 1e-12)[:, None]
        lever = x - p
        A = (w[:, None, None] * (np.einsum("ki,ki->k", lever, lever)[:, None, None] * np.eye(3)
                                 - lever[:, :, None] * lever[:, None, :])).sum(axis=0)
        A += 1e-2 * np.trace(A) / 3 * np.eye(3)
        om = np.linalg.solve(A, (w[:, None] * np.cross(lever, e)).sum(axis=0))
        size = float(np.linalg.norm(om))
        if size < 1e-12:
            continue
        # The least-squares turn's axis at growing angles up to the bound, all tried in one
        # winding-number call: the linearized size alone falls short where the limb's
        # faces lie near its pivot.
        angles = np.array(sorted({min(size, bound), *(f * bound for f in STEPS)}))
        R = _matrices(om / size * angles[:, None])                      # (n, 3, 3)
        moved = p + np.einsum("nij,kj->nki", R, C - p)                  # (n, k, 3)
        left = _within(proxies[(b, t)], moved.reshape(-1, 3)).reshape(len(angles), -1) & ~rest
        got = left @ area                                               # (n,)
        k = int(np.argmax(got <= 0)) if (got <= 0).any() else int(np.argmin(got))
        if got[k] < float(w.sum()) - 1e-12:
            omega[t] = om / size * angles[k]
    if not np.abs(omega).any():
        return None
    # In the parent's frame: the turn then rides on whatever the parent does.
    if parent >= 0:
        Rp = G[:, parent, :3, :3]
        Rp = Rp / np.linalg.norm(Rp, axis=-2, keepdims=True)
        omega = np.einsum("tji,tj->ti", Rp, omega)
    # Each frame takes the largest turn within HOLD frames of it (a plateau, not a turn
    # that follows every frame's own need), else the nearest one, faded over RAMP frames.
    keys = np.nonzero(np.abs(omega).any(axis=1))[0]
    t = np.arange(T)
    gap = np.abs(t[:, None] - keys[None, :])                            # (T, k)
    size = np.where(gap <= HOLD, np.linalg.norm(omega[keys], axis=1)[None, :], -1.0)
    held = size.max(axis=1) >= 0
    pick = np.where(held, keys[np.argmax(size, axis=1)], keys[np.argmin(gap, axis=1)])
    fade = np.clip(1 - (np.abs(t - pick) - HOLD) / (RAMP + 1), 0, 1)
    curve = omega[pick] * fade[:, None]
    for _ in range(3):
        curve[1:-1] = 0.25 * curve[:-2] + 0.5 * curve[1:-1] + 0.25 * curve[2:]
    size = np.linalg.norm(curve, axis=1, keepdims=True)
    return curve * np.minimum(1.0, bound / np.maximum(size, 1e-12))


def _matrices(v: np.ndarray) -> np.ndarray:
    """(n, 3, 3) rotation matrices of rotation vectors v (n, 3), none of them zero."""
    return quat_to_matrix(rotvec_to_quat(v))


def _turned(skeleton, clip: Clip, joint: int, turn: np.ndarray) -> Clip:
    """A copy of ``clip`` whose ``joint``'s local rotation is first turned by ``turn`` (T, 3)
    (rotation vectors in its parent's frame), every other track shared."""
    q = rotvec_to_quat(turn)
    tracks, found = [], False
    for tr in clip.tracks:
        if tr.joint == joint and tr.path == "rotation":
            found = True
            tr = Track(joint, "rotation", tr.times, quat_normalize(quat_mul(q, tr.values)), tr.interpolation)
        tracks.append(tr)
    if not found:
        times = clip.tracks[0].times
        rest = np.tile(skeleton.rotations[joint], (len(times), 1))
        tracks.append(Track(joint, "rotation", times.copy(), quat_normalize(quat_mul(q, rest))))
    return Clip(clip.name, tracks, clip.morph_tracks)
