"""Tiny synthetic meshes shared by the tests."""

import numpy as np

from skinmixer.fusion.field import grid
from skinmixer.geometry.isosurface import isosurface


def circle(n, z, r=1.0, reverse=False):
    """(n, 3) points of a circle of radius r at height z, counter-clockwise seen from +z."""
    t = 2 * np.pi * np.arange(n) / n
    if reverse:
        t = -t
    return np.stack([r * np.cos(t), r * np.sin(t), np.full(n, z)], axis=1)


def sphere(h=0.1, r=1.0):
    """A closed, outward unit sphere from marching cubes at voxel h."""
    pts, dims, _ = grid(-np.ones(3) * (r + 0.5), np.ones(3) * (r + 0.5), h)
    return isosurface(np.linalg.norm(pts, axis=1) - r, pts, dims)


def quad_grid(n=4):
    """A flat n x n grid of unit quads, each split into two triangles: ((n+1)^2, 3), (2 n^2, 3)."""
    xs = np.arange(n + 1)
    V = np.array([[x, y, 0.0] for y in xs for x in xs])
    F = []
    for y in range(n):
        for x in range(n):
            a = y * (n + 1) + x
            F += [[a, a + 1, a + n + 2], [a, a + n + 2, a + n + 1]]
    return V, np.array(F)


def disc(n=24, rings=8):
    """A planar unit disc of fine triangles whose border ring has n vertices."""
    pts, tris = [[0.0, 0.0, 0.0]], []
    for r in range(1, rings + 1):
        t = 2 * np.pi * (np.arange(n) + 0.5 * (r % 2)) / n
        pts += np.stack([r * np.cos(t), r * np.sin(t), 0 * t], 1).tolist()
    P = np.array(pts) / rings
    for k in range(n):
        tris.append([0, 1 + k, 1 + (k + 1) % n])
    for r in range(1, rings):
        a0, b0 = 1 + (r - 1) * n, 1 + r * n
        for k in range(n):
            a, a1, b, b1 = a0 + k, a0 + (k + 1) % n, b0 + k, b0 + (k + 1) % n
            tris += [[a, b, b1], [a, b1, a1]]
    return P, np.array(tris)


def two_quads_with_uv_seam():
    """Two unit quads side by side whose shared edge's vertices are duplicated (a UV seam)."""
    V = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [1, 0, 0], [2, 0, 0], [2, 1, 0], [1, 1, 0]], float)
    F = np.array([[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]])
    return V, F
