"""Clearance: output clips whose parts pass through each other get a small turn at a fused
joint (issue 16; the second open limit of the paper, section 10.1).

A completed part plays frames chosen for their pose, and a driver's own limb can swing
through the part it now stands on (the centaur's hand sinks into the fox's back on the
backswing of mannequiny's run). Frames where one part's area newly inside another (as
:mod:`.metrics.intersection` measures it) exceeds ``SHARE`` are gathered into runs. Each
run gets one extra rotation of a fused joint (the seam between the two parts, so each
part keeps its own motion exactly in its top joint's frame, and the far field holds),
blended in and out over ``RAMP`` frames, no larger than the recipe's
``completion.clearance`` degrees. It turns about a horizontal world axis; the axis and the
smallest angle that clear the run are found by trying a few.
"""

from __future__ import annotations

import numpy as np

from .metrics.intersection import frame_shares, intersection_parts, sampled_times
from .model import Clip, Model, Track
from .planting import segments
from .skinning import global_transforms, local_poses
from .transforms import matrix_to_quat, quat_conj, quat_mul, quat_normalize

SHARE = 0.01    # a frame needs clearing where a part has more than this share of its area inside another
RAMP = 6        # frames over which a correction is blended in and out
AXES = np.array([[1.0, 0, 0], [-1.0, 0, 0], [0, 0, 1.0], [0, 0, -1.0]])   # horizontal turns tried


def clear_intersections(model: Model, face_model: np.ndarray, fused: dict[int, str], bound_deg: float) -> dict[str, float]:
    """Turn fused joints of ``model``'s clips, in place, where parts intersect.

    Parameters
    ----------
    face_model : (F,) input model of each output face (-1 on the junction)
    fused : {joint where two inputs meet: the model whose part hangs below it}; a clip turns
        only the fused joints under which its own model's part hangs: that part then moves
        rigidly in its top joint's frame (the far field holds), and the other model's
        vertices weighted to the joint, driven exactly in their own clips, are not touched
    bound_deg : the largest correction (0: none)

    Returns
    -------
    {clip name: the largest correction applied, degrees} for the clips that needed one.
    """
    parts = intersection_parts(model, face_model) if bound_deg > 0 and len(fused) else None
    out: dict[str, float] = {}
    if parts is None:
        return out
    for clip in model.clips:
        mine = np.array([k for k, m in sorted(fused.items()) if m == clip.name.split(".", 1)[0]], dtype=np.int64)
        if not len(mine) or not clip.tracks or frame_shares(model, clip, parts, sampled_times(clip)).max() <= SHARE:
            continue
        times = clip.tracks[0].times
        if any(len(tr.times) != len(times) or tr.interpolation == "CUBICSPLINE" for tr in clip.tracks):
            continue
        shares = frame_shares(model, clip, parts, times)
        worst = 0.0
        for a, b in _runs(shares > SHARE):
            angle = _clear_run(model, clip, parts, mine, times, a, b, np.radians(bound_deg))
            worst = max(worst, angle)
        if worst > 0:
            out[clip.name] = round(float(np.degrees(worst)), 4)
    return out


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """Inclusive runs of True, those closer than 2 RAMP frames merged."""
    merged: list[tuple[int, int]] = []
    for a, b in segments(mask):
        if merged and a - merged[-1][1] <= 2 * RAMP:
            merged[-1] = (merged[-1][0], b)
        else:
            merged.append((a, b))
    return merged


def _weights(T: int, a: int, b: int) -> np.ndarray:
    """(T,) 1 over [a, b], ramping to 0 over RAMP frames each side."""
    t = np.arange(T)
    w = np.ones(T)
    w[t < a] = np.clip(1 - (a - t[t < a]) / (RAMP + 1), 0, 1)
    w[t > b] = np.clip(1 - (t[t > b] - b) / (RAMP + 1), 0, 1)
    return w


def _turned(model: Model, clip: Clip, joint: int, axis: np.ndarray, angle: float, w: np.ndarray) -> Clip:
    """A copy of ``clip`` whose ``joint`` also turns by ``angle`` x ``w`` (T,) about the world
    ``axis``, about its own position (its local rotation composed in its parent's frame)."""
    sk = model.skeleton
    times = clip.tracks[0].times
    G = global_transforms(sk, *local_poses(sk, clip, times))
    p = sk.parents[joint]
    if p >= 0:
        a = G[:, p, :3, :3]
        qp = matrix_to_quat(a / np.linalg.norm(a, axis=-2, keepdims=True))
    else:
        qp = np.tile([0.0, 0, 0, 1], (len(times), 1))
    half = 0.5 * angle * w
    turn = np.concatenate([np.sin(half)[:, None] * axis, np.cos(half)[:, None]], axis=1)
    tracks = []
    found = False
    for tr in clip.tracks:
        if tr.joint == joint and tr.path == "rotation":
            found = True
            r = quat_mul(quat_conj(qp), quat_mul(turn, quat_mul(qp, tr.values)))
            tr = Track(joint, "rotation", tr.times, quat_normalize(r), tr.interpolation)
        tracks.append(tr)
    if not found:
        rest = np.tile(sk.rotations[joint], (len(times), 1))
        tracks.append(Track(joint, "rotation", times.copy(), quat_normalize(quat_mul(quat_conj(qp),
                                                                                  quat_mul(turn, quat_mul(qp, rest))))))
    return Clip(clip.name, tracks, clip.morph_tracks)


def _clear_run(model, clip, parts, fused, times, a, b, bound) -> float:
    """Clear frames [a, b] of ``clip`` in place; returns the largest angle used (radians, 0
    when no turn helps). The joint and axis are those that clear most at the bound; then each
    frame takes the smallest of a few angles that clears it, the curve widened by 2 frames,
    ramped over ``RAMP`` frames and smoothed."""
    T = len(times)
    lo, hi = max(0, a - RAMP), min(T - 1, b + RAMP)
    window = np.arange(lo, hi + 1)
    core = np.arange(a - lo, b - lo + 1)
    w = _weights(T, a, b)

    def shares(c: Clip) -> np.ndarray:
        return frame_shares(model, c, parts, times[window])

    base = shares(clip)[core].max()
    best = (base, None)
    for joint in fused:
        for axis in AXES:
            s = shares(_turned(model, clip, int(joint), axis, bound, w))[core].max()
            if s < best[0] - 1e-9:
                best = (s, (int(joint), axis))
    if best[1] is None:
        return 0.0
    joint, axis = best[1]
    fracs = np.array([0.25, 0.5, 0.75, 1.0])
    per = np.stack([shares(_turned(model, clip, joint, axis, f * bound, w))[core] for f in fracs])   # (4, n)
    ok = per <= SHARE
    need = np.where(ok.any(axis=0), fracs[np.argmax(ok, axis=0)], fracs[np.argmin(per, axis=0)])
    need[shares(clip)[core] <= SHARE] = 0.0
    curve = np.zeros(T)
    curve[a:b + 1] = need
    curve = np.array([curve[max(0, t - 2):t + 3].max() for t in range(T)])     # a little early, a little late
    curve = np.maximum.reduce([curve[t] * _weights(T, t, t) for t in range(a, b + 1)])   # ramped in and out
    for _ in range(2):
        curve[1:-1] = 0.25 * curve[:-2] + 0.5 * curve[1:-1] + 0.25 * curve[2:]
    turned = _turned(model, clip, joint, axis, bound, curve)
    if shares(turned)[core].max() >= base:
        return 0.0
    clip.tracks[:] = turned.tracks
    return float(curve.max() * bound)
