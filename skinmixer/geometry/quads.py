"""Pairing triangles into quads (paper section 6.1: a quad-dominant junction)."""

from __future__ import annotations

import numpy as np

from .edges import edge_faces
from .vec3 import cross3, norm3


def pair_quads(V: np.ndarray, F: np.ndarray, max_corner_deviation: float = 60.0) -> list[tuple[int, int]]:
    """Pairs of triangles (sharing an edge) that make good quads, best first.

    A pair is accepted when every corner of the quad lies within ``max_corner_deviation``
    degrees of 90 and the quad is convex; each triangle is in at most one pair.
    """
    ef = edge_faces(F)
    cand = []
    for (a, b), fs in ef.items():
        if len(fs) != 2:
            continue
        t0, t1 = F[fs[0]].tolist(), F[fs[1]].tolist()
        c = [v for v in t0 if v not in (a, b)][0]
        d = [v for v in t1 if v not in (a, b)][0]
        k = t0.index(c)
        quad = [c, t0[(k + 1) % 3], d, t0[(k + 2) % 3]]   # c, u, d, w around
        P = V[quad]
        dev = 0.0
        convex = True
        nrm = None
        for i in range(4):
            p0, p1, p2 = P[i - 1], P[i], P[(i + 1) % 4]
            u, w = p0 - p1, p2 - p1
            cosang = u @ w / max(norm3(u) * norm3(w), 1e-30)
            dev = max(dev, abs(np.degrees(np.arccos(np.clip(cosang, -1, 1))) - 90))
            cr = cross3(w, u)
            if nrm is None:
                nrm = cr
            elif cr @ nrm <= 0:
                convex = False
        if convex and dev <= max_corner_deviation:
            cand.append((dev, fs[0], fs[1]))
    cand.sort()
    used = np.zeros(len(F), dtype=bool)
    pairs = []
    for _, f0, f1 in cand:
        if used[f0] or used[f1]:
            continue
        used[f0] = used[f1] = True
        pairs.append((f0, f1))
    return pairs
