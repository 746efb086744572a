"""The report's per-clip figures (contract 3): far-field error, jitter ratios, part-frame motion,
mesh stretch, frozen fractions."""

from __future__ import annotations

import numpy as np

from ..animation import completed_feet, frame_times
from ..model import Clip, Model, Skin
from ..planting import feet
from ..skinning import global_transforms, local_poses, poses, weight_matrix
from ..transforms import invert_affine, quat_conj, quat_mul


def part_tops(parents: np.ndarray, driven: np.ndarray, owner=None) -> np.ndarray:
    """(K,) the top of each driven joint's part: the highest ancestor reached through driven
    joints only (the fused joint, or the root); -1 for joints not driven. With ``owner`` (K,)
    (each joint's model), through joints of the same model only: in a mix of three models
    a completed part of two (the fox body and the human torso under the cesium man's arm)
    has one top per model, each a joint its source model has too."""
    top = -np.ones(len(parents), dtype=np.int64)
    for k in range(len(parents)):            # parents precede their children
        if driven[k]:
            p = parents[k]
            same = p >= 0 and driven[p] and (owner is None or owner[p] == owner[k])
            top[k] = top[p] if same else k
    return top


def _posed(skeleton, clip: Clip | None, times, memo: dict | None = None):
    """(T, R, S, G) of ``clip`` at ``times``: local poses and world transforms. ``memo``: a
    dict that holds one output clip's, shared by the report's figures of that clip (each
    would otherwise pose it again)."""
    key = (id(skeleton), id(clip), np.asarray(times, dtype=np.float64).tobytes())
    if memo is not None and key in memo:
        return memo[key]
    T, R, S = local_poses(skeleton, clip, times)
    out = (T, R, S, global_transforms(skeleton, T, R, S))
    if memo is not None:
        memo[key] = out
    return out


pose_clip = _posed         # the same, for the report's other figures of a clip (self_intersection)


MAX_VERTICES = 20_000     # far-field check: more vertices than this are sampled, per part
MAX_EDGES = 65_536        # mesh stretch: more edges than this are sampled
STILL_POSITION = 1e-6     # part-frame ratios: motion under this share of the diagonal per frame (or frame²) ...
STILL_ANGLE = 1e-3        # ... or under this many degrees per frame (or frame²) is float noise, no motion


def far_field_error(model: Model, clip: Clip, src: Model, src_clip: Clip, source_joint: np.ndarray,
                    vertices: np.ndarray, source_vertices: np.ndarray, diagonal: float, samples: int = 6) -> float:
    """Contract 3's far-field error of an output clip driven by ``src_clip`` of ``src``.

    Parameters
    ----------
    source_joint : (K,) the source joint driving each output joint in this clip, -1 if none
    vertices, source_vertices : (n,) output vertices copied verbatim from ``src`` and their
        source vertices
    diagonal : the output's bounding-box diagonal

    The vertices kept are those whose influencing joints are all driven by the clip and
    belong to one part; each side is posed (the output with ``clip``, the source with
    ``src_clip``) and expressed in the frame of that part's top joint, with no fitting: the
    largest distance between the two over ``samples`` sampled times, over ``diagonal``.

    The top joint's frame is its skinning frame (its world transform times its inverse bind
    matrix): the plan's source model is placed where the output has the part at rest, so
    both sides agree at rest whatever bind rotation each joint has. (A fused top joint takes
    the receiver's bind, e.g. a thigh's rotated bone frame over a donor leg's axis-aligned
    one: in world-transform frames that constant rotation read as the part being off.)
    """
    driven = source_joint >= 0
    top = part_tops(model.skeleton.parents, driven)
    w = model.skin.weights[vertices]
    tops = np.where(w > 0, top[model.skin.joints[vertices]], -2)
    first = tops[np.arange(len(tops)), np.argmax(w, axis=1)] if len(tops) else np.zeros(0, dtype=np.int64)
    ok = (first >= 0) & ((tops == first[:, None]) | (w <= 0)).all(axis=1)
    if not ok.any():
        return 0.0
    n_ok = int(ok.sum())
    if n_ok > MAX_VERTICES:
        # A dense mesh: every step-th vertex of each part (all parts kept, each evenly
        # sampled). A copied part that does not move as in its source is off at most of its
        # vertices, not at a lone one, so the sample finds it; the error is float noise
        # otherwise.
        step = -(-n_ok // MAX_VERTICES)
        idx = np.nonzero(ok)[0]
        sample = np.zeros(len(ok), dtype=bool)
        for top_k in np.unique(first[idx]):
            sample[idx[first[idx] == top_k][::step]] = True
        ok = sample
    times = clip.tracks[0].times if clip.tracks else np.array([0.0])
    t = times[:: max(1, len(times) // samples)]
    A = poses(model, clip, t, vertices=vertices[ok], batched=True)
    B = poses(src, src_clip, t, vertices=source_vertices[ok], batched=True)
    Go = global_transforms(model.skeleton, *local_poses(model.skeleton, clip, t))
    Gs = global_transforms(src.skeleton, *local_poses(src.skeleton, src_clip, t))
    k = first[ok]
    err = 0.0
    for top_k in np.unique(k):                             # each part in its top joint's frame
        sel = k == top_k
        j = source_joint[top_k]
        to_o = model.skeleton.bind_matrices[top_k] @ invert_affine(Go[:, top_k])       # (N, 4, 4)
        to_s = src.skeleton.bind_matrices[j] @ invert_affine(Gs[:, j])
        a = A[:, sel] @ to_o[:, :3, :3].transpose(0, 2, 1) + to_o[:, None, :3, 3]
        b = B[:, sel] @ to_s[:, :3, :3].transpose(0, 2, 1) + to_s[:, None, :3, 3]
        err = max(err, float(np.linalg.norm(a - b, axis=2).max()))
    return err / diagonal


def jitter_ratio(plan, model: Model, clip: Clip, driven: np.ndarray, diagonal: float, cache: dict,
                 posed: dict | None = None) -> float:
    """Mean second difference (30 fps, over the diagonal) of the global positions of the
    joints completed from other models (not ``driven`` (K,)), in the output clip, over the
    same for those joints in all frames of their own models' clips (``cache`` keeps those
    between clips)."""
    others = np.nonzero(~driven)[0]
    if not len(others) or not clip.tracks:
        return 1.0
    times = clip.tracks[0].times
    P = _posed(model.skeleton, clip, times, posed)[3][:, others][:, :, :3, 3]   # (frames, joints, 3)
    out = np.linalg.norm(np.diff(P, n=2, axis=0), axis=2).mean() / diagonal if len(times) > 2 else 0.0
    vals = []
    index = {m: {n: j for j, n in enumerate(plan.models[m].skeleton.names)} for m in plan.models}
    for k in others:
        for o in plan.origins[k]:
            if o.model not in cache:
                # (clips, joints): each joint's mean second difference in each of its model's clips.
                m = plan.models[o.model]
                acc = []
                for c in m.clips:
                    tt = frame_times(c)
                    if len(tt) >= 3:
                        G = global_transforms(m.skeleton, *local_poses(m.skeleton, c, tt))[:, :, :3, 3]
                        acc.append(np.linalg.norm(np.diff(G, n=2, axis=0), axis=2).mean(axis=0))
                cache[o.model] = np.array(acc).reshape(len(acc), m.skeleton.n_joints)
            vals.append(cache[o.model][:, index[o.model][o.joint]] / diagonal)
    vals = np.concatenate(vals) if vals else []
    ref = float(np.mean(vals)) if len(vals) else 0.0
    if ref <= 1e-12:
        return 1.0 if out <= 1e-12 else float("inf")
    return float(out / ref)


def stretch_edges(model: Model, keys: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray, object]:
    """The edges :func:`mesh_stretch` measures, found once per model: the mesh's edges after
    welding, zero-length ones left out, and on a dense mesh every k-th of them (in vertex
    order, so spread over the whole mesh; a 99.5th percentile over 65k edges is as good an
    estimate as over all). Returns the (k,) vertices they use, the (E, 2) edges in those
    vertices' positions, their (E,) rest lengths and the vertices' (k, J) sparse weights
    (posed at every clip: built once)."""
    from ..geometry.edges import edge_counts, weld_by_position
    p = model.mesh.positions
    e = edge_counts(weld_by_position(p)[model.mesh.triangles])[0]
    rest = np.linalg.norm(p[e[:, 0]] - p[e[:, 1]], axis=1)
    keep = rest > 1e-9 * max(rest.max(initial=0.0), 1e-300)
    e, rest = e[keep], rest[keep]
    if len(e) > MAX_EDGES:
        step = -(-len(e) // MAX_EDGES)
        e, rest = e[::step], rest[::step]
    verts, local = np.unique(e, return_inverse=True)
    return verts, local.reshape(-1, 2), rest, weight_matrix(Skin(model.skin.joints[verts], model.skin.weights[verts]),
                                                            model.skeleton.n_joints)


def mesh_stretch(model: Model, clip: Clip, samples: int = 8, edges=None) -> float:
    """How far a clip stretches the skin (issue 15: boots turned into stilts): over
    ``samples`` sampled times, the 99.5th percentile of the edge lengths posed over their
    rest lengths, the largest of the frames. A clip that only moves its joints rigidly
    scores about 1. ``edges``: :func:`stretch_edges` of the model, when already known."""
    verts, local, rest, W = stretch_edges(model) if edges is None else edges
    if not len(rest) or not clip.tracks:
        return 1.0
    t0, t1 = clip.start, clip.end
    P = poses(model, clip, np.linspace(t0, t1, samples) if t1 > t0 else [t0], vertices=verts, batched=True, W=W)
    ratio = np.linalg.norm(P[:, local[:, 0]] - P[:, local[:, 1]], axis=2) / rest
    return float(np.percentile(ratio, 99.5, axis=1).max())


def clip_stretches(model: Model, keys: np.ndarray | None = None) -> dict[str, float]:
    """{clip name: :func:`mesh_stretch`} of every clip of a model, its edges found once
    (``keys`` as for :func:`stretch_edges`)."""
    if not model.clips:
        return {}
    edges = stretch_edges(model, keys)
    return {c.name: mesh_stretch(model, c, edges=edges) for c in model.clips}


def frozen_fraction(model: Model, clip: Clip, joints: np.ndarray, tol_deg: float = 0.05,
                    posed: dict | None = None) -> float:
    """Share of a clip's frames (after the first) in which none of ``joints`` (k,) turns
    by more than ``tol_deg`` degrees or moves by more than 1e-4 of the rest skeleton's size
    from the frame before: a part held still (issue 15's statue rider)."""
    if not len(joints) or not clip.tracks:
        return 0.0
    times = clip.tracks[0].times
    if len(times) < 2:
        return 0.0
    T, R, _, _ = _posed(model.skeleton, clip, times, posed)
    dot = np.abs(np.sum(R[1:, joints] * R[:-1, joints], axis=-1)).clip(0, 1)
    turn = np.degrees(2 * np.arccos(dot)).max(axis=1)
    size = max(float(np.abs(model.skeleton.translations).max()), 1e-12)
    move = np.linalg.norm(T[1:, joints] - T[:-1, joints], axis=-1).max(axis=1) / size
    return float(((turn <= tol_deg) & (move <= 1e-4)).mean())


def source_frozen_fraction(plan, joints: np.ndarray, cache: dict) -> float:
    """:func:`frozen_fraction` of the completed ``joints`` (K,) output joints over their
    source: the same joints in every clip of the model they come from (the share of all
    those frames, each clip's weighted by its length), the most frozen model where a part
    comes from several. A completed part is expected to be about as still as its source
    (issue 15: frozen_fraction <= source_frozen_fraction + 0.1); ``cache`` keeps each
    model's figure by joint set between clips."""
    by_model: dict[str, list[int]] = {}
    index = {m: {n: j for j, n in enumerate(plan.models[m].skeleton.names)} for m in plan.models}
    for k in joints:
        o = next((x for x in plan.origins[k] if x.model == plan.drivers[k]), plan.origins[k][0])
        by_model.setdefault(o.model, []).append(index[o.model][o.joint])
    out = 0.0
    for name, js in sorted(by_model.items()):
        key = (name, tuple(sorted(js)))
        if key not in cache:
            m = plan.models[name]
            frames = [(len(c.tracks[0].times) - 1 if c.tracks else 0, c) for c in m.clips]
            total = sum(n for n, _ in frames)
            cache[key] = (sum(n * frozen_fraction(m, c, np.array(sorted(js))) for n, c in frames if n > 0) / total
                          if total else 1.0)
        out = max(out, cache[key])
    return float(out)


# --- part-frame motion (contract 3: local_jitter_ratio, angular_jitter_ratio, activity_ratio) ---

def rotation_steps(R: np.ndarray) -> np.ndarray:
    """(F-1, n, 3) rotation vectors (radians) from each frame's local rotations R (F, n, 4) to
    the next's, in the joint's own frame (a constant change of frame keeps their lengths and
    the lengths of their differences)."""
    q = quat_mul(quat_conj(R[:-1]), R[1:])
    q = np.where(q[..., 3:] < 0, -q, q)
    v = q[..., :3]
    s = np.linalg.norm(v, axis=-1, keepdims=True)
    angle = 2 * np.arctan2(s, q[..., 3:])
    return np.where(s > 1e-12, v / np.maximum(s, 1e-300) * angle, 2 * v)


def _rigid(G: np.ndarray) -> np.ndarray:
    """(..., 4, 4) the rigid part (scale taken out per axis) of affine transforms."""
    out = G.copy()
    out[..., :3, :3] = G[..., :3, :3] / np.linalg.norm(G[..., :3, :3], axis=-2, keepdims=True)
    return out


def _motion(skeleton, clip: Clip | None, times, joints: np.ndarray, tops: np.ndarray,
            posed: dict | None = None) -> tuple[float, float, float]:
    """(mean second difference of positions in the rigid frame of each joint's top, mean
    angular acceleration in degrees / frame², mean angular speed in degrees / frame) of
    ``joints`` (n,) of a skeleton over a clip sampled at ``times`` (30 fps); NaN where the clip
    is too short. Positions are in the skeleton's units."""
    if len(times) < 3 or not len(joints):
        return float("nan"), float("nan"), float("nan")
    _, R, _, G = _posed(skeleton, clip, times, posed)
    # Each part has one top: invert its frames once, not once per joint.
    uniq, which = np.unique(tops, return_inverse=True)
    inv_top = invert_affine(_rigid(G[:, uniq]))                          # (F, u, 4, 4)
    pos = np.einsum("fnij,fnj->fni", inv_top[:, which], G[:, joints][..., 3])[..., :3]
    jitter = float(np.linalg.norm(np.diff(pos, n=2, axis=0), axis=2).mean())
    w = rotation_steps(R[:, joints])
    speed = float(np.degrees(np.linalg.norm(w, axis=-1)).mean())
    accel = float(np.degrees(np.linalg.norm(np.diff(w, axis=0), axis=-1)).mean())
    return jitter, accel, speed


def _source_motion(plan, joints: np.ndarray, tops: np.ndarray, cache: dict) -> tuple[float, float, float]:
    """:func:`_motion` of output ``joints`` (n,) (with their ``tops``) over their source: the
    same joints, in the frames of their tops' joints of the same model, over every frame of
    that model's clips (means weighted by frames); positions in the output's units (the plan's
    models are the prepared inputs). Each model's part is one entry of ``cache``."""
    by_model: dict[str, list[tuple[int, int]]] = {}
    index = {m: {n: j for j, n in enumerate(plan.models[m].skeleton.names)} for m in plan.models}
    for k, top in zip(joints, tops):
        o = next((x for x in plan.origins[k] if x.model == plan.drivers[k]), plan.origins[k][0])
        t = next((x for x in plan.origins[top] if x.model == o.model), None)
        by_model.setdefault(o.model, []).append((index[o.model][o.joint], index[o.model][t.joint] if t else -1))
    sums, weights = np.zeros(3), np.zeros(3)
    for name, pairs in sorted(by_model.items()):
        key = ("motion", name, tuple(sorted(pairs)))
        if key not in cache:
            m = plan.models[name]
            js = np.array([j for j, _ in pairs])
            # A top outside the model (no origin there): its joint's own root frame.
            ts = np.array([t if t >= 0 else j for j, t in pairs])
            per = []
            for c in m.clips:
                times = frame_times(c)
                f = _motion(m.skeleton, c, times, js, ts)
                if not np.isnan(f[0]):
                    per.append((len(times), f))
            cache[key] = per
        for n, f in cache[key]:
            sums += n * len(pairs) * np.array(f)
            weights += n * len(pairs)
    return tuple(float(s / w) if w else float("nan") for s, w in zip(sums, weights))


def part_motion(plan, model: Model, clip: Clip, driven: np.ndarray, diagonal: float, cache: dict,
                posed: dict | None = None) -> dict:
    """Contract 3's part-frame figures of one output clip, for the joints completed from other
    models (not ``driven`` (K,)): ``local_jitter_ratio`` (positions in the rigid frame of the
    part's top joint), ``angular_jitter_ratio`` (angular acceleration of the local rotations),
    ``activity_ratio`` (mean angular speed), each output over source; and
    ``driver_activity``: the driven joints' mean angular speed in this clip over its median
    over their model's clips (above 1: the driver is more active than usual, so the
    completed part should move too). ``cache`` keeps the source figures between clips."""
    completed = np.nonzero(~driven)[0]
    out = {"local_jitter_ratio": 1.0, "angular_jitter_ratio": 1.0, "activity_ratio": 1.0, "driver_activity": 1.0}
    if not len(completed) or not clip.tracks:
        return out
    tops = part_tops(model.skeleton.parents, ~driven, plan.drivers)[completed]
    times = clip.tracks[0].times
    o = _motion(model.skeleton, clip, times, completed, tops, posed)
    s = _source_motion(plan, completed, tops, cache)

    def ratio(a, b, floor):
        # Motion under ``floor`` is rounding, not motion: a part rigid in its source (a head
        # on its neck) must not read infinitely jittery for 1e-9 of float noise.
        if np.isnan(a) or np.isnan(b):
            return 1.0
        if max(a, b) <= floor:
            return 1.0
        return float(a / max(b, floor))

    out["local_jitter_ratio"] = ratio(o[0], s[0], STILL_POSITION * diagonal)
    out["angular_jitter_ratio"] = ratio(o[1], s[1], STILL_ANGLE)
    out["activity_ratio"] = ratio(o[2], s[2], STILL_ANGLE)
    # The driver: this clip's driven joints against their model's other clips.
    drv = np.nonzero(driven)[0]
    if len(drv) and len(times) >= 3:
        name = clip.name.split(".", 1)[0]
        m = plan.models[name]
        index = {n: j for j, n in enumerate(m.skeleton.names)}
        js = np.array([index[next(x for x in plan.origins[k] if x.model == name).joint] for k in drv
                       if any(x.model == name for x in plan.origins[k])])
        key = ("driver", name, tuple(js.tolist()))
        if key not in cache:
            cache[key] = [float(np.degrees(np.linalg.norm(rotation_steps(local_poses(m.skeleton, c, t)[1][:, js]),
                                                          axis=-1)).mean()) if len(t) >= 3 else float("nan")
                          for c in m.clips for t in [frame_times(c)]]
        speeds = [v for v in cache[key] if not np.isnan(v)]
        here = float(np.degrees(np.linalg.norm(rotation_steps(_posed(model.skeleton, clip, times, posed)[1][:, drv]),
                                               axis=-1)).mean())
        # Rounded: the driver's own joints are exact copies of its source, so a clip that is
        # its model's median one reads 1 up to the last bit (1.0000000000000002 counted as
        # "more active than its median" for the real centaur's fox.Run).
        out["driver_activity"] = round(ratio(here, float(np.median(speeds)) if speeds else float("nan"), STILL_ANGLE), 9)
    return out


# --- feet (contract 3: foot_slide, foot_below_ground; issue 16) --------------------------------

CONTACT = 0.01            # in contact: within this share of the diagonal of the foot's lowest height


def _foot_motion(skeleton, clip: Clip, times, foot: np.ndarray, diagonal: float,
                 posed: dict | None = None) -> tuple[float, float]:
    """(mean horizontal speed of the feet relative to the root in contact frames, diag / s;
    the lowest foot height reached) over a clip sampled at ``times``."""
    if not len(foot) or len(times) < 3:
        return 0.0, float("inf")
    G = _posed(skeleton, clip, times, posed)[3]
    P = G[:, foot][:, :, :3, 3]
    root = G[:, int(np.nonzero(skeleton.parents < 0)[0][0]), :3, 3]
    h = P[..., 1]
    dt = np.diff(times)[:, None]
    speed = np.linalg.norm(np.diff(P, axis=0), axis=2) / dt
    rel = P - root[:, None]
    slide = np.linalg.norm(np.diff(rel[..., [0, 2]], axis=0), axis=2) / dt
    contact = (h[1:] <= h.min(axis=0) + CONTACT * diagonal) & (speed <= np.median(speed, axis=0))
    return (float(slide[contact].mean()) / diagonal if contact.any() else 0.0), float(h.min())


def foot_figures(plan, model: Model, clip: Clip, driven: np.ndarray, diagonal: float, cache: dict,
                 posed: dict | None = None) -> dict:
    """Contract 3's ``foot_slide`` (the completed feet's slide in contact over the driver's own
    feet's in its source clip, diag / s; 0 without completed feet), ``driver_foot_speed`` (that
    figure of the driver's own feet, the speed its body moves over the ground) and ``foot_below_ground``
    (how far, over the diagonal, the lowest completed foot goes below the lowest rest height
    of the completed feet; 0 when it does not)."""
    completed = np.nonzero(~driven)[0]
    mine = completed_feet(plan, completed, cache)
    if not len(mine) or not clip.tracks:
        return {"foot_slide": 0.0, "foot_below_ground": 0.0, "driver_foot_speed": 0.0}
    times = clip.tracks[0].times
    slide, low = _foot_motion(model.skeleton, clip, times, mine, diagonal, posed)
    rest = global_transforms(model.skeleton, *local_poses(model.skeleton, None, [0.0]))[0, mine, 1, 3].min()
    name, clip_name = clip.name.split(".", 1)
    key = ("feet", name, clip_name)
    if key not in cache:
        src = plan.models[name]
        c = src.clip(clip_name)
        own = feet(src.skeleton, np.arange(src.skeleton.n_joints), src.clips)
        cache[key] = _foot_motion(src.skeleton, c, frame_times(c), own, diagonal)[0] if len(own) else 0.0
    return {"foot_slide": slide - cache[key], "foot_below_ground": max(0.0, float(rest - low)) / diagonal,
            "driver_foot_speed": cache[key]}
