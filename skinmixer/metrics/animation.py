"""The report's per-clip figures (contract 3): far-field error and jitter ratio."""

from __future__ import annotations

import numpy as np

from ..animation import frame_times
from ..model import Clip, Model
from ..skinning import global_transforms, local_poses, poses
from ..transforms import invert_affine


def part_tops(parents: np.ndarray, driven: np.ndarray) -> np.ndarray:
    """(K,) the top of each driven joint's part: the highest ancestor reached through driven
    joints only (the fused joint, or the root); -1 for joints not driven."""
    top = -np.ones(len(parents), dtype=np.int64)
    for k in range(len(parents)):            # parents precede their children
        if driven[k]:
            p = parents[k]
            top[k] = top[p] if p >= 0 and driven[p] else k
    return top


MAX_VERTICES = 20_000     # far-field check: more vertices than this are sampled, per part
MAX_EDGES = 65_536        # mesh stretch: more edges than this are sampled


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
    A = poses(model, clip, t, vertices=vertices[ok])
    B = poses(src, src_clip, t, vertices=source_vertices[ok])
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


def jitter_ratio(plan, model: Model, clip: Clip, driven: np.ndarray, diagonal: float, cache: dict) -> float:
    """Mean second difference (30 fps, over the diagonal) of the global positions of the
    joints completed from other models (not ``driven`` (K,)), in the output clip, over the
    same for those joints in all frames of their own models' clips (``cache`` keeps those
    between clips)."""
    others = np.nonzero(~driven)[0]
    if not len(others) or not clip.tracks:
        return 1.0
    times = clip.tracks[0].times
    T, R, S = local_poses(model.skeleton, clip, times)
    P = global_transforms(model.skeleton, T, R, S)[:, others][:, :, :3, 3]   # (frames, joints, 3)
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


def stretch_edges(model: Model) -> np.ndarray:
    """(E, 2) the mesh's edges after welding, zero-length ones left out (for :func:`mesh_stretch`)."""
    from ..geometry.edges import edge_counts, weld_by_position
    e = edge_counts(weld_by_position(model.mesh.positions)[model.mesh.triangles])[0]
    rest = np.linalg.norm(model.mesh.positions[e[:, 0]] - model.mesh.positions[e[:, 1]], axis=1)
    return e[rest > 1e-9 * max(rest.max(initial=0.0), 1e-300)]


def mesh_stretch(model: Model, clip: Clip, samples: int = 8, edges: np.ndarray | None = None) -> float:
    """How far a clip stretches the skin (issue 15: boots turned into stilts): over
    ``samples`` sampled times, the 99.5th percentile of the edge lengths posed over their
    rest lengths, the largest of the frames. A clip that only moves its joints rigidly
    scores about 1. ``edges``: :func:`stretch_edges` of the model, when already known."""
    e = stretch_edges(model) if edges is None else edges
    if not len(e) or not clip.tracks:
        return 1.0
    if len(e) > MAX_EDGES:
        # A dense mesh: every step-th edge (in vertex order, so spread over the whole
        # mesh); a 99.5th percentile over 65k edges is as good an estimate as over all.
        e = e[::-(-len(e) // MAX_EDGES)]
    verts, local = np.unique(e, return_inverse=True)
    local = local.reshape(-1, 2)
    rest = np.linalg.norm(model.mesh.positions[e[:, 0]] - model.mesh.positions[e[:, 1]], axis=1)
    t0, t1 = clip.start, clip.end
    P = poses(model, clip, np.linspace(t0, t1, samples) if t1 > t0 else [t0], vertices=verts)
    ratio = np.linalg.norm(P[:, local[:, 0]] - P[:, local[:, 1]], axis=2) / rest
    return float(np.percentile(ratio, 99.5, axis=1).max())


def frozen_fraction(model: Model, clip: Clip, joints: np.ndarray, tol_deg: float = 0.05) -> float:
    """Share of a clip's frames (after the first) in which none of ``joints`` (k,) turns
    by more than ``tol_deg`` degrees or moves by more than 1e-4 of the rest skeleton's size
    from the frame before: a part held still (issue 15's statue rider)."""
    if not len(joints) or not clip.tracks:
        return 0.0
    times = clip.tracks[0].times
    if len(times) < 2:
        return 0.0
    T, R, _ = local_poses(model.skeleton, clip, times)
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
