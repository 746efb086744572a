"""The zero set of a grid field as a welded triangle mesh (paper section 6.1)."""

from __future__ import annotations

from . import native
import numpy as np


def isosurface(values: np.ndarray, points: np.ndarray, dims: tuple[int, int, int]) -> tuple[np.ndarray, np.ndarray]:
    """Zero set of a grid field (negative inside) as an outward-oriented triangle mesh."""
    V, F, _ = native.marching_cubes(values, points, dims[0], dims[1], dims[2], 0.0)
    if len(F) == 0:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
    # Merge the duplicate vertices marching cubes emits on shared cube edges.
    key = np.round(V / max(np.abs(V).max(), 1e-12) * 2**40).astype(np.int64)
    _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    V = V[first]
    F = inverse.reshape(-1)[F]
    F = F[(F[:, 0] != F[:, 1]) & (F[:, 1] != F[:, 2]) & (F[:, 0] != F[:, 2])]
    used, F = np.unique(F, return_inverse=True)
    return V[used], F.reshape(-1, 3)
