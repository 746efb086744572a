"""Single 3-vector arithmetic for the per-element loops of the remesher and the quad pairer:
np.cross and np.linalg.norm cost ~30 us per call on one vector, these ~1 us."""

from __future__ import annotations

import math

import numpy as np


def cross3(a, b) -> np.ndarray:
    """(3,) cross product of two 3-vectors."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def norm3(v) -> float:
    """Euclidean length of a 3-vector."""
    return math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
