"""Closing the gap between two loops: a least-area triangle strip, or a fan cap.

The strip is chosen by dynamic programming over the two loops' vertices, so it always
closes (see shared/reference/junction-notes.md): the seam of the junction never has a hole.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree


def _areas(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Areas of triangles (a, b, c), broadcasting over leading axes."""
    return 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=-1)


def loft(L: np.ndarray, C: np.ndarray, PL: np.ndarray, PC: np.ndarray) -> np.ndarray:
    """Triangle strip between two closed loops of opposite direction, least total area.

    Parameters
    ----------
    L, C : (n,), (m,) vertex ids, each in its own surface's winding order
    PL, PC : (n, 3), (m, 3) their positions

    Returns
    -------
    (n + m, 3) triangles using each L and C edge once, reversed, so that the strip is
    oriented consistently with both surfaces.
    """
    n, m = len(L), len(C)
    j0 = int(cKDTree(PC).query(PL[0])[1])
    cw = np.array([(j0 - k) % m for k in range(m + 1)])          # C walked backwards
    # Every step's triangle area, computed at once: advancing on L (i-1 -> i) at C's k, or
    # on C (k-1 -> k) at L's i.
    Li = PL[np.arange(n + 1) % n]
    step_l = np.full((n + 1, m + 1), np.inf)
    step_l[1:] = _areas(Li[1:, None], PL[np.arange(n)][:, None], PC[cw][None, :])
    step_c = np.full((n + 1, m + 1), np.inf)
    step_c[:, 1:] = _areas(PC[cw[:-1]][None, :], PC[cw[1:]][None, :], Li[:, None])
    INF = np.inf
    cl = [[INF] * (m + 1) for _ in range(n + 1)]       # least area so far (plain lists: fast loop)
    move = [[0] * (m + 1) for _ in range(n + 1)]
    cl[0][0] = 0.0
    sl, sc = step_l.tolist(), step_c.tolist()
    for i in range(n + 1):
        row, prev = cl[i], cl[i - 1] if i else None
        for k in range(m + 1):
            # (0, m) and (n, 0) are (0, 0) again - the loops' first vertices - so a path
            # through them would use the strip's seam edge four times (a non-manifold edge).
            if (i == 0 and k in (0, m)) or (i == n and k == 0):
                continue
            best, mv = INF, 0
            if i > 0 and prev[k] < INF:
                c = prev[k] + sl[i][k]
                if c < best:
                    best, mv = c, 1
            if k > 0 and row[k - 1] < INF:
                c = row[k - 1] + sc[i][k]
                if c < best:
                    best, mv = c, 2
            row[k] = best
            move[i][k] = mv
    tris = []
    i, k = n, m
    while i > 0 or k > 0:
        if move[i][k] == 1:
            tris.append([L[i % n], L[i - 1], C[cw[k]]])
            i -= 1
        else:
            tris.append([C[cw[k - 1]], C[cw[k]], L[i % n]])
            k -= 1
    return np.array(tris[::-1], dtype=np.int64)


def fan(loop: np.ndarray, centre_id: int) -> np.ndarray:
    """Cap a border loop (in its surface's winding order) with triangles around one new vertex."""
    return np.stack([np.roll(loop, -1), loop, np.full(len(loop), centre_id)], axis=1)
