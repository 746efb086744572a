"""Axis-aligned boxes of the vertices faces use, and the faces that reach a box (issue 17:
per-vertex tests, not an (F, 3, 3) gather of every corner of a dense mesh)."""

from __future__ import annotations

import numpy as np


def used_box(V: np.ndarray, T: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(3,) lo and (3,) hi of the vertices of V (n, 3) that the faces T (m, 3) use (the box
    of their corners); T must not be empty."""
    used = np.zeros(len(V), dtype=bool)
    used[T.ravel()] = True
    P = V[used]
    return P.min(axis=0), P.max(axis=0)


def faces_reaching(V: np.ndarray, T: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """(m,) bool: does the box of each face of T (m, 3) overlap the box [lo, hi]? A face
    misses it only when all three corners lie beyond the same one of its six sides."""
    side = ((V < lo) * np.array([1, 2, 4]) + (V > hi) * np.array([8, 16, 32])).sum(axis=1).astype(np.uint8)
    return (side[T[:, 0]] & side[T[:, 1]] & side[T[:, 2]]) == 0
