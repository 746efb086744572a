"""Face and vertex normals."""

from __future__ import annotations

import numpy as np


def face_areas_normals(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """(F, 3) cross products of the faces' edges: normal times twice the area."""
    return np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])


def face_normals(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """(F, 3) unit face normals (zero for degenerate faces)."""
    n = face_areas_normals(V, F)
    return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)


def vertex_normals(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """(V, 3) unit area-weighted vertex normals of triangles F (zero-area fans and unused
    vertices give 0)."""
    fn = face_areas_normals(V, F)
    if fn.dtype == np.float64:
        vn = scatter_add(np.asarray(F).T.ravel(), np.tile(fn, (3, 1)), len(V))
    else:                             # bincount sums in float64: keep other precisions' own sums
        vn = np.zeros_like(V)
        for k in range(3):
            np.add.at(vn, F[:, k], fn)
    return vn / np.maximum(np.linalg.norm(vn, axis=1, keepdims=True), 1e-20)


def scatter_add(index: np.ndarray, values: np.ndarray, n: int) -> np.ndarray:
    """(n, C) sums of the rows of ``values`` (k, C) by ``index`` (k,): ``np.add.at`` into
    zeros, to the bit (one bincount per column adds in the same order, from 0), 5-10x
    faster (issue 17)."""
    values = np.asarray(values, dtype=np.float64)
    return np.stack([np.bincount(index, values[:, c], minlength=n) for c in range(values.shape[1])], axis=1) \
        if len(values) else np.zeros((n, values.shape[1]))
