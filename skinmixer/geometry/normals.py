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
    vn = np.zeros_like(V)
    for k in range(3):
        np.add.at(vn, F[:, k], fn)
    return vn / np.maximum(np.linalg.norm(vn, axis=1, keepdims=True), 1e-20)
