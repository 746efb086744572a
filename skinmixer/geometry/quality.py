"""Triangle and edge quality: corner angles, dihedral angles, fold-overs."""

from __future__ import annotations

import numpy as np

from .edges import face_pairs
from .normals import face_normals


def min_angles(corners: np.ndarray) -> np.ndarray:
    """(F,) smallest corner angle in degrees of triangles given by their corners (F, 3, 3)."""
    a = np.linalg.norm(corners[:, 1] - corners[:, 2], axis=1)
    b = np.linalg.norm(corners[:, 0] - corners[:, 2], axis=1)
    c = np.linalg.norm(corners[:, 0] - corners[:, 1], axis=1)
    angs = []
    for x, y, z in ((a, b, c), (b, c, a), (c, a, b)):
        cos = np.clip((y * y + z * z - x * x) / np.maximum(2 * y * z, 1e-30), -1, 1)
        angs.append(np.degrees(np.arccos(cos)))
    return np.min(angs, axis=0)


def dihedral_angles(V: np.ndarray, F: np.ndarray, fa: np.ndarray, fb: np.ndarray) -> np.ndarray:
    """(E,) angle in degrees between the normals of faces ``fa`` and ``fb`` (E,) each:
    0 where the surface continues flat, 180 where it folds back onto itself."""
    n = face_normals(V, F)
    return np.degrees(np.arccos(np.clip((n[fa] * n[fb]).sum(axis=1), -1, 1)))


def folded_edges(V: np.ndarray, F: np.ndarray, faces: np.ndarray, max_dihedral: float = 120.0) -> int:
    """How many edges touching ``faces`` (F,) bool bend by more than ``max_dihedral``
    degrees between their two faces: fold-overs a render shows as a crease."""
    fa, fb = face_pairs(V, F)
    n = face_normals(V, F)
    bent = (n[fa] * n[fb]).sum(axis=1) < np.cos(np.radians(max_dihedral))
    return int((bent & (faces[fa] | faces[fb])).sum())
