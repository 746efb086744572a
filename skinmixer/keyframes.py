"""Keyframe interpolation of clip tracks, as glTF defines it (STEP, LINEAR, CUBICSPLINE).

A core module: the glTF writer (merging morph-weight tracks) and the skinning stage both
sample tracks, and the file-format layer must not depend on the evaluation layer.
"""

from __future__ import annotations

import numpy as np

from .model import MorphTrack, Track
from .transforms import quat_normalize, slerp


def sample_track(track: Track | MorphTrack, times) -> np.ndarray:
    """Values of a track at ``times``.

    Parameters
    ----------
    track : Track or MorphTrack
    times : (N,) float

    Returns
    -------
    (N, C) float64. Outside the keyed range the first / last value holds (glTF clamps).
    Rotations are slerped (LINEAR) and renormalized (CUBICSPLINE).
    """
    t = np.atleast_1d(np.asarray(times, dtype=np.float64))
    key = track.times
    rotation = getattr(track, "path", None) == "rotation"
    cubic = track.interpolation == "CUBICSPLINE"
    vals = track.values[:, 1] if cubic else track.values
    if key.size == 1:
        return np.repeat(vals[:1], t.size, axis=0).astype(np.float64)
    tc = np.clip(t, key[0], key[-1])
    i = np.clip(np.searchsorted(key, tc, side="right") - 1, 0, key.size - 2)
    dt = key[i + 1] - key[i]
    u = (tc - key[i]) / dt
    if track.interpolation == "STEP":
        out = vals[np.where(tc >= key[-1], key.size - 1, i)]
    elif cubic:
        s, s2, s3 = u[:, None], u[:, None] ** 2, u[:, None] ** 3
        p0, p1 = vals[i], vals[i + 1]
        m0 = track.values[i, 2] * dt[:, None]
        m1 = track.values[i + 1, 0] * dt[:, None]
        out = ((2 * s3 - 3 * s2 + 1) * p0 + (s3 - 2 * s2 + s) * m0
               + (-2 * s3 + 3 * s2) * p1 + (s3 - s2) * m1)
        if rotation:
            out = quat_normalize(out)
    elif rotation:
        out = slerp(vals[i], vals[i + 1], u)
    else:
        out = vals[i] + (vals[i + 1] - vals[i]) * u[:, None]
    return np.asarray(out, dtype=np.float64)
