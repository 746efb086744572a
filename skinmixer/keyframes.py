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
    return sample_tracks([track], times)[:, 0]


def sample_tracks(tracks: list, times) -> np.ndarray:
    """Values of several tracks that share their key times, interpolation and path, at once.

    Parameters
    ----------
    tracks : list of n Track or MorphTrack with equal ``times``, ``interpolation`` and
        (for Track) ``path``; values (K, C) or (K, 3, C) for CUBICSPLINE
    times : (N,) float

    Returns
    -------
    (N, n, C) float64, as :func:`sample_track` for each track. One pass for all the joints
    that a clip keys alike (a clip of a 3,000-joint rig samples in a few calls, not 3,000).
    """
    t = np.atleast_1d(np.asarray(times, dtype=np.float64))
    first = tracks[0]
    key = first.times
    rotation = getattr(first, "path", None) == "rotation"
    cubic = first.interpolation == "CUBICSPLINE"
    values = np.stack([tr.values for tr in tracks], axis=-2)      # (K, n, C) or (K, 3, n, C)
    vals = values[:, 1] if cubic else values
    if key.size == 1:
        return np.repeat(vals[:1], t.size, axis=0).astype(np.float64)
    tc = np.clip(t, key[0], key[-1])
    i = np.clip(np.searchsorted(key, tc, side="right") - 1, 0, key.size - 2)
    dt = key[i + 1] - key[i]
    u = (tc - key[i]) / dt
    if first.interpolation == "STEP":
        out = vals[np.where(tc >= key[-1], key.size - 1, i)]
    elif cubic:
        s = u[:, None, None]
        s2, s3 = s ** 2, s ** 3
        p0, p1 = vals[i], vals[i + 1]
        m0 = values[i, 2] * dt[:, None, None]
        m1 = values[i + 1, 0] * dt[:, None, None]
        out = ((2 * s3 - 3 * s2 + 1) * p0 + (s3 - 2 * s2 + s) * m0
               + (-2 * s3 + 3 * s2) * p1 + (s3 - s2) * m1)
        if rotation:
            out = quat_normalize(out)
    elif rotation:
        out = slerp(vals[i], vals[i + 1], u[:, None])
    else:
        out = vals[i] + (vals[i + 1] - vals[i]) * u[:, None, None]
    return np.asarray(out, dtype=np.float64)
