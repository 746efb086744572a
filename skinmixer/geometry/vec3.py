"""3-vector arithmetic written out, for the remesher, the coarsener and the quad pairer:
np.cross and np.linalg.norm cost ~30 us per call on one vector, these ~1 us; the batched
forms skip np.cross's axis handling, which dominates on small arrays."""

from __future__ import annotations

import math

import numpy as np


def cross3(a, b) -> np.ndarray:
    """(3,) cross product of two 3-vectors."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def norm3(v) -> float:
    """Euclidean length of a 3-vector."""
    return math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(..., 3) a x b over the last axis."""
    return np.stack([a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
                     a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
                     a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]], axis=-1)


def length(x: np.ndarray) -> np.ndarray:
    """(...) Euclidean length over the last axis, as np.linalg.norm computes it."""
    return np.sqrt((x * x).sum(axis=-1))


NEXT = np.array([1, 2, 0])      # each triangle corner's next: the corners of its edges
