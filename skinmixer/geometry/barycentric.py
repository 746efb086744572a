"""Barycentric coordinates of points in triangles.

Hand-written rather than libigl's ``barycentric_coordinates``: that one agrees to 1e-16 but
neither clamps nor renormalizes, and its last-bit differences change the written bytes of
two of the tested mixes (anthro_fox, arm_swap) with no gain in accuracy.
"""

from __future__ import annotations

import numpy as np


def barycentric(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """(Q, 3) barycentric coordinates of points p (Q, 3) in triangles (a, b, c) (each (Q, 3)),
    clamped to the triangle and summing to 1 (a degenerate triangle gives its first corner)."""
    v0, v1, v2 = b - a, c - a, p - a
    d00 = (v0 * v0).sum(1)
    d01 = (v0 * v1).sum(1)
    d11 = (v1 * v1).sum(1)
    d20 = (v2 * v0).sum(1)
    d21 = (v2 * v1).sum(1)
    den = d00 * d11 - d01 * d01
    den = np.where(np.abs(den) > 1e-30, den, 1e-30)
    v = (d11 * d20 - d01 * d21) / den
    w = (d00 * d21 - d01 * d20) / den
    bc = np.clip(np.stack([1 - v - w, v, w], axis=1), 0, 1)
    return bc / np.maximum(bc.sum(1, keepdims=True), 1e-30)
